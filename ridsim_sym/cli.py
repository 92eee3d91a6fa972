"""Command line: ridsim vehicles | modes | simulate (DESIGN.md "CLI contract").

Errors print one line on stderr: exit code 2 for bad input, 1 for a failed solve, an output
that had to be kept elsewhere, or a bug (`--debug`, anywhere on the line, or RIDSIM_DEBUG=1
shows its traceback). Every output path is checked before any work starts. `-q/--quiet`:
errors only; `-v/--verbose`: the library's info and debug messages too.
"""
from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from .components.terrain import COURSES, PARAMETRIC_HELP
from .components.track import TRACK_MODELS
from .components.wheels import MODELS as WHEEL_MODELS
from .errors import InputError, RidsimError, SolveError
from .ride.absorbed_power import DEFAULT_FORM as ABSORBED_POWER, FORMS as ABSORBED_POWER_FORMS
from .ride.iso2631 import CREST_FACTOR_LIMIT
from .solvers.integrators import DEFAULT as INTEGRATOR, INTEGRATORS


class _Parser(argparse.ArgumentParser):
    """One line for a usage error; every command's --help names the options taken anywhere on
    the line (main strips them before parsing)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", "on every command, anywhere on the line: -q/--quiet (errors "
                                    "only), -v/--verbose (what each stage does), --debug (the "
                                    "traceback of an internal error)")
        super().__init__(*args, **kwargs)

    def error(self, message):               # one line instead of usage + message
        raise InputError(message)


VEHICLE_HELP = ("a bundled vehicle's name (`ridsim vehicles`) or the path of a vehicle file "
                "(`ridsim schema`)")
COURSE_HELP = (f"a built-in course ({', '.join(COURSES)}; `ridsim courses`), a parametric one "
               f"({PARAMETRIC_HELP}) or a CSV file of x, y in metres")


def _json(value) -> str:
    """One JSON object, strict: a value that is not a finite number (NaN, an infinite
    speed, a limit not found) is null, as JSON has no other way to say it (json.dumps wrote
    NaN and Infinity, which no JSON reader takes)."""
    def finite(item):
        if isinstance(item, float) and not math.isfinite(item):
            return None
        if isinstance(item, dict):
            return {key: finite(v) for key, v in item.items()}
        if isinstance(item, (list, tuple)):
            return [finite(v) for v in item]
        if isinstance(item, np.generic):
            return finite(item.item())
        if isinstance(item, np.ndarray):
            return finite(item.tolist())
        return item
    return json.dumps(finite(value), allow_nan=False, default=str)


def _seed(text):
    """A seed: a whole number >= 0 (numpy's generators take no other)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is a whole number >= 0, got {value}")
    return value


def _absorbed_power_option(parser):
    parser.add_argument("--absorbed-power", default=ABSORBED_POWER, choices=ABSORBED_POWER_FORMS,
                        help="absorbed-power form: lee-pradko, the thesis's eq 1.7 on the "
                             "spectrum (default), or filter, the NRMM-style time-domain filter "
                             "(docs/ride_metrics.md); both are always in the metrics")


def _parser():
    from . import __version__
    parser = _Parser(prog="ridsim", description="Ride dynamics of off-road vehicles (RIDSIM).")
    parser.add_argument("--version", action="version", version=f"ridsim_sym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("vehicles", help="list bundled vehicles")
    schema = sub.add_parser("schema", help="the vehicle-file reference: every key, kind, "
                                           "range and meaning")
    schema.add_argument("--json", action="store_true", help="print one JSON object")
    params = sub.add_parser("params", help="the parameters a vehicle's model takes (--set "
                                           "NAME=VALUE, studies): value, unit, range, meaning")
    params.add_argument("vehicle", help=VEHICLE_HELP)
    params.add_argument("--model", default=None)
    params.add_argument("--wheel", default=None, choices=WHEEL_MODELS)
    params.add_argument("--track", default=None, choices=TRACK_MODELS)
    params.add_argument("--json", action="store_true", help="print one JSON object")
    courses = sub.add_parser("courses", help="list the built-in courses: length, spacing, rms "
                                             "roughness, synthetic or measured")
    courses.add_argument("--plot", default=None, help="PNG of the synthetic courses' "
                                                      "displacement PSD against ISO 8608")
    courses.add_argument("--json", action="store_true", help="print one JSON object")

    def common(p):
        p.add_argument("vehicle", help=VEHICLE_HELP)
        p.add_argument("--model", default=None,
                       help="MODEL variant of the vehicle file: I, II, III, and for the M113A1 "
                            "also III-shocks-125, III-shocks-all, III-hydrogas-all, -125, -15 "
                            "(default: the file's, III)")
        p.add_argument("--wheel", default=None, choices=WHEEL_MODELS,
                       help="wheel/track-terrain contact model (default: the MODEL's)")
        p.add_argument("--track", default=None, choices=TRACK_MODELS,
                       help="track model (default: the MODEL's)")
        p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="override a model parameter (SI units), repeatable")
        p.add_argument("--json", action="store_true", help="print one JSON object")

    modes = sub.add_parser("modes", help="static equilibrium, natural frequencies, mode shapes")
    common(modes)
    modes.add_argument("--stiffness", default="tangent", choices=["tangent", "secant"])
    modes.add_argument("--plot", default=None, help="PNG of the mode shapes on the outline")

    linear = sub.add_parser("linearize", help="the linearised model at static equilibrium: "
                                              "M, C, K and the state space A, B, C, D with the "
                                              "terrain under every contact as inputs")
    common(linear)
    linear.add_argument("--stiffness", default="tangent", choices=["tangent", "secant"])
    linear.add_argument("--out", dest="matrices", default=None,
                        help=".mat (MATLAB, scipy.io.savemat), .npz or .h5 file of the matrices "
                             "and the names and units of states, inputs and outputs")

    frf = sub.add_parser("frf", help="frequency response per unit terrain elevation (one "
                                     "profile, wheelbase delays), from the linearised model")
    common(frf)
    frf.add_argument("--speed", type=float, default=14.3, help="km/h (default 14.3)")
    frf.add_argument("--output", default=None,
                     help="a named output (default seat_acc_y, or hull_acc_y without a seat)")
    frf.add_argument("--stiffness", default="tangent", choices=["tangent", "secant"])
    frf.add_argument("--plot", default=None, help="PNG of magnitude and phase")

    spectral = sub.add_parser("spectral", help="spectral ride estimate: the course's PSD "
                                               "through the linearised model (milliseconds)")
    common(spectral)
    spectral.add_argument("--course", default="lete48", help=COURSE_HELP)
    spectral.add_argument("--seed", type=_seed, default=None,
                          help="the sample of a synthetic random course (default 0)")
    spectral.add_argument("--speed", type=float, default=13.5, help="km/h (default 13.5)")
    spectral.add_argument("--plot", default=None, help="PNG of the estimated seat PSD")
    spectral.add_argument("--iso-class", default=None, metavar="A-H",
                          help="an ISO 8608 class mean (waviness 2) instead of the course's "
                               "own PSD")

    export = sub.add_parser("export", help="runs of an archive as CSV files (a units row "
                                           "under the names) or one netCDF file")
    export.add_argument("archive")
    export.add_argument("--run", default=None, help="one run id (default: every run)")
    target = export.add_mutually_exclusive_group(required=True)
    target.add_argument("--csv", default=None, metavar="DIR", help="one CSV per run in DIR")
    target.add_argument("--netcdf", default=None, metavar="F.nc",
                        help="one netCDF-4 file, a group per run (the xarray extra)")
    export.add_argument("--json", action="store_true")

    validate = sub.add_parser("validate", help="calibration set side by side with the thesis, "
                                               "then predictions for the field-test conditions")
    validate.add_argument("--json", action="store_true", help="print one JSON object")
    validate.add_argument("--no-predictions", action="store_true",
                          help="the calibration set only")
    validate.add_argument("--out", default="results/validate.h5", help="HDF5 archive")
    validate.add_argument("--bands", action="store_true",
                          help="prediction bands: a Latin hypercube over the estimates' ranges, "
                               "median and 5-95 %% band of every row, estimates ranked by "
                               "influence (needs SALib: the bands extra)")
    validate.add_argument("--samples", type=int, default=64, help="band samples (default 64)")
    validate.add_argument("--seed", type=_seed, default=0, help="the hypercube's seed")
    validate.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    validate.add_argument("--dask", action="store_true",
                          help="run the bands on a local Dask cluster of --workers processes")
    validate.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    _absorbed_power_option(validate)

    limits = sub.add_parser("limits", help="ride- (6 W) or shock- (2.5 g) limiting speed")
    limits.add_argument("vehicle", help=VEHICLE_HELP)
    limits.add_argument("--kind", default="shock", choices=["shock", "ride"])
    limits.add_argument("--course", default=None,
                        help=f"{COURSE_HELP} (default: half-round-8in for shock, lete48 for "
                             "ride)")
    limits.add_argument("--model", default=None)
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
    limits.add_argument("--json", action="store_true")
    _absorbed_power_option(limits)

    nrmm = sub.add_parser("nrmm", help="NRMM's ride (6 W against rms roughness) and shock "
                                       "(2.5 g against half-round height) curves")
    nrmm.add_argument("vehicle", help=VEHICLE_HELP)
    nrmm.add_argument("--model", default=None)
    nrmm.add_argument("--rms", type=_inches, default=None, metavar="IN,IN,...",
                      help="rms roughness of the random courses, inches, Table 3.1's definition "
                           "(default 0.5,1,1.5,2,2.5,3,3.5; 'none' for no ride curve)")
    nrmm.add_argument("--heights", type=_inches, default=None, metavar="IN,IN,...",
                      help="half-round heights, inches (default 6,8,10,12,14,16; 'none' for "
                           "no shock curve)")
    nrmm.add_argument("--seeds", type=int, default=3,
                      help="random course samples per roughness (default 3)")
    nrmm.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    nrmm.add_argument("--dask", action="store_true",
                      help="run on a local Dask cluster of --workers processes")
    nrmm.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    nrmm.add_argument("--out", default=None,
                      help="archive (default results/nrmm_VEHICLE.h5; the CSV of the curves "
                           "beside it); an interrupted job resumes from it")
    nrmm.add_argument("--plot", default=None,
                      help="PNG of the two curves (default: beside the archive)")
    nrmm.add_argument("--retry-failed", action="store_true",
                      help="search again the limits whose recorded runs failed")
    nrmm.add_argument("--json", action="store_true", help="print one JSON object")
    _absorbed_power_option(nrmm)

    bench = sub.add_parser("bench", help="timings, side by side with solve_ivp, the MicroVAX "
                                         "and sympy")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--quick", action="store_true", help="the 6-inch case only, one repeat")

    sweep = sub.add_parser("sweep", help="run a parametric study (resumes an interrupted one)")
    sweep.add_argument("study", help="study file, or a bundled study's name")
    sweep.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    sweep.add_argument("--dask", action="store_true",
                       help="run on a local Dask cluster of --workers processes")
    sweep.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    sweep.add_argument("--out", default=None, help="study archive (default results/STUDY.h5)")
    sweep.add_argument("--json", action="store_true", help="print one JSON object")
    sweep.add_argument("--max-cases", type=int, default=None,
                       help="run a study of more cases than the default cap (10 000)")
    sweep.add_argument("--retry-failed", action="store_true",
                       help="run again the cases an earlier sweep recorded as failed")

    report = sub.add_parser("report", help="a study archive's case table and figures")
    report.add_argument("archive")
    report.add_argument("--sort", default=None, help="metric to sort by (default: the first)")
    report.add_argument("--figures", default=None,
                        help="folder for the figures (default: beside the archive)")
    report.add_argument("--json", action="store_true", help="print one JSON object")

    sens = sub.add_parser("sensitivities", help="derivatives of a run's ride metrics with "
                                                 "respect to parameters")
    common(sens)
    sens.add_argument("--param", action="append", required=True,
                      help="parameter to differentiate by (repeat for more)")
    sens.add_argument("--course", default="half-round-6in", help=COURSE_HELP)
    sens.add_argument("--speed", type=float, default=14.3, help="km/h")
    sens.add_argument("--t-end", type=float, default=2.5, help="seconds simulated")
    sens.add_argument("--method", default="fd", choices=["fd", "ad"],
                      help="central finite differences (default) or AD through IDAS")

    sim = sub.add_parser("simulate", help="cross a course at constant speed")
    common(sim)
    sim.add_argument("--course", default="half-round-6in", help=COURSE_HELP)
    sim.add_argument("--seed", type=_seed, default=None,
                     help="sample of a synthetic random course (lete48, belgian-pave; default 0)")
    sim.add_argument("--speed", type=float, default=14.3, help="km/h")
    sim.add_argument("--t-end", type=float, default=None,
                     help="seconds simulated (default: until the vehicle's rear has left the "
                          "course's rough part, plus 1 s; a shorter run's metrics are of the "
                          "part it covers, and course_covered_fraction says how much)")
    sim.add_argument("--rtol", type=float, default=None,
                     help="integrator relative tolerance (default 1e-3; absolute = rtol / 100)")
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
    _absorbed_power_option(sim)
    return parser


def _overrides(pairs):
    values = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not name or not math.isfinite(value):
            raise InputError(f"--set expects NAME=VALUE with a finite number, got {pair!r}")
        values[name.strip()] = value
    return values


def cmd_schema(args):
    from .vehicles.files import schema_markdown, schema_tables
    if args.json:
        print(_json({title: {key: {"kind": kind, "required": required, "doc": doc,
                                        "allowed": list(c) if isinstance(c, tuple) else c}
                                  for key, (kind, c, required, doc) in keys.items()
                                  if not isinstance(c, dict)}
                          for title, keys in schema_tables()}))
        return
    print(schema_markdown())


def cmd_params(args):
    from .components import course
    from .vehicles import vehicle
    chosen = vehicle(args.vehicle, course("flat"), model=args.model, wheel=args.wheel,
                     track=args.track)
    set_up = ({target for target, _, _ in chosen.targets}
              | {reference for reference, *_ in chosen.references})
    rows = [{"name": p.name, "value": p.default, "unit": p.unit, "lower": p.lower,
             "upper": p.upper, "doc": p.doc, "set_up_at_static": p.name in set_up}
            for p in chosen.model.parameters]
    if args.json:
        print(_json({"vehicle": args.vehicle, "model": chosen.spec["model"],
                          "parameters": rows}))
        return
    print(f"{args.vehicle} MODEL {chosen.spec['model']}: {len(rows)} parameters (--set "
          "NAME=VALUE, SI units; * = found by the static set-up, a --set value is its start)")
    for r in rows:
        mark = "*" if r["set_up_at_static"] else " "
        print(f"{mark} {r['name']:24s} {r['value']:<12.6g} {r['unit']:10s} "
              f"[{r['lower']:g}, {r['upper']:g}]  {r['doc']}")


def cmd_vehicles(args):
    from .vehicles import vehicles
    for name, text in vehicles().items():
        print(f"{name:12s} {text}")


def _progress(args, **options):
    """A tqdm bar on stderr (tqdm: one well-kept library for every progress display); None
    with --json or -q, and tqdm shows nothing when stderr is not a terminal."""
    if getattr(args, "json", False) or getattr(args, "quiet", False):
        return None
    from tqdm import tqdm
    return tqdm(file=sys.stderr, disable=None, leave=False, dynamic_ncols=True, **options)


class ProgressBar:
    """Simulated time of one run (shown once the run has taken more than a few seconds)."""

    DELAY_S = 3.0

    def __init__(self, args, t_end):
        self.bar = _progress(args, total=round(t_end, 3), unit="s simulated",
                             delay=self.DELAY_S, bar_format="{l_bar}{bar}| t = {n:.2f} / "
                                                            "{total:.2f} s [{elapsed}]")

    def __call__(self, done, total):
        if self.bar is not None:
            self.bar.update(round(done, 3) - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _layout(case):
    from .vehicles.vehicle import layout_label
    return layout_label(case.vehicle.spec)


def cmd_linearize(args):
    from . import pipeline
    from .io.archive import check_not_an_archive, check_writable
    from .solvers.linear import linearize
    if args.matrices is not None:
        if Path(args.matrices).suffix not in (".mat", ".npz", ".h5"):
            raise InputError(f"--out {args.matrices}: the file name must end in .mat, .npz or "
                             ".h5")
        check_writable(args.matrices, "--out")
        check_not_an_archive(args.matrices, "--out", "a linear model's matrices file")
    # nothing to integrate: the model stays on CasADi's VM (no compile)
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            _overrides(args.set), compile_c=False)
    settled = pipeline.equilibrium(case)
    linear = linearize(case.model, case.p, settled.q, args.stiffness)
    if args.matrices is not None:
        Path(args.matrices).parent.mkdir(parents=True, exist_ok=True)
        linear.save(args.matrices)
    eigen = np.linalg.eigvals(linear.A)
    damped = np.sort(eigen[eigen.imag > 1e-9].imag) / (2 * np.pi)
    summary = {"vehicle": args.vehicle, "model": case.vehicle.spec["model"],
               "stiffness": args.stiffness, "states": linear.states, "inputs": linear.inputs,
               "outputs": linear.outputs, "state_units": linear.state_units,
               "input_units": linear.input_units, "output_units": linear.output_units,
               "input_x_m": linear.input_x.tolist(), "shape": {
                   name: list(getattr(linear, name).shape) for name in "ABCD"},
               "damped_f_hz": damped.tolist(), "file": args.matrices}
    if args.json:
        print(_json(summary))
        return
    print(f"{args.vehicle} {_layout(case)} linearised at static equilibrium "
          f"({args.stiffness} stiffness): {len(linear.states)} states, {len(linear.inputs)} "
          f"inputs (terrain elevation and rate under {len(linear.input_x)} contacts), "
          f"{len(linear.outputs)} outputs")
    print("  damped natural frequencies (Hz): " + ", ".join(f"{f:.3g}" for f in damped))
    if args.matrices:
        print(f"  written to {args.matrices}")


FRF_HZ = np.logspace(np.log10(0.5), np.log10(30.0), 200)       # the ride band


def cmd_frf(args):
    from . import pipeline
    from .solvers.linear import linearize
    if not (math.isfinite(args.speed) and 0 < args.speed <= 180):
        raise InputError(f"--speed must lie in (0, 180] km/h, got {args.speed}")
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            _overrides(args.set), compile_c=False)
    linear = linearize(case.model, case.p, pipeline.equilibrium(case).q, args.stiffness)
    output = args.output or ("seat_acc_y" if "seat_acc_y" in linear.outputs else "hull_acc_y")
    if output not in linear.outputs:
        from .core.parameters import unknown_name_message
        raise InputError(unknown_name_message("output", output, linear.outputs))
    row = linear.outputs.index(output)
    response = linear.profile_response(2 * np.pi * FRF_HZ, args.speed * pipeline.KMH)[row]
    unit = linear.output_units[row]
    figure = None
    if args.plot:
        from .plot import frequency_response
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        figure = str(frequency_response(FRF_HZ, response, args.plot,
                                        f"{args.vehicle} at {args.speed:g} km/h: {output}",
                                        output, unit))
    peak = int(np.argmax(np.abs(response)))
    summary = {"vehicle": args.vehicle, "model": case.vehicle.spec["model"], "output": output,
               "unit": f"{unit}/m", "speed_kmh": args.speed, "f_hz": FRF_HZ.tolist(),
               "magnitude": np.abs(response).tolist(),
               "phase_deg": np.degrees(np.angle(response)).tolist(),
               "peak_f_hz": float(FRF_HZ[peak]), "peak_magnitude": float(abs(response[peak])),
               "figure": figure}
    if args.json:
        print(_json(summary))
        return
    print(f"{args.vehicle} {_layout(case)} at {args.speed:g} km/h: {output} per m of profile, "
          f"{FRF_HZ[0]:g}-{FRF_HZ[-1]:g} Hz; largest {abs(response[peak]):.4g} {unit}/m at "
          f"{FRF_HZ[peak]:.3g} Hz" + (f"; figure {figure}" if figure else ""))


def cmd_spectral(args):
    from . import pipeline
    from .ride.spectral import spectral_ride
    from .solvers.linear import linearize
    if not (math.isfinite(args.speed) and 0 < args.speed <= 180):
        raise InputError(f"--speed must lie in (0, 180] km/h, got {args.speed}")
    psd = None
    if args.iso_class is not None:
        from .ride.spectral import iso_8608_psd
        psd = iso_8608_psd(args.iso_class)
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, _overrides(args.set), seed=args.seed, compile_c=False)
    settled = pipeline.equilibrium(case)
    start = time.perf_counter()
    linear = linearize(case.model, case.p, settled.q)
    linearized = time.perf_counter()
    output = "seat_acc_y" if "seat_acc_y" in linear.outputs else "hull_acc_y"
    estimate = spectral_ride(linear, case.course, args.speed * pipeline.KMH, output, psd)
    course_label = f"ISO 8608 class {args.iso_class}" if psd else case.course.name
    wall = time.perf_counter() - linearized
    figure = None
    if args.plot:
        from .plot import estimated_psd
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        figure = str(estimated_psd(estimate["f_hz"], estimate["psd"], args.plot,
                                   f"{args.vehicle} over {course_label} at "
                                   f"{args.speed:g} km/h: spectral estimate", output))
    summary = {"vehicle": args.vehicle, "model": case.vehicle.spec["model"],
               "course": course_label,
               "course_seed": None if psd else case.course.seed,
               "speed_kmh": args.speed, "output": output,
               **{k: estimate[k] for k in ("rms_g", "absorbed_power_w", "wk_rms_m_s2")},
               "wall_s": wall, "linearize_s": linearized - start, "figure": figure}
    if args.json:
        print(_json(summary))
        return
    print(f"{args.vehicle} {_layout(case)} over {course_label} at {args.speed:g} km/h, "
          f"spectral estimate of {output} in {wall * 1e3:.0f} ms (the linearisation "
          f"{linearized - start:.2f} s; linear about static equilibrium: see "
          "docs/spectral_vs_time.md for how far that holds)")
    print(f"  rms (25 Hz)        {estimate['rms_g']:.4g} g")
    print(f"  absorbed power     {estimate['absorbed_power_w']:.4g} W")
    print(f"  Wk-weighted rms    {estimate['wk_rms_m_s2']:.4g} m/s^2")
    if figure:
        print(f"  figure: {figure}")


def cmd_export(args):
    import csv
    from .io import list_runs, read_result
    from .io.archive import check_not_an_archive, check_writable
    runs = list_runs(args.archive)
    if args.run is not None and args.run not in runs:
        from .core.parameters import unknown_name_message
        raise InputError(unknown_name_message("run", args.run, runs))
    chosen = [args.run] if args.run else runs
    study = _study_table(args.archive)
    if not chosen and not study:
        raise InputError(f"archive {args.archive} holds no runs and no case table")
    written = []
    if args.csv is not None:
        folder = Path(args.csv)
        if folder.exists() and not folder.is_dir():
            raise InputError(f"--csv {folder}: is a file, not a folder")
        check_writable(folder / "x.csv", "--csv")
        folder.mkdir(parents=True, exist_ok=True)
        if study and not args.run:           # a study or nrmm archive: its case table too
            written.append(str(_write_case_table(study, folder)))
        for run_id in chosen:
            columns = read_result(args.archive, run_id).columns()
            path = folder / f"{run_id}.csv"
            with open(path, "w", newline="") as handle:
                writer = csv.writer(handle)
                writer.writerow(list(columns))
                writer.writerow([unit for _, unit in columns.values()])
                writer.writerows(np.column_stack([v for v, _ in columns.values()]).tolist())
            written.append(str(path))
    else:
        if not chosen:
            raise InputError(f"archive {args.archive} holds a case table and no runs: export "
                             "it with --csv DIR")
        check_writable(args.netcdf, "--netcdf")
        if Path(args.netcdf).resolve() == Path(args.archive).resolve():
            raise InputError(f"--netcdf {args.netcdf}: is the archive being exported; the "
                             "export would replace it: give another file name")
        check_not_an_archive(args.netcdf, "--netcdf", "a netCDF export")
        Path(args.netcdf).unlink(missing_ok=True)
        for run_id in chosen:
            read_result(args.archive, run_id).to_xarray().to_netcdf(
                args.netcdf, mode="a", group=run_id, engine="h5netcdf")
        written.append(str(args.netcdf))
    if args.json:
        print(_json({"archive": args.archive, "runs": chosen, "written": written}))
        return
    what = (f"{len(chosen)} run{'s' if len(chosen) > 1 else ''}" if chosen
            else f"the case table ({len(study['rows'])} cases)")
    print(f"exported {what} of {args.archive}: " + ", ".join(written))


def _study_table(archive):
    """The case table of a study or nrmm archive (io.read_study), or None for a run archive."""
    from .io.archive import read_study
    try:
        return read_study(archive)
    except InputError:
        return None


def _write_case_table(study, folder):
    """The case table as CSV (a units row under the names: '-' for labels, the metrics' units
    as their names say them), one row per case."""
    import csv
    from .io.archive import safe_id
    metrics = sorted({key for row in study["rows"] for key in (row.get("metrics") or {})})
    fixed = ["case", "model", "course", "speed_kmh", "t_end", "status", "error", "wall_s"]
    path = Path(folder) / f"{safe_id(str(study.get('name', 'study')))}_cases.csv"
    suffixes = (("_kmh", "km/h"), ("_s", "s"), ("_g", "g"), ("_w", "W"), ("_m_s2", "m/s^2"),
                ("_rad_s2", "rad/s^2"), ("_m_s175", "m/s^1.75"))
    unit = lambda name: "s" if name == "t_end" else next(
        (u for suffix, u in suffixes if name.endswith(suffix)), "-")
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(fixed + metrics)
        writer.writerow([unit(name) for name in fixed + metrics])
        for row in study["rows"]:
            values = row.get("metrics") or {}
            writer.writerow([row.get(key, "") for key in fixed]
                            + [values.get(key, "") for key in metrics])
    return path


def cmd_modes(args):
    from . import pipeline
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            _overrides(args.set))
    settled, modes = pipeline.modes(case, args.stiffness)
    # the thesis's secant frequencies are printed beside the exact linearisation's, mode by mode
    tangent = []
    if args.stiffness == "secant":
        tangent = [{"f_hz": float(f), "mac": float(mac)}
                   for f, mac in zip(*pipeline.tangent_beside(case, settled, modes))]
    if args.plot:
        from .plot import mode_shapes
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        mode_shapes(case.vehicle, case.p, settled.q, modes, args.plot)
    if args.json:
        print(_json({"vehicle": args.vehicle, "model": case.vehicle.spec["model"],
                          "stiffness": args.stiffness, "coordinates": modes.coordinate_names,
                          "equilibrium": settled.as_dict(), "residual": settled.residual,
                          "modes": modes.as_list(),
                          "damped": [{"f_hz": float(f), "damping_ratio": float(z)} for f, z in
                                     zip(modes.damped_f_hz, modes.damping_ratio)],
                          **({"tangent": tangent} if tangent else {})}))
        return
    print(f"{args.vehicle} {_layout(case)}: static equilibrium residual {settled.residual:.2e}")
    beside = f"  {'tangent f (Hz)':>14} {'MAC':>5}" if tangent else ""
    ratios = modes.modal_damping_ratio
    print(f"undamped natural frequencies ({args.stiffness} stiffness), each with its modal "
          "damping ratio; the damped poles (as `linearize` gives them) below")
    print(f"{'mode':>4} {'f (Hz)':>9}  {'zeta':>6}  {'dominant':<10}{beside}".rstrip())
    for k, row in enumerate(modes.as_list(), start=1):
        zeta = f"{ratios[k - 1]:6.3f}" if ratios is not None else f"{'-':>6}"
        line = f"{k:4d} {row['f_hz']:9.3f}  {zeta}  {row['dominant']:<10}"
        if tangent:
            line += f"  {tangent[k - 1]['f_hz']:14.3f} {tangent[k - 1]['mac']:5.2f}"
        print(line.rstrip())
    print("damped, oscillatory poles: " + ", ".join(
        f"{f:.3f} Hz (zeta {z:.3f})" for f, z in zip(modes.damped_f_hz, modes.damping_ratio)))


def cmd_validate(args):
    from . import validate
    bar = _progress(args, unit="step", desc="validate")

    def told(text):
        if bar is not None:
            bar.set_postfix_str(text, refresh=False)
            bar.update()

    if args.bands and not 8 <= args.samples <= 10_000:
        raise InputError(f"--samples must lie in 8 .. 10000 (the influence ranking needs 8), "
                         f"got {args.samples}")
    if args.bands:
        from .bands import salib
        salib()                                   # missing SALib: say so before any work
        executor = _executor(args)
    try:
        report = validate.run(args.out, str(Path(args.out).with_suffix(".md")),
                              predictions=not args.no_predictions, progress=told,
                              absorbed_power=args.absorbed_power)
    finally:
        if bar is not None:
            bar.close()
    if args.bands:
        report["bands"] = _bands(args, executor, report)
    if args.json:
        print(_json(report))
        return
    print(validate.markdown(report["rows"], report["predictions"],
                            report["model_ii_comparison"]))
    if args.bands:
        from .bands import markdown
        print(markdown(report["bands"]))
        print(f"band figure: {report['bands']['figure']}")
    print(f"archive: {report['archive']}; report: {report['report']}")


def _bands(args, executor, report) -> dict:
    """`validate --bands`: the bands of validate's conditions and config B's MODEL III
    frequencies, into the archive, the report and a figure beside them."""
    from . import validate
    from .bands import markdown, run_bands
    from .io import write_report
    from .plot import band_chart
    folder = Path(args.out).parent
    bar = StudyProgress(args)
    try:
        bands = run_bands(validate.band_conditions(), args.samples, args.seed, executor,
                          args.workers, folder, progress=bar,
                          frequencies_of=("m113a1-B", validate.FREQUENCY_TARGETS[("III", "B")]))
    finally:
        bar.close()
    text = markdown(bands)
    write_report(args.out, "bands", bands, text)
    with open(report["report"], "a") as handle:
        handle.write(text)
    bands["figure"] = str(band_chart(bands, Path(args.out).with_name(
        Path(args.out).stem + "_bands.png")))
    return bands


def cmd_limits(args):
    from .components.terrain import RANDOM_COURSES
    from .io import write_report
    from .speeds import STATIONARY_S, limiting_speed, limiting_speeds
    low, high = args.bracket
    if not (0 < low < high):
        raise InputError(f"--bracket needs 0 < LOW < HIGH km/h, got {low:g} {high:g}")
    if args.t_end is not None and not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end:g}")
    course = args.course or {"shock": "half-round-8in", "ride": "lete48"}[args.kind]
    parametric = course.startswith("random:")
    random = course in RANDOM_COURSES or parametric
    if args.seeds is not None and not (random and args.seeds >= 1):
        raise InputError("--seeds needs a synthetic random course "
                         f"({', '.join(RANDOM_COURSES)}, random:RMS) and a count >= 1")
    bar = _progress(args, unit="run", desc=f"{args.kind} limit")

    def told(speed, value):                 # every run of the bracketed search
        if bar is not None:
            bar.set_postfix_str(f"{speed:.1f} km/h: {value:.3g}", refresh=False)
            bar.update()

    # a parametric random course is long (nrmm's): its ride runs take the stationary window
    options = {"kind": args.kind, "bracket": (low, high), "t_end": args.t_end,
               "model": args.model, "progress": told,
               "stationary_s": STATIONARY_S if parametric and args.kind == "ride" else None,
               "absorbed_power": args.absorbed_power}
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
        from .plot import speed_sweep
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        report["figure"] = str(speed_sweep([r for _, r in results], args.plot,
                                           f"{args.vehicle} on {course}"))
    write_report(args.out, f"{args.kind}_limiting_speed_{args.vehicle}_{course}", report)
    if args.json:
        print(_json(report))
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


def _inches(text):
    """--rms / --heights: comma-separated inches, or 'none'."""
    if text.strip().lower() == "none":
        return ()
    try:
        return tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of inches (e.g. 1,2,3)") \
            from None


def _executor(args):
    from .solvers.executors import DaskCluster, LocalPool
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    return DaskCluster(args.scheduler, args.workers) if args.scheduler or args.dask \
        else LocalPool(args.workers)


def cmd_nrmm(args):
    from .io.archive import check_target
    from .nrmm import HEIGHTS_IN, RMS_IN, plan_nrmm, run_nrmm
    from .plot import nrmm_curves
    plan = plan_nrmm(args.vehicle, args.model, RMS_IN if args.rms is None else args.rms,
                     HEIGHTS_IN if args.heights is None else args.heights, args.seeds,
                     absorbed_power=args.absorbed_power)
    out = Path(args.out or f"results/{plan.name}.h5")
    check_target(out)
    figure = Path(args.plot or out.with_suffix(".png"))
    executor = _executor(args)
    bar = _progress(args, unit="limit", desc="limits")

    def told(done, total):
        if bar is not None:
            bar.total = total
            bar.update(done - bar.n)

    try:
        report = run_nrmm(plan, out, executor, told, args.retry_failed)
    finally:
        if bar is not None:
            bar.close()
    figure.parent.mkdir(parents=True, exist_ok=True)
    label = f"{plan.spec['name']} MODEL {args.model or plan.spec['default_model']}"
    report["figure"] = str(nrmm_curves(report, figure, f"{label}: NRMM ride and shock curves"))
    if args.json:
        print(_json(report))
        return
    top = report["bracket_kmh"][1]
    retried = f", {report['retried']} of them again" if report["retried"] else ""
    print(f"{args.vehicle}: {report['searches']} limits ({report['kept']} from the archive, "
          f"{report['ran']} searched now{retried} on {report['executor']}, {report['runs']} runs, "
          f"{report['wall_s']:.0f} s); speeds {report['bracket_kmh'][0]:g}-{top:g} km/h")
    if report["ride"]:
        print(f"ride-limiting speed (6 W at the {report['ride'][0]['measured_at']}), "
              f"{report['stationary_s']:g} s stationary runs:")
        print(f"  {'rms in':>7s} {'NRMM rms in':>12s} {'km/h':>7s} {'sd':>5s} {'range':>12s}"
              "  per seed")
        number = lambda v, form: "-" if v is None else format(v, form)
        for r in report["ride"]:
            spread = (f"{r['min_kmh']:.1f}-{r['max_kmh']:.1f}" if r["found"] else "-")
            print(f"  {r['rms_in']:7.2f} {r['rms_nrmm_in']:12.2f} "
                  f"{number(r['speed_kmh'], '7.1f'):>7s} {number(r['std_kmh'], '5.1f'):>5s} "
                  f"{spread:>12s}  "
                  + ", ".join(number(v, ".1f") for v in r["by_seed"])
                  + (f"  ({r['note']})" if r["note"] else ""))
    if report["shock"]:
        print(f"shock-limiting speed (2.5 g at the {report['shock'][0]['measured_at']}):")
        for r in report["shock"]:
            speed = "-" if r["speed_kmh"] is None else f"{r['speed_kmh']:.1f} km/h"
            print(f"  {r['height_in']:5.1f} in  {speed}" + (f"  ({r['note']})" if r["note"]
                                                            else ""))
    print(f"archive: {report['archive']}; curves: {report['csv']}; figure: {report['figure']}")


def cmd_courses(args):
    from .components.terrain import COURSES, course, nrmm_roughness, rms_roughness
    rows = []
    for name in COURSES:
        profile = course(name)
        steps = np.diff(profile.x)
        spacing = float(np.median(steps))
        # Table 3.1's rms roughness is that of a random or periodic course (evenly spaced
        # points); an obstacle's (the half-rounds': R sqrt(2/3) over the base) is not listed
        even = bool(np.allclose(steps, spacing))
        rows.append({"name": name, "length_m": profile.length, "points": int(profile.x.size),
                     "spacing_m": spacing if even else None,
                     "rms_roughness_m": rms_roughness(profile.y) if even else None,
                     "rms_nrmm_m": nrmm_roughness(profile) if even else None,
                     "synthetic": profile.synthetic, "description": profile.description})
    report = {"courses": rows, "parametric": PARAMETRIC_HELP}
    if args.plot:
        from .plot import course_spectra
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        report["figure"] = str(course_spectra(args.plot))
    if args.json:
        print(_json(report))
        return
    print(f"{'course':16s} {'length m':>9s} {'spacing m':>10s} {'rms m':>7s} {'NRMM m':>7s}"
          "  origin")
    number = lambda value, form: "-" if value is None else format(value, form)
    for r in rows:
        origin = "SYNTHETIC" if r["synthetic"] else "as published"
        print(f"{r['name']:16s} {r['length_m']:9.2f} {number(r['spacing_m'], '10.4f'):>10s} "
              f"{number(r['rms_roughness_m'], '7.4f'):>7s} {number(r['rms_nrmm_m'], '7.4f'):>7s}"
              f"  {origin}: {r['description']}")
    print(f"rms: about the mean (Table 3.1); NRMM: wavelengths over 3 m removed first. "
          f"Parametric: {PARAMETRIC_HELP}.")
    if args.plot:
        print(f"figure: {report['figure']}")


def cmd_bench(args):
    from . import bench
    report = (bench.run(("obstacle-6in",), repeats=1, with_scaling=False) if args.quick
              else bench.run())
    if args.json:
        print(_json(report))
        return
    count = lambda value: "-" if value is None else str(value)
    for c in report["cases"]:
        print(f"{c['name']}: {c['sim_time_s']:g} s simulated; cold compile {c['compile_s']:.1f} s; "
              f"one right-hand side {c['rhs_us']:.0f} us, one Jacobian {c['jacobian_us']:.0f} us "
              f"({c['jacobian_in_rhs']:.1f} right-hand sides)")
        print(f"  {'integrator':11s}{'wall s':>9s}{'x real':>8s}{'steps':>7s}{'rhs':>7s}"
              f"{'Jac':>6s}{'etf':>6s}{'/ default':>11s}{'seat g':>8s}{'rms g':>7s}"
              f"{'pitch':>7s}")
        for row in c["integrators"]:
            m = row["metrics"]
            print(f"  {row['integrator']:11s}{row['wall_s']:9.3f}"
                  f"{c['sim_time_s'] / row['wall_s']:8.2f}{count(row['nsteps']):>7s}"
                  f"{row['nfevals']:7d}{row['njevals']:6d}{count(row['netfails']):>6s}"
                  f"{row['speedup_vs_default']:11.2f}{m['seat_peak_g']:8.3f}"
                  f"{m['seat_rms_g']:7.3f}{m['pitch_rms_rad_s2']:7.3f}")
        ivp = c["solve_ivp"]
        print(f"  {c['integrator']} is {c['speedup_vs_solve_ivp']:.1f}x solve_ivp BDF on the same "
              f"compiled functions (first {ivp['window_s']:g} s: {ivp['wall_s']:.2f} s, "
              f"{ivp['nfev']} rhs, {ivp['njev']} Jacobians) and "
              f"{c['speedup_vs_microvax']:.0f}x the MicroVAX ({c['microvax_s']:g} s); "
              f"{c['archive_mb_per_run']:.2f} MB archived per run")
    for row in report.get("scaling", []):
        extra = (f", rhs {row['rhs_us']:.0f} us, Jacobian {row['jacobian_us']:.0f} us, "
                 f"{row['coordinates']} coordinates" if "rhs_us" in row else "")
        print(f"scaling: {row['vehicle']} ({row['stations']} stations) {row['course']} "
              f"{row['sim_time_s']:g} s in {row['wall_s']:.3f} s, {row['nfevals']} rhs{extra}")
    a = report["assembly"]
    if a.get("sympy_s"):
        print(f"assembly of M and F (hull + 5 trailing arms): kernel {a['kernel_s'] * 1e3:.1f} ms, "
              f"sympy LagrangesMethod {a['sympy_s']:.2f} s ({a['speedup']:.0f}x); natural "
              f"frequencies agree to {a['max_f_difference_rel']:.1e}")
    print(f"peak memory {report['peak_rss_mb']:.0f} MB")


class StudyProgress:
    """Cases done (and failed) of the study's total."""

    def __init__(self, args):
        self.bar = _progress(args, unit="case", desc="cases")

    def __call__(self, ok, failed, remaining):
        if self.bar is not None:
            self.bar.total = ok + failed + remaining
            self.bar.set_postfix(failed=failed, refresh=False)
            self.bar.update(ok + failed - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def cmd_sweep(args):
    from .study import MAX_CASES, load_study, run_study
    if args.max_cases is not None and args.max_cases < 1:
        raise InputError(f"--max-cases must be a positive count, got {args.max_cases}")
    executor = _executor(args)
    study = load_study(args.study, args.max_cases or MAX_CASES)
    out = args.out or f"results/{study.name}.h5"
    if args.out is None:
        from .io.archive import check_target
        check_target(out)
    bar = StudyProgress(args)
    try:
        summary = run_study(study, out, executor, args.workers, bar, args.retry_failed)
    finally:
        bar.close()
    if args.json:
        print(_json(summary))
        return
    print(f"{study.name}: {summary['ok']} cases done, {summary['failed']} failed "
          f"({summary['kept']} kept from an earlier run, {summary['ran']} run now on "
          f"{summary['executor']}, {summary['wall_s']:.0f} s); archive {out}")


def cmd_report(args):
    from .io import read_study
    from .plot import study_figures
    from .study import case_label, case_table
    info = read_study(args.archive)
    table, rows = case_table(info, args.sort)
    folder = Path(args.figures) if args.figures else Path(args.archive).parent
    folder.mkdir(parents=True, exist_ok=True)
    labels = {row["case"]: case_label(row, info["parameters"]) for row in info["rows"]}
    figures = [str(f) for f in study_figures(args.archive, info, labels, folder)]
    summary = {"study": info["name"], "cases_total": info["cases_total"], "rows": rows,
               "table": table, "figures": figures}
    if args.json:
        print(_json(summary))
        return
    print(summary["table"])
    for figure in summary["figures"]:
        print(f"figure: {figure}")


def cmd_sensitivities(args):
    from . import pipeline
    from .sensitivities import metric_sensitivities
    if not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end}")
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, _overrides(args.set))
    for name in args.param:
        case.model.parameters[name]                       # a typo: one line, exit 2
    gradients, metrics = metric_sensitivities(case, args.param, args.t_end, args.method)
    if args.json:
        print(_json({"vehicle": args.vehicle, "course": case.course.name,
                          "speed_kmh": args.speed, "method": args.method, "metrics": metrics,
                          "gradients": gradients}))
        return
    print(f"{args.vehicle} over {case.course.name} at {args.speed:g} km/h "
          f"({args.method}): d metric / d parameter")
    print(f"{'metric':20s}{'value':>12s}" + "".join(f"{name:>16s}" for name in args.param))
    for metric, row in gradients.items():
        print(f"{metric:20s}{metrics[metric]:12.4g}"
              + "".join(f"{row[name]:16.4g}" for name in args.param))


def cmd_simulate(args):
    from . import pipeline
    from .io import write_run
    from .solvers import Result
    if args.t_end is not None and not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end}")
    if args.rtol is not None and not (1e-12 < args.rtol < 0.1):
        raise InputError(f"--rtol must lie between 1e-12 and 0.1, got {args.rtol}")
    start = time.perf_counter()
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, _overrides(args.set), seed=args.seed)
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
        from .plot import band_spectrum, component_traces, ride_traces, spectra
        from .plot.figures import run_title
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
            from .plot import force_path_chart
            figures.append(force_path_chart(result.t, forces.path.names, forces.parts,
                                            forces.shares,
                                            stem.with_name(stem.stem + "_forces.png"), title))
    if args.animate:
        from .plot import animate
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
        print(_json(summary))
        return
    print(f"{args.vehicle} {_layout(case)} over {case.course.name} at {args.speed:g} km/h, "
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


FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".eps",
                   ".ps")


def _check_targets(args):
    """Every output the command was given is checked before any work starts (one line and exit
    2, not a traceback after minutes of computing)."""
    from .io.archive import check_archive_name, check_target, check_writable
    if getattr(args, "out", None) is not None:
        check_target(args.out)
        check_archive_name(args.out)
    for option, suffixes in (("plot", FIGURE_SUFFIXES), ("animate", (".gif",))):
        path = getattr(args, option, None)
        if path is None:
            continue
        if Path(path).suffix.lower() not in suffixes:
            raise InputError(f"--{option} {path}: the file name must end in "
                             f"{', '.join(suffixes)}")
        check_writable(path, f"--{option}")
    figures = getattr(args, "figures", None)
    if figures is not None and Path(figures).exists() and not Path(figures).is_dir():
        raise InputError(f"--figures {figures}: is a file, not a folder")


def one_line(message) -> str:
    """`message` as one printable line: a user's text echoed in it (a key, a file name, an
    argument) may hold line breaks or other control characters; they are shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(message).strip())


class _OneLine(logging.Formatter):
    """`ridsim: warning: ...`: the library's messages in the CLI's one-line form."""

    def format(self, record):
        return f"ridsim: {record.levelname.lower()}: {one_line(record.getMessage())}"


def logging_level(quiet=False, verbose=False) -> int:
    """-q: errors only (no warnings, no progress, no compile line); -v: the library's info and
    debug messages too; else warnings."""
    return logging.ERROR if quiet else logging.DEBUG if verbose else logging.WARNING


def _warnings_to_stderr(level):
    """The library's messages (logger ridsim_sym) as `ridsim: <level>: ...` lines."""
    log = logging.getLogger("ridsim_sym")
    handler = logging.StreamHandler(sys.stderr)       # this call's stderr (a test swaps it)
    handler.setFormatter(_OneLine())
    log.handlers = [handler]
    log.propagate = False
    log.setLevel(level)


def _install_interrupts():
    """The first Ctrl-C (SIGINT) ends the job cleanly: KeyboardInterrupt, workers told to stop,
    the archive as its last atomic write left it (resumable). A second one, or a SIGTERM or
    SIGHUP during that clean-up, ends the process at once (a pool waiting on its workers
    would otherwise hang there): workers end with their parent (solvers/executors.py), a write
    cut short leaves only a scratch file the next run removes."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return lambda: None                     # signals are the main thread's
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {n: signal.getsignal(getattr(signal, n)) for n in names}

    def at_once(signum, frame):
        print("ridsim: interrupted again: ending now", file=sys.stderr, flush=True)
        os._exit(130)

    def first(signum, frame):
        for name in names:
            signal.signal(getattr(signal, name), at_once)
        raise KeyboardInterrupt

    def restore():                              # main() called in-process gives them back
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)

    signal.signal(signal.SIGINT, first)
    return restore


def main(argv=None):
    commands = {"vehicles": cmd_vehicles, "courses": cmd_courses, "modes": cmd_modes,
                "schema": cmd_schema, "params": cmd_params,
                "linearize": cmd_linearize, "frf": cmd_frf, "spectral": cmd_spectral,
                "export": cmd_export,
                "simulate": cmd_simulate,
                "bench": cmd_bench, "validate": cmd_validate, "limits": cmd_limits,
                "nrmm": cmd_nrmm,
                "sweep": cmd_sweep, "report": cmd_report, "sensitivities": cmd_sensitivities}
    from .core.compile import announce_to
    argv = sys.argv[1:] if argv is None else list(argv)
    # figures go to files: the CLI needs no display (the library leaves the backend alone)
    os.environ.setdefault("MPLBACKEND", "Agg")
    # --debug, -q/--quiet and -v/--verbose are taken anywhere on the line
    debug = "--debug" in argv or os.environ.get("RIDSIM_DEBUG") == "1"
    quiet = bool({"-q", "--quiet"} & set(argv))
    verbose = bool({"-v", "--verbose"} & set(argv))
    argv = [a for a in argv if a not in ("--debug", "-q", "--quiet", "-v", "--verbose")]
    _warnings_to_stderr(logging_level(quiet, verbose))
    restore = _install_interrupts()
    from .io import archive
    archive.command_line = " ".join(["ridsim", *argv])
    try:
        args = _parser().parse_args(argv)
        args.quiet = quiet
        _check_targets(args)
        # a cold build takes a while: say so on stderr, except for --json and --quiet
        announce_to(None if getattr(args, "json", False) or quiet
                    else lambda text: print(text, file=sys.stderr, flush=True))
        commands[args.command](args)
    except RidsimError as error:
        print(f"ridsim: error: {one_line(error)}", file=sys.stderr)
        return error.exit_code
    except BrokenPipeError:
        # the reader went away (`| head`): end quietly, and keep Python's own flush at exit
        # from failing on the closed pipe
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("ridsim: interrupted", file=sys.stderr)
        return 130
    except Exception as error:                     # a bug: one line, the traceback on request
        if debug:
            raise
        print(f"ridsim: internal error: {type(error).__name__}: {one_line(error)} — a bug in "
              "ridsim_sym; run with --debug for the traceback", file=sys.stderr)
        return 1
    finally:
        announce_to(None)
        restore()
    return 0


if __name__ == "__main__":
    sys.exit(main())
