"""`modes`, `linearize`, `frf`, `spectral`: the vehicle about its static equilibrium."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from .options import course_options, layout_of, overrides, to_json, vehicle_options


def add(sub):
    modes = sub.add_parser("modes", help="static equilibrium, natural frequencies, mode shapes")
    vehicle_options(modes)
    _stiffness_option(modes)
    modes.add_argument("--plot", default=None, help="PNG of the mode shapes on the outline")

    linear = sub.add_parser("linearize", help="the linearised model at static equilibrium: "
                                              "M, C, K and the state space A, B, C, D with the "
                                              "terrain under every contact as inputs")
    vehicle_options(linear)
    _stiffness_option(linear)
    linear.add_argument("--out", dest="matrices", default=None,
                        help=".mat (MATLAB, scipy.io.savemat), .npz or .h5 file of the matrices "
                             "and the names and units of states, inputs and outputs")
    linear.add_argument("--input", default="elevation-and-rate",
                        choices=["elevation-and-rate", "elevation"],
                        help="the inputs: each contact's terrain elevation and its rate "
                             "(default), or the elevation alone with the rate folded in "
                             "(descriptor form E x' = A x + B u where an output feels the rate "
                             "at once; E is then in the file)")
    linear.add_argument("--outputs", default=None, metavar="NAME,...",
                        help="keep only these outputs (default: every named output)")

    frf = sub.add_parser("frf", help="frequency response per unit terrain elevation (one "
                                     "profile, wheelbase delays), from the linearised model")
    vehicle_options(frf)
    frf.add_argument("--speed", type=float, default=14.3, help="km/h (default 14.3)")
    frf.add_argument("--output", default=None,
                     help="a named output (default seat_acc_y, or hull_acc_y without a seat)")
    _stiffness_option(frf)
    frf.add_argument("--plot", default=None, help="PNG of magnitude and phase")

    spectral = sub.add_parser("spectral", help="spectral ride estimate: the course's PSD "
                                               "through the linearised model (milliseconds)")
    vehicle_options(spectral)
    course_options(spectral, "lete48", 13.5,
                   seed_help="the sample of a synthetic random course (default 0)")
    spectral.add_argument("--plot", default=None, help="PNG of the estimated seat PSD")
    spectral.add_argument("--iso-class", default=None, metavar="A-H",
                          help="an ISO 8608 class mean (waviness 2) instead of the course's "
                               "own PSD")


def _stiffness_option(parser):
    parser.add_argument("--stiffness", default="tangent", choices=["tangent", "secant"],
                        help="tangent: the exact linearisation (default); secant: the "
                             "thesis's secant-stiffness matrix")


def _speed_in_range(speed):
    if not (math.isfinite(speed) and 0 < speed <= 180):
        raise InputError(f"--speed must lie in (0, 180] km/h, got {speed}")


def cmd_modes(args):
    from .. import pipeline
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            overrides(args.set))
    settled, modes = pipeline.modes(case, args.stiffness)
    # the thesis's secant frequencies are printed beside the exact linearisation's, mode by mode
    tangent = []
    if args.stiffness == "secant":
        tangent = [{"f_hz": float(f), "mac": float(mac)}
                   for f, mac in zip(*pipeline.tangent_beside(case, settled, modes))]
    if args.plot:
        from ..plot import mode_shapes
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        mode_shapes(case.vehicle, case.p, settled.q, modes, args.plot)
    if args.json:
        print(to_json({"vehicle": args.vehicle, "model": case.vehicle.spec["model"],
                          "stiffness": args.stiffness, "coordinates": modes.coordinate_names,
                          "equilibrium": settled.as_dict(), "residual": settled.residual,
                          "modes": modes.as_list(),
                          "damped": [{"f_hz": float(f), "damping_ratio": float(z)} for f, z in
                                     zip(modes.damped_f_hz, modes.damping_ratio)],
                          **({"tangent": tangent} if tangent else {})}))
        return
    print(f"{args.vehicle} {layout_of(case)}: static equilibrium residual {settled.residual:.2e}")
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


def cmd_linearize(args):
    from .. import pipeline
    from ..io.archive import check_not_an_archive, check_writable
    from ..solvers.linear import linearize
    if args.matrices is not None:
        if Path(args.matrices).suffix not in (".mat", ".npz", ".h5"):
            raise InputError(f"--out {args.matrices}: the file name must end in .mat, .npz or "
                             ".h5")
        check_writable(args.matrices, "--out")
        check_not_an_archive(args.matrices, "--out", "a linear model's matrices file")
    # nothing to integrate: the model stays on CasADi's VM (no compile)
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            overrides(args.set), compile_c=False)
    settled = pipeline.equilibrium(case)
    linear = linearize(case.model, case.p, settled.q, args.stiffness)
    if args.outputs:
        linear = linear.select([name.strip() for name in args.outputs.split(",") if name.strip()])
    if args.input == "elevation":
        linear = linear.elevation_only()
    if args.matrices is not None:
        Path(args.matrices).parent.mkdir(parents=True, exist_ok=True)
        linear.save(args.matrices)
    n = len(case.model.coordinate_names) * 2        # the mechanical states' poles
    eigen = np.linalg.eigvals(linear.A[:n, :n])
    damped = np.sort(eigen[eigen.imag > 1e-9].imag) / (2 * np.pi)
    summary = {"vehicle": args.vehicle, "model": case.vehicle.spec["model"],
               "stiffness": args.stiffness, "states": linear.states, "inputs": linear.inputs,
               "outputs": linear.outputs, "state_units": linear.state_units,
               "input_units": linear.input_units, "output_units": linear.output_units,
               "input_x_m": linear.input_x.tolist(), "shape": {
                   name: list(getattr(linear, name).shape) for name in "ABCD"},
               "damped_f_hz": damped.tolist(), "file": args.matrices,
               "input_form": args.input, "descriptor": linear.E is not None}
    if args.json:
        print(to_json(summary))
        return
    inputs = ("terrain elevation and rate" if linear.with_rates else "terrain elevation")
    form = " in descriptor form (E x' = A x + B u)" if linear.E is not None else ""
    print(f"{args.vehicle} {layout_of(case)} linearised at static equilibrium "
          f"({args.stiffness} stiffness){form}: {len(linear.states)} states, "
          f"{len(linear.inputs)} inputs ({inputs} under {len(linear.input_x)} contacts), "
          f"{len(linear.outputs)} outputs")
    print("  damped natural frequencies (Hz): " + ", ".join(f"{f:.3g}" for f in damped))
    if args.matrices:
        print(f"  written to {args.matrices}")



FRF_HZ = np.logspace(np.log10(0.5), np.log10(30.0), 200)       # the ride band


def cmd_frf(args):
    from .. import pipeline
    from ..solvers.linear import linearize
    _speed_in_range(args.speed)
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track, 0.0,
                            overrides(args.set), compile_c=False)
    linear = linearize(case.model, case.p, pipeline.equilibrium(case).q, args.stiffness)
    output = args.output or ("seat_acc_y" if "seat_acc_y" in linear.outputs else "hull_acc_y")
    if output not in linear.outputs:
        from ..core.parameters import unknown_name_message
        raise InputError(unknown_name_message("output", output, linear.outputs))
    row = linear.outputs.index(output)
    response = linear.profile_response(2 * np.pi * FRF_HZ, args.speed * pipeline.KMH)[row]
    unit = linear.output_units[row]
    figure = None
    if args.plot:
        from ..plot import frequency_response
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
        print(to_json(summary))
        return
    print(f"{args.vehicle} {layout_of(case)} at {args.speed:g} km/h: {output} per m of profile, "
          f"{FRF_HZ[0]:g}-{FRF_HZ[-1]:g} Hz; largest {abs(response[peak]):.4g} {unit}/m at "
          f"{FRF_HZ[peak]:.3g} Hz" + (f"; figure {figure}" if figure else ""))


def cmd_spectral(args):
    from .. import pipeline
    from ..ride.spectral import spectral_ride
    from ..solvers.linear import linearize
    _speed_in_range(args.speed)
    psd = None
    if args.iso_class is not None:
        from ..ride.spectral import iso_8608_psd
        psd = iso_8608_psd(args.iso_class)
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, overrides(args.set), seed=args.seed, compile_c=False)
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
        from ..plot import estimated_psd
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
        print(to_json(summary))
        return
    print(f"{args.vehicle} {layout_of(case)} over {course_label} at {args.speed:g} km/h, "
          f"spectral estimate of {output} in {wall * 1e3:.0f} ms (the linearisation "
          f"{linearized - start:.2f} s; linear about static equilibrium: see "
          "docs/spectral_vs_time.md for how far that holds)")
    print(f"  rms (25 Hz)        {estimate['rms_g']:.4g} g")
    print(f"  absorbed power     {estimate['absorbed_power_w']:.4g} W")
    print(f"  Wk-weighted rms    {estimate['wk_rms_m_s2']:.4g} m/s^2")
    if figure:
        print(f"  figure: {figure}")
