"""`nrmm`: NRMM's ride (6 W against rms roughness) and shock (2.5 g against half-round height)
curves of a vehicle, resumable from its archive."""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .options import (absorbed_power_option, band_options, check_band_options,
                      executor_options, inches, json_option, make_executor, progress_bar,
                      to_json, vehicle_options)


def add(sub):
    nrmm = sub.add_parser("nrmm", help="NRMM's ride (6 W against rms roughness) and shock "
                                       "(2.5 g against half-round height) curves")
    vehicle_options(nrmm, layout=False)
    nrmm.add_argument("--rms", type=inches, default=None, metavar="IN,IN,...",
                      help="rms roughness of the random courses, inches, Table 3.1's definition "
                           "(default 0.5,1,1.5,2,2.5,3,3.5; 'none' for no ride curve)")
    nrmm.add_argument("--heights", type=inches, default=None, metavar="IN,IN,...",
                      help="half-round heights, inches (default 6,8,10,12,14,16; 'none' for "
                           "no shock curve)")
    nrmm.add_argument("--seeds", type=int, default=3,
                      help="random course samples per roughness (default 3)")
    executor_options(nrmm)
    nrmm.add_argument("--out", default=None,
                      help="archive (default results/nrmm_VEHICLE.h5; the CSV of the curves "
                           "beside it); an interrupted job resumes from it")
    nrmm.add_argument("--plot", default=None,
                      help="PNG of the two curves (default: beside the archive)")
    nrmm.add_argument("--retry-failed", action="store_true",
                      help="search again the limits whose recorded runs failed")
    nrmm.add_argument("--scan", action="store_true",
                      help="begin every ride search at the bottom of the speed range, not at "
                           "the spectral estimate of its limit (the answers agree within the "
                           "search's tolerance; the scan takes more runs)")
    band_options(nrmm, "each limit's 5-95 %% interval: its search at every point of a Latin "
                       "hypercube over the vehicle's estimates and on the model's other forms, "
                       "widened by the course samples' spread (docs/uncertainty.md; the bands "
                       "extra); resumable from --out", 8)
    nrmm.add_argument("--shock-criterion", default="shock", choices=["shock", "spine"],
                      help="what the height curve judges: the seat's 2.5 g peak (shock), or "
                           "ISO 2631-5:2018's risk factor R of the crossing reaching 0.72 for "
                           "the record's conditions 8 h a day, 120 days a year for 20 years "
                           "(spine; docs/ride_metrics.md)")
    nrmm.add_argument("--r-limit", type=float, default=None, metavar="R",
                      help="with --shock-criterion spine: the limit's R (default 0.72, ISO "
                           "2631-5 Table C.2's 10 %% risk for a man; 1.42: 50 %%)")
    json_option(nrmm)
    absorbed_power_option(nrmm)


def cmd_nrmm(args):
    import time
    began = time.perf_counter()            # the job's wall: its planning and figure as well
    from ..io.archive import check_target
    from ..nrmm import HEIGHTS_IN, RMS_IN, plan_nrmm, run_nrmm
    from ..plot import nrmm_curves
    from ..speeds import SPINE_LIMIT_R
    if args.bands:
        check_band_options(args)
        if args.shock_criterion != "shock":
            raise InputError("--bands gives the 2.5 g shock curve's intervals: drop "
                             "--shock-criterion spine")
    plan = plan_nrmm(args.vehicle, args.model, RMS_IN if args.rms is None else args.rms,
                     HEIGHTS_IN if args.heights is None else args.heights, args.seeds,
                     absorbed_power=args.absorbed_power, spectral=not args.scan,
                     shock_criterion=args.shock_criterion, spine_limit=args.r_limit)
    out = Path(args.out or f"results/{plan.name}.h5")
    check_target(out)
    figure = Path(args.plot or out.with_suffix(".png"))
    executor = make_executor(args)
    bar = progress_bar(args, unit="limit", desc="limits")

    def told(done, total):
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    try:
        report = run_nrmm(plan, out, executor, told, args.retry_failed)
        if args.bands:
            from ..limit_bands import run_curve_bands
            from ..nrmm import write_curves
            if bar is not None:
                bar.reset()
                bar.set_description("band searches")
            run_curve_bands(plan, report, out, executor, args.samples, args.band_seed, told)
            write_curves(out, plan, report)
    finally:
        if bar is not None:
            bar.close()
    figure.parent.mkdir(parents=True, exist_ok=True)
    label = f"{plan.spec['name']} MODEL {args.model or plan.spec['default_model']}"
    report["figure"] = str(nrmm_curves(report, figure, f"{label}: NRMM ride and shock curves"))
    report["searches_wall_s"], report["wall_s"] = report["wall_s"], time.perf_counter() - began
    if args.json:
        print(to_json(report))
        return
    top = report["bracket_kmh"][1]
    banded = "bands" in report
    retried = f", {report['retried']} of them again" if report["retried"] else ""
    print(f"{args.vehicle}: {report['searches']} limits ({report['kept']} from the archive, "
          f"{report['ran']} searched now{retried} on {report['executor']}, {report['runs']} runs, "
          f"{report['wall_s']:.0f} s); speeds {report['bracket_kmh'][0]:g}-{top:g} km/h")
    if report["ride"]:
        print(f"ride-limiting speed (6 W at the {report['ride'][0]['measured_at']}), "
              f"{report['stationary_s']:g} s stationary runs:")
        print(f"  {'rms in':>7s} {'NRMM rms in':>12s} {'km/h':>7s} {'sd':>5s} {'range':>12s}"
              + (f" {'5-95 %':>12s}" if banded else "") + "  per seed")
        for r in report["ride"]:
            spread = (f"{r['min_kmh']:.1f}-{r['max_kmh']:.1f}" if r["found"] else "-")
            print(f"  {r['rms_in']:7.2f} {r['rms_nrmm_in']:12.2f} "
                  f"{_number(r['speed_kmh'], '7.1f'):>7s} {_number(r['std_kmh'], '5.1f'):>5s} "
                  f"{spread:>12s}" + (f" {_interval(r):>12s}" if banded else "") + "  "
                  + ", ".join(_number(v, ".1f") for v in r["by_seed"])
                  + (f"  ({r['note']})" if r["note"] else ""))
    if report["shock"]:
        judged = (f"spine-limiting speed (ISO 2631-5's R {args.r_limit or SPINE_LIMIT_R:g}"
                  if args.shock_criterion == "spine" else "shock-limiting speed (2.5 g")
        print(f"{judged} at the {report['shock'][0]['measured_at']}):")
        for r in report["shock"]:
            speed = "-" if r["speed_kmh"] is None else f"{r['speed_kmh']:.1f} km/h"
            print(f"  {r['height_in']:5.1f} in  {speed}"
                  + (f"  5-95 % {_interval(r)}" if banded else "")
                  + (f"  ({r['note']})" if r["note"] else ""))
    if banded:
        b = report["bands"]
        print(f"intervals: {b['points']} limits x ({b['samples']} hypercube points + the file's "
              f"values + {len(b.get('forms', []))} model forms): {b['searches']} searches "
              f"({b['kept']} from the archive, {b['ran']} now, {b['failed']} failed) in "
              f"{b['wall_s']:.0f} s; estimates {', '.join(b.get('estimates', []))}")
    print(f"archive: {report['archive']}; curves: {report['csv']}; figure: {report['figure']}")


def _number(value, form) -> str:
    return "-" if value is None or value != value else format(value, form)


def _interval(row) -> str:
    """"12.7-21.1", with an end at the speed range's written <=3.0 or >=64.0."""
    low, high = row.get("p5_kmh"), row.get("p95_kmh")
    if low is None or high is None or low != low:
        return "-"
    return (f"{'<=' if row.get('p5_at_range_end') else ''}{low:.1f}-"
            f"{'>=' if row.get('p95_at_range_end') else ''}{high:.1f}")
