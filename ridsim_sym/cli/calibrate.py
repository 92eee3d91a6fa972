"""`calibrate`: a vehicle's estimates fitted to the user's measured runs, written as an overlay
vehicle file (ridsim_sym/calibrate.py; docs/measurements_file.md)."""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError
from .options import json_option, progress_bar, to_json


def add(sub):
    cal = sub.add_parser("calibrate", help="fit a vehicle's estimates to your own measured runs; "
                                           "writes an overlay vehicle file")
    cal.add_argument("vehicle", help="a bundled vehicle's name or a vehicle file")
    cal.add_argument("measurements", help="the measurements file (TOML: `ridsim schema "
                                          "--measurements`, docs/measurements_file.md)")
    cal.add_argument("--estimates", default=None, metavar="NAME,...",
                     help="the estimates fitted (default: every one with a range that sets the "
                          "model's parameters: the vehicle file's [[estimates]] with a range)")
    cal.add_argument("--overlay", default=None, metavar="FILE.toml",
                     help="the overlay vehicle file written (default: beside the measurements, "
                          "MEASUREMENTS-calibrated.toml); an existing one is kept unless --force")
    cal.add_argument("--force", action="store_true", help="replace an existing overlay file")
    cal.add_argument("--step", type=float, default=0.02,
                     help="the difference step on each estimate's log scale (default 0.02)")
    json_option(cal)


def cmd_calibrate(args):
    from ..calibrate import calibrate, write_overlay
    from ..io import archive
    measurements = Path(args.measurements)
    overlay = Path(args.overlay) if args.overlay else measurements.with_name(
        measurements.stem + "-calibrated.toml")
    if not overlay.name.endswith(".toml"):              # said before minutes of runs
        raise InputError(f"--overlay {overlay}: an overlay vehicle file ends in .toml")
    if overlay.exists() and not args.force:
        raise InputError(f"{overlay} exists (an earlier calibration?): give another "
                         "--overlay, or --force to replace it")
    names = None
    if args.estimates is not None:
        names = [n.strip() for n in args.estimates.split(",") if n.strip()]
        if not names:
            raise InputError("--estimates: give estimate names, separated by commas")
    bar = progress_bar(args, total=None, bar_format="{desc} [{elapsed}]")
    tell = None if bar is None else (lambda text: bar.set_description_str(text))
    try:
        fit = calibrate(args.vehicle, measurements, names, step=args.step, progress=tell)
    finally:
        if bar is not None:
            bar.close()
    write_overlay(fit, overlay, archive.command_line, force=args.force)
    fit["overlay"] = str(overlay)
    if args.json:
        print(to_json(fit))
        return
    _print(fit)


def _print(fit):
    print(f"{fit['vehicle']} fitted to {fit['measurements']}: {fit['metrics_fitted']} measured "
          f"metrics, {fit['runs_made']} runs in {fit['wall_s']:.0f} s; chi-square "
          f"{fit['chi2']:.3g} on {fit['dof']} degrees of freedom (file's values: "
          f"{fit['cost_file']:.3g})")
    print(f"\n{'estimate':24s}{'file':>12s}{'fitted':>12s}{'std error':>12s}"
          f"{'5-95 %':>24s}  unit")
    for e in fit["estimates"]:
        if not e["identified"]:
            print(f"{e['name']:24s}{e['file_value']:12.4g}{'not identified':>24s}")
            continue
        band = f"{e['p5']:.4g} .. {e['p95']:.4g}"
        print(f"{e['name']:24s}{e['file_value']:12.4g}{e['value']:12.4g}{e['se']:12.3g}"
              f"{band:>24s}  {e['unit']}")
    names = [n for n in fit["correlations"]]
    if len(names) > 1:
        print("\ncorrelations: " + "; ".join(
            f"{a} / {b} {fit['correlations'][a][b]:+.2f}"
            for i, a in enumerate(names) for b in names[i + 1:]))
    print(f"\n{'run':20s}{'metric':20s}{'measured':>10s}{'file %':>9s}{'fitted %':>10s}"
          f"{'left out %':>12s}")
    for run in fit["runs"]:
        for metric, row in run["metrics"].items():
            loo = row.get("loo_pct")
            print(f"{run['name']:20s}{metric:20s}{row['measured']:10.4g}{row['file_pct']:+9.1f}"
                  f"{row['residual_pct']:+10.1f}"
                  + (f"{loo:+12.1f}" if loo is not None and math.isfinite(loo) else ""))
    for warning in fit["warnings"]:
        print(f"warning: {warning}")
    print(f"\noverlay written: {fit['overlay']} (extends the vehicle; run it as "
          f"`ridsim simulate {fit['overlay']} ...`)")
