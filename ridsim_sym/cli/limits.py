"""`limits`: the ride- (6 W), shock- (2.5 g) or spine- (ISO 2631-5 R 0.72) limiting speed on
one course."""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError
from .options import (COURSE_HELP, StudyProgress, absorbed_power_option, band_options,
                      check_band_options, executor_options, json_option, make_executor,
                      progress_bar, to_json, vehicle_options)


def add(sub):
    limits = sub.add_parser("limits", help="ride- (6 W), shock- (2.5 g) or spine- (ISO 2631-5 "
                                           "R 0.72) limiting speed")
    vehicle_options(limits, layout=False)
    limits.add_argument("--kind", default="shock", choices=["shock", "ride", "spine"],
                        help="spine: ISO 2631-5:2018's risk factor R of the crossing, for the "
                             "record's conditions 8 h a day, 120 days a year for 20 years "
                             "(docs/ride_metrics.md)")
    limits.add_argument("--r-limit", type=float, default=None, metavar="R",
                        help="the spine limit's R (default 0.72, ISO 2631-5 Table C.2's 10 %% "
                             "risk for a man; 1.42: 50 %%)")
    limits.add_argument("--course", default=None,
                        help=f"{COURSE_HELP} (default: half-round-8in for shock, lete48 for "
                             "ride)")
    limits.add_argument("--seeds", type=int, default=None,
                        help="on a synthetic random course, the number of samples (seeds 0..N-1) "
                             "whose limits give the mean and spread (default 3)")
    limits.add_argument("--bracket", type=float, nargs=2, default=(5.0, 60.0),
                        metavar=("LOW", "HIGH"), help="km/h")
    limits.add_argument("--t-end", type=float, default=None,
                        help="seconds per run (default: the course at that speed + 1 s)")
    limits.add_argument("--out", default="results/ridsim_runs.h5")
    limits.add_argument("--plot", default=None, help="PNG of the metric against speed, with "
                                                     "the limit")
    limits.add_argument("--scan", action="store_true",
                        help="begin every search at the bracket's bottom (default: a ride search "
                             "at the spectral estimate of its limit, a band's other searches at "
                             "the file's values' limit)")
    band_options(limits, "the limit's 5-95 %% interval: the search at every point of a Latin "
                         "hypercube over the vehicle's estimates, on the model's other forms and "
                         "on further samples of a synthetic course (docs/uncertainty.md; the "
                         "bands extra); resumable from --out", 32)
    executor_options(limits, "run the band's searches")
    json_option(limits)
    absorbed_power_option(limits)


def _band(args, course, options):
    """`limits --bands`: the band's searches on the executor, recorded in --out, then the
    interval, printed."""
    from ..limit_bands import plan_searches, run_limit_band
    if args.seeds is not None:
        raise InputError("--bands takes the course's samples itself (seeds 1-4 beside 0): "
                         "drop --seeds")
    check_band_options(args)
    options = {k: v for k, v in options.items() if k in ("bracket", "t_end", "stationary_s",
                                                         "absorbed_power", "start_kmh",
                                                         "limit")}
    plan = plan_searches(args.vehicle, course, args.kind, args.samples, args.band_seed,
                         args.model, options=options)
    bar = StudyProgress(args)
    try:
        report = run_limit_band(plan, args.out, make_executor(args),
                                lambda done, total: bar(done, 0, total - done))
    finally:
        bar.close()
    from ..io import write_report
    write_report(args.out, f"{args.kind}_limit_band_{args.vehicle}_{course}", report)
    if args.json:
        print(to_json(report))
        return
    number = lambda v: "none in the bracket" if v is None or not math.isfinite(v) \
        else f"{v:.1f} km/h"
    print(f"{args.vehicle} on {course}: {args.kind}-limiting speed {number(report['speed_kmh'])}"
          f" at the file's values; 5-95 %: {'<= ' if report['p5_at_range_end'] else ''}"
          f"{number(report['p5_kmh'])} - {'>= ' if report['p95_at_range_end'] else ''}"
          f"{number(report['p95_kmh'])} (the estimates alone "
          f"{number(report['p5_parameters_kmh'])} - {number(report['p95_parameters_kmh'])}; "
          f"model forms s = {report['s_form']:.3f}, course samples s = {report['s_seed']:.3f})")
    print(f"  {report['searches']} searches ({report['kept']} from {args.out}, {report['ran']} "
          f"now, {report['failed']} failed); found in {report['samples_found']} of "
          f"{args.samples + 1} points; most influential: "
          + (", ".join(f"{n} {v:.2f}" for n, v in report["ranking"][:3]) or "-"))


def cmd_limits(args):
    from ..components.terrain import RANDOM_COURSES
    from ..io import write_report
    from ..speeds import STATIONARY_S, limiting_speed, limiting_speeds
    low, high = args.bracket
    if not (0 < low < high):
        raise InputError(f"--bracket needs 0 < LOW < HIGH km/h, got {low:g} {high:g}")
    if args.t_end is not None and not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end:g}")
    course = args.course or {"shock": "half-round-8in", "spine": "half-round-8in",
                             "ride": "lete48"}[args.kind]
    parametric = course.startswith("random:")
    random = course in RANDOM_COURSES or parametric
    if args.seeds is not None and not (random and args.seeds >= 1):
        raise InputError("--seeds needs a synthetic random course "
                         f"({', '.join(RANDOM_COURSES)}, random:RMS) and a count >= 1")
    bar = progress_bar(args, unit="run", desc=f"{args.kind} limit")

    def told(speed, value):                 # every run of the bracketed search
        if bar is not None:
            bar.set_postfix_str(f"{speed:.1f} km/h: {value:.3g}", refresh=False)
            bar.update()

    # a parametric random course is long (nrmm's): its ride runs take the stationary window
    options = {"kind": args.kind, "bracket": (low, high), "t_end": args.t_end,
               "model": args.model, "progress": told,
               "stationary_s": STATIONARY_S if parametric and args.kind == "ride" else None,
               "absorbed_power": args.absorbed_power, **({"start_kmh": None} if args.scan
                                                         else {}),
               **({"limit": args.r_limit} if args.r_limit is not None else {})}
    if args.bands:
        _band(args, course, options)
        return
    try:
        if random:
            over_seeds = limiting_speeds(args.vehicle, course, range(args.seeds or 3),
                                         **options)
            report = dict(over_seeds.as_dict(), vehicle=args.vehicle, course=course)
            results = list(over_seeds.by_seed.items())
        else:
            found = limiting_speed(args.vehicle, course, **options)
            report = dict(found.as_dict(), vehicle=args.vehicle, course=course)
            results = [(None, found)]
    finally:
        if bar is not None:
            bar.close()
    if args.plot:
        from ..plot import speed_sweep
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        report["figure"] = str(speed_sweep([r for _, r in results], args.plot,
                                           f"{args.vehicle} on {course}"))
    write_report(args.out, f"{args.kind}_limiting_speed_{args.vehicle}_{course}", report)
    if args.json:
        print(to_json(report))
        return
    if random:
        spread = (f"mean {report['mean_kmh']:.1f} km/h, spread {report['min_kmh']:.1f}-"
                  f"{report['max_kmh']:.1f} (sd {report['std_kmh']:.1f})" if report["found"]
                  else "none in the bracket")
        print(f"{args.vehicle} on {course} (synthetic, {len(results)} seeds): {args.kind}-"
              f"limiting speed {spread}")
    for seed, found in results:
        speed = ("none in the bracket" if found.speed_kmh is None
                 else f"{found.speed_kmh:.1f} km/h")
        label = f"{args.vehicle} on {course}" + ("" if seed is None else f", seed {seed}")
        print(f"{label}: {args.kind}-limiting speed {speed} ({found.note})")
        for v, value in sorted(found.curve):
            print(f"  {v:7.2f} km/h  {found.metric} = {value:.4g}")
