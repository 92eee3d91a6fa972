"""`simulate`: cross a course at constant speed; the run, its metrics, events and force path
into the archive, with its figures."""
from __future__ import annotations

import logging
import math
import time
from datetime import datetime
from pathlib import Path

from ..errors import InputError, SolveError
from ..ride.iso2631 import CREST_FACTOR_LIMIT
from ..solvers.integrators import DEFAULT as INTEGRATOR, INTEGRATORS
from .options import (ProgressBar, absorbed_power_option, course_options, layout_of, overrides,
                      to_json, vehicle_options)


def add(sub):
    sim = sub.add_parser("simulate", help="cross a course at constant speed")
    vehicle_options(sim)
    course_options(sim, "half-round-6in", 14.3,
                   seed_help="sample of a synthetic random course (lete48, belgian-pave; "
                             "default 0)")
    sim.add_argument("--t-end", type=float, default=None,
                     help="seconds simulated (default: until the vehicle's rear has left the "
                          "course's rough part, plus 1 s; a shorter run's metrics are of the "
                          "part it covers, and course_covered_fraction says how much)")
    sim.add_argument("--rtol", type=float, default=None,
                     help="integrator relative tolerance (default 1e-3, the ride metrics' "
                          "tolerance; absolute = rtol / 100). Peak contact forces are "
                          "impulses a 150 Hz record samples: their maxima at 1e-3 can be 3x "
                          "the converged ones on rough courses; read wheel loads at 1e-4")
    sim.add_argument("--integrator", default=INTEGRATOR, choices=INTEGRATORS,
                     help=f"SUNDIALS integrator (default {INTEGRATOR}: CVODE reusing its "
                          f"Jacobian; cvodes and idas are CasADi's)")
    sim.add_argument("--out", default="results/ridsim_runs.h5", help="HDF5 archive to add the run to")
    sim.add_argument("--plot", default=None, help="PNG figure of the acceleration traces "
                     "(and FILE_components.png: road arms, track tension and sag; "
                     "FILE_psd.png: spectra with the ISO 2631 1 h FDP boundary)")
    sim.add_argument("--animate", default=None, help="GIF animation of the run")
    sim.add_argument("--forces", action="store_true",
                     help="the force path: each force's part of the hull's and the seat's "
                          "accelerations, kept in the archive (/runs/ID/forces), its shares of "
                          "the seat peak and rms in the summary, and with --plot "
                          "FILE_forces.png")
    absorbed_power_option(sim)


def cmd_simulate(args):
    from .. import pipeline
    from ..io import write_run
    from ..solvers import Result
    if args.t_end is not None and not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end}")
    if args.rtol is not None and not (1e-12 < args.rtol < 0.1):
        raise InputError(f"--rtol must lie between 1e-12 and 0.1, got {args.rtol}")
    start = time.perf_counter()
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, overrides(args.set), seed=args.seed)
    if args.t_end is None:
        args.t_end = pipeline.crossing_time(case)
    covered = pipeline.course_covered(case, args.t_end)
    if covered < 1.0:
        logging.getLogger("ridsim_sym").warning("the run covers %.0f %% of the crossing of %s (%.3g s would cross it all): "
                    "its metrics are of that part", 100 * covered, case.course.name,
                    pipeline.crossing_time(case))
    # the vehicle's name, not the path it was given by (io.archive.safe_id cleans the rest)
    run_id = (f"{case.vehicle.name}_{case.course.name}_{args.speed:g}kmh_"
              f"{datetime.now():%Y%m%dT%H%M%S}")
    build = dict(case.model.build_info)
    build.pop("libraries", None)
    if build.get("library"):                  # the cache's file name, not the user's path
        build["library"] = Path(build["library"]).name
    attrs = {"course": case.course.spec(), "speed_kmh": args.speed, "build": build}
    try:
        bar = ProgressBar(args, args.t_end)
        try:
            result, settled, modes, metrics = pipeline.run(case, args.t_end,
                                                           rtol=args.rtol or pipeline.RIDE_RTOL,
                                                           progress=bar,
                                                           integrator=args.integrator,
                                                           absorbed_power=args.absorbed_power)
        finally:
            bar.close()
    except SolveError as error:
        if isinstance(error.partial, Result):        # the solve failed part-way: keep it
            write_run(args.out, run_id, error.partial, case.vehicle.spec, attrs=attrs)
        raise
    metrics["course_covered_fraction"] = covered
    events = pipeline.run_events(result)
    forces = pipeline.seat_force_path(case, result) if args.forces else None
    wall = time.perf_counter() - start
    run_id = write_run(args.out, run_id, result, case.vehicle.spec, metrics, modes,
                       dict(attrs, equilibrium_residual=settled.residual, events=events),
                       q_static=settled.q,
                       forces=None if forces is None else forces.record())
    figures = []
    if args.plot:
        from ..plot import band_spectrum, component_traces, ride_traces, spectra
        from ..plot.figures import run_title
        title = run_title(case.vehicle.spec, case.course.name, args.speed)
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        figures.append(ride_traces(result, args.plot, title))
        stem = Path(args.plot)
        figures.append(component_traces(result, stem.with_name(stem.stem + "_components.png"),
                                        title))
        figures.append(spectra(result, stem.with_name(stem.stem + "_psd.png"), title))
        if "seat_acc_y" in result.outputs:
            figures.append(band_spectrum(result, stem.with_name(stem.stem + "_bands.png"),
                                         title))
        if forces is not None:
            from ..plot import force_path_chart
            figures.append(force_path_chart(result.t, forces.path.names, forces.parts,
                                            forces.shares,
                                            stem.with_name(stem.stem + "_forces.png"), title))
    if args.animate:
        from ..plot import animate
        Path(args.animate).parent.mkdir(parents=True, exist_ok=True)
        figures.append(animate(case.vehicle, result, case.course, case.p, args.animate))
    figures = [str(f) for f in figures if f]
    spec = case.vehicle.spec
    summary = {"vehicle": args.vehicle, "model": spec["model"], "wheel": spec["wheel"],
               "track": spec["track"], "course": case.course.name,
               "course_synthetic": case.course.synthetic, "course_seed": case.course.seed,
               "speed_kmh": args.speed,
               "t_end_s": args.t_end, "wall_s": wall, "simulate_wall_s": result.wall_s,
               "metrics": metrics, "solver": result.stats, "build": case.model.build_info,
               "equilibrium_residual": settled.residual, "archive": str(args.out),
               "run_id": run_id, "figures": figures, "events": events}
    if forces is not None:
        summary["force_path"] = forces.top()
    if args.json:
        print(to_json(summary))
        return
    print(f"{args.vehicle} {layout_of(case)} over {case.course.name} at {args.speed:g} km/h, "
          f"{args.t_end:g} s simulated in {result.wall_s:.3f} s ({wall:.2f} s with set-up)")
    for key, value in metrics.items():
        print(f"  {key:22s} " + ("n/a (no seat)" if value is None else f"{value:.4g}"))
    print(f"  absorbed_power_w is by {args.absorbed_power} (--absorbed-power)")
    for name, event in events.items():
        print(f"  {name}: " + (f"off the ground {event['off_ground_s']:.3f} s"
                               if "off_ground_s" in event else
                               f"on its stops {event['on_stop_s']:.3f} s, largest stop force "
                               f"{event['largest_stop_force']:.4g} {event['unit']}"))
    if forces is not None:
        print("  force path, share of the seat peak / rms:")
        for row in forces.top():
            print(f"    {row['name']:28s} {row['seat_peak_share']:+.2f} / "
                  f"{row['seat_rms_share']:+.2f}")
    if (metrics.get("seat_crest_factor") or 0) > CREST_FACTOR_LIMIT:
        print(f"  crest factor {metrics['seat_crest_factor']:.1f} > {CREST_FACTOR_LIMIT:g}: the "
              "weighted rms under-states shocks; judge by seat_vdv_m_s175 and seat_mtvv_m_s2 "
              "(ISO 2631-1 sec 6.3)")
    stats = result.stats
    steps = "" if stats["nsteps"] is None else f"{stats['nsteps']} steps, "
    print(f"  {args.integrator}: {steps}{stats['nfevals']} right-hand sides, "
          f"{stats['njevals']} Jacobians")
    print(f"  archive: {args.out} (run {run_id})"
          + (f"; figures: {', '.join(figures)}" if figures else ""))
