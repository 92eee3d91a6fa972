"""`bench`: timings side by side with solve_ivp, the MicroVAX and sympy."""
from __future__ import annotations

from .options import json_option, to_json


def add(sub):
    bench = sub.add_parser("bench", help="timings, side by side with solve_ivp, the MicroVAX "
                                         "and sympy")
    json_option(bench)
    bench.add_argument("--quick", action="store_true", help="the 6-inch case only, one repeat")
    bench.add_argument("--scaling", action="store_true",
                       help="scaling alone: the NRMM job of m113a1-B (3 seeds; about 3 min) on 1 "
                            "and 2 workers and a local Dask cluster of 2 (the parallel "
                            "efficiency), and a run's cost against "
                            "the simulated time and the number of stations")


def cmd_bench(args):
    from .. import bench
    if args.quick and args.scaling:
        from ..errors import InputError
        raise InputError("--quick and --scaling are two different benchmarks: give one")
    if args.scaling:
        report = {"scaling": bench.scaling(), "parallel": bench.parallel_scaling()}
    else:
        report = (bench.run(("obstacle-6in",), repeats=1, with_scaling=False) if args.quick
                  else bench.run())
    if args.json:
        print(to_json(report))
        return
    if args.scaling:
        _print_scaling(report)
        return
    count = lambda value: "-" if value is None else str(value)
    for c in report["cases"]:
        print(f"{c['name']}: {c['sim_time_s']:g} s simulated; cold compile {c['compile_s']:.1f} s; "
              f"one right-hand side {c['rhs_us']:.0f} us, one Jacobian {c['jacobian_us']:.0f} us "
              f"({c['jacobian_in_rhs']:.1f} right-hand sides)")
        print(f"  {'integrator':11s}{'wall s':>9s}{'x real':>8s}{'steps':>7s}{'rhs':>7s}"
              f"{'Jac':>6s}{'rej':>6s}{'/ default':>11s}{'seat g':>8s}{'rms g':>7s}"
              f"{'pitch':>7s}")
        for row in c["integrators"]:
            m = row["metrics"]
            print(f"  {row['integrator']:11s}{row['wall_s']:9.3f}"
                  f"{c['sim_time_s'] / row['wall_s']:8.2f}{count(row['nsteps']):>7s}"
                  f"{row['nfevals']:7d}{row['njevals']:6d}{count(row['rejected']):>6s}"
                  f"{row['speedup_vs_default']:11.2f}{m['seat_peak_g']:8.3f}"
                  f"{m['seat_rms_g']:7.3f}{m['pitch_rms_rad_s2']:7.3f}")
        w = c["where"]
        if w["integrator_s"] is not None:
            print(f"  {c['integrator']} ({c['cvode_driver']})'s {c['wall_s'] * 1e3:.1f} ms: "
                  f"the integrator "
                  f"{w['integrator_s'] * 1e3:.1f} ms, its callbacks {w['callbacks_s'] * 1e3:.1f}"
                  f" ms (compiled right-hand sides {w['rhs_s'] * 1e3:.1f} ms and Jacobians "
                  f"{w['jacobian_s'] * 1e3:.1f} ms at the run's states, the calls around them "
                  f"{w['callback_overhead_s'] * 1e3:.1f} ms"
                  + (": below zero, the machine's speed swung between the calls)"
                     if w["callback_overhead_s"] < 0 else ")"))
        ivp = c["solve_ivp"]
        print(f"  {c['integrator']} is {c['speedup_vs_solve_ivp']:.1f}x solve_ivp BDF on the same "
              f"compiled functions (first {ivp['window_s']:g} s: {ivp['wall_s']:.2f} s, "
              f"{ivp['nfev']} rhs, {ivp['njev']} Jacobians) and "
              f"{c['speedup_vs_microvax']:.0f}x the MicroVAX ({c['microvax_s']:g} s); "
              f"{c['archive_mb_per_run']:.2f} MB archived per run")
    _print_scaling(report)
    a = report["assembly"]
    if a.get("sympy_s"):
        print(f"assembly of M and F (hull + 5 trailing arms): kernel {a['kernel_s'] * 1e3:.1f} ms, "
              f"sympy LagrangesMethod {a['sympy_s']:.2f} s ({a['speedup']:.0f}x); natural "
              f"frequencies agree to {a['max_f_difference_rel']:.1e}")
    print(f"peak memory {report['peak_rss_mb']:.0f} MB")


def _print_scaling(report):
    for row in report.get("scaling", []):
        extra = (f", rhs {row['rhs_us']:.0f} us, Jacobian {row['jacobian_us']:.0f} us, "
                 f"{row['coordinates']} coordinates" if "rhs_us" in row else "")
        print(f"scaling: {row['vehicle']} ({row['stations']} stations) {row['course']} "
              f"{row['sim_time_s']:g} s in {row['wall_s']:.3f} s, {row['nfevals']} rhs{extra}")
    parallel = report.get("parallel")
    if not parallel:
        return
    job = parallel["job"]
    print(f"parallel: nrmm {job['vehicle']} --rms {','.join(f'{v:g}' for v in job['rms_in'])} "
          f"--heights {','.join(f'{v:g}' for v in job['heights_in'])} --seeds {job['seeds']}"
          f"{'' if parallel['dask'] else ' (no Dask: pip install ridsim_sym[dask])'}; the "
          f"same limits on every executor: {'yes' if parallel['same_limits'] else 'NO'}")
    for row in parallel["executors"]:
        efficiency = ("-" if row["efficiency"] is None
                      else f"{100 * row['efficiency']:.0f} %")
        print(f"  {row['executor']:28s} {row['wall_s']:7.1f} s  {row['runs']} runs  "
              f"efficiency {efficiency}")
