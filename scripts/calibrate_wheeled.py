"""Calibrate the SFAV and M923 estimates against Tables 6.2 and 6.4 (data_and_targets.md sec 4)
and print the result table (docs/calibration.md holds it). Rerun with

    .venv/bin/python scripts/calibrate_wheeled.py [--write docs/calibration_wheeled.md]

Fitted (only these): the linear suspension rates that stand in for the Fig 6.3 / 6.7 curves
(SFAV: front and rear; M923: front and the bogie wheels' units). The M923's printed pitch
inertia, 2 076 kg m^2, puts its pitch mode near 10 Hz; fitted together with the springs it
comes out 32 156, so the file reads it as 32 076 (a lost leading digit) and only the springs
are fitted here. Least squares on log frequency over all of each table's modes, matched in
ascending order (the thesis labels M923's lower modes as mixtures); secant stiffness.

The M923 does not reach all six within 3 %. The dual-wheel contact's secant rate at the static
load (about 1.1 MN/m from K_rw = 3.3 MN/m/rad) alone puts a 619 kg bogie wheel near 6.8 Hz, so
the bogie units can add little, and the body and beam modes then need rates the wheel modes do
not allow. Linear rates standing in for the Fig 6.7 curves (which stiffen into their stops) are
the likely shortfall; the SFAV, with no such conflict, fits all four modes within 0.3 %.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ridsim_sym import pipeline  # noqa: E402

CASES = {
    "sfav": {"targets": [1.37, 1.71, 11.2, 12.5], "fit": {"susp1_k": ["susp1_k"],
                                                          "susp2_k": ["susp2_k"]}},
    "m923": {"targets": [1.58, 1.82, 5.94, 6.70, 7.62, 18.0],
             "fit": {"susp1_k": ["susp1_k"], "bogie_k": ["susp2_k", "susp3_k"]}},
}


def evaluate(case, overrides, stiffness="secant"):
    case.p = case.model.p(overrides)
    _, modes = pipeline.modes(case, stiffness=stiffness)
    return np.sort(modes.f_hz)


def calibrate(name):
    spec = CASES[name]
    case = pipeline.prepare(name, "flat")
    names = case.model.parameters.names
    start = {key: case.p[names.index(params[0])] for key, params in spec["fit"].items()}
    keys = list(start)

    def overrides_of(x):
        return {param: float(np.exp(v)) for key, v in zip(keys, x)
                for param in spec["fit"][key]}

    def residual(x):
        return np.log(evaluate(case, overrides_of(x)) / spec["targets"])

    solution = least_squares(residual, np.log([start[k] for k in keys]), diff_step=1e-4)
    fitted = overrides_of(solution.x)
    secant, tangent = evaluate(case, fitted), evaluate(case, fitted, "tangent")
    return {key: fitted[spec["fit"][key][0]] for key in keys}, spec["targets"], secant, tangent


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", default=None)
    args = parser.parse_args()
    lines = []
    for name in CASES:
        fitted, targets, secant, tangent = calibrate(name)
        lines.append(f"{name}: fitted " + ", ".join(f"{k} = {v:.6g}" for k, v in fitted.items()))
        lines += ["", "| vehicle | target Hz | secant Hz | error % | tangent Hz |", "|---|---|---|---|---|"]
        lines += [f"| {name} | {t:.3f} | {s:.3f} | {100 * (s / t - 1):+.1f} | {g:.3f} |"
                  for t, s, g in zip(targets, secant, tangent)]
        lines.append("")
    text = "\n".join(lines)
    print(text)
    if args.write:
        Path(args.write).write_text("# SFAV and M923 calibration (scripts/calibrate_wheeled.py)\n\n"
                                    + (__doc__ or "") + "\n" + text + "\n")


if __name__ == "__main__":
    main()
