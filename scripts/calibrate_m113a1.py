"""Calibrate the M113A1's estimated values against the disclosed targets (data_and_targets.md
sec 4) and print the table that docs/calibration.md holds. Anyone can rerun it:

    .venv/bin/python scripts/calibrate_m113a1.py [--write docs/calibration.md]

What is fitted (and only this), with the secant stiffness of the thesis's sec 2.6:
  * K_EQUIVALENT, the equivalent vertical spring of MODEL I (Fig 3.15 is a figure only), and
    I_h unladen (OCR-damaged) to config B's MODEL I bounce and pitch (Table 3.5);
  * I_h laden (lost in the OCR) to config A's MODEL I pitch;
  * ARM_CG, the road arm + wheel c.g. distance from the torsion bar (not in Table 5.1), to the
    mean of config B's five MODEL III arm frequencies (Table 5.3);
  * SHOCK_INCLINED, the level of the Fig 3.17 shock absorber curve (a figure only), by one scale
    on the curve, to the one disclosed transient run: config B MODEL III over the 6" half-round
    at 14.3 km/h, 2.5 s, field seat peak 0.660 g, seat rms 0.197 g, pitch rms 1.60 rad/s^2
    (least squares on the log ratios of the three).
Everything else in the table - the wheel modes, configs C and D, MODEL III bounce and pitch and
the other configs' arms - is a prediction with those values, shown beside the targets and beside
the tangent-stiffness frequency of the same mode (paired by shape: the mass-metric MAC).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ridsim_sym import pipeline  # noqa: E402
from ridsim_sym.validate import (FIELD_6IN, FREQUENCY_TARGETS, MODE_NAMES,  # noqa: E402
                                 THESIS_6IN, frequencies, secant_and_tangent)

TARGETS = FREQUENCY_TARGETS
NAMES = MODE_NAMES


def fit(config, overrides, fit_spring):
    """Fixed point: bounce ~ sqrt(k), pitch ~ sqrt(k / I_h)."""
    target_bounce, target_pitch = TARGETS[("I", config)][:2]
    case = pipeline.prepare(f"m113a1-{config}", "flat", model="I", overrides=overrides)
    names = case.model.parameters.names
    for _ in range(8):
        case.p = case.model.p(overrides)
        bounce, pitch = frequencies(case, "secant")[:2]
        if fit_spring:
            scale = (target_bounce / bounce) ** 2
            for i in range(1, 6):
                overrides[f"susp{i}_k"] = overrides.get(f"susp{i}_k", case.p[names.index(
                    f"susp{i}_k")]) * scale
        overrides["I_h"] = overrides.get("I_h", case.p[names.index("I_h")]) * (pitch / target_pitch) ** 2 * (
            (target_bounce / bounce) ** 2 if fit_spring else 1.0)
        if abs(bounce / target_bounce - 1) < 1e-5 and abs(pitch / target_pitch - 1) < 1e-5:
            break
    return overrides


def table(rows):
    lines = ["| model | config | mode | target Hz | secant Hz | error % | tangent Hz |",
             "|---|---|---|---|---|---|---|"]
    for model, config, name, target, secant, tangent in rows:
        lines.append(f"| {model} | {config} | {name} | {target:.3f} | {secant:.3f} | "
                     f"{100 * (secant / target - 1):+.1f} | {tangent:.3f} |")
    return "\n".join(lines)


def fit_arm_cg(overrides):
    """MODEL III: the arm + wheel c.g. distance l_c (not in the data: Table 5.1 gives the mass
    and the inertia about the c.g., not where the c.g. is) to config B's mean arm frequency."""
    targets = TARGETS[("III", "B")][2:]
    case = pipeline.prepare("m113a1-B", "flat", model="III", overrides=overrides)
    names = case.model.parameters.names
    m_w, I_w = case.p[names.index("m_w1")], case.p[names.index("I_w1")]
    for _ in range(8):
        case.p = case.model.p(overrides)
        arms = frequencies(case, "secant")[2:]
        l_c = case.p[names.index("l_c1")]
        ratio = np.mean(arms) / np.mean(targets)
        J = (m_w * l_c ** 2 + I_w) * ratio ** 2
        l_c = float(np.sqrt(max(J - I_w, 0.0) / m_w))
        overrides.update({f"l_c{i}": l_c for i in range(1, 6)})
        if abs(ratio - 1) < 1e-5:
            break
    return overrides


def obstacle_metrics(overrides):
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="III", speed_kmh=14.3,
                            overrides=overrides)
    return pipeline.run(case, 2.5)[3]


def fit_shock(overrides):
    """One scale on both shock absorbers' curves; golden-section search on the log misfit."""
    from scipy.optimize import minimize_scalar

    def misfit(log_scale):
        scaled = dict(overrides, shock1_damper_scale=float(np.exp(log_scale)),
                      shock5_damper_scale=float(np.exp(log_scale)))
        metrics = obstacle_metrics(scaled)
        return sum(np.log(metrics[k] / v) ** 2 for k, v in FIELD_6IN.items())

    best = minimize_scalar(misfit, bounds=(np.log(0.2), np.log(3.0)), method="bounded",
                           options={"xatol": 0.01})
    return float(np.exp(best.x))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", default=None, help="markdown file for the result")
    args = parser.parse_args()
    unladen = fit("B", {}, fit_spring=True)
    spring = {k: v for k, v in unladen.items() if k.startswith("susp")}
    laden = fit("A", dict(spring), fit_spring=False)
    arm = fit_arm_cg({"I_h": unladen["I_h"]})
    arm = {k: v for k, v in arm.items() if k.startswith("l_c")}
    fitted = {"A": laden, "B": unladen, "C": unladen, "D": unladen}
    rows = []
    for model in ("I", "III"):
        for config in "ABCD":
            overrides = {"I_h": fitted[config]["I_h"]}
            overrides.update(spring if model == "I" else arm)
            case = pipeline.prepare(f"m113a1-{config}", "flat", model=model, overrides=overrides)
            secant, tangent = secant_and_tangent(case)
            for name, target, s, t in zip(NAMES, TARGETS[(model, config)], secant, tangent):
                rows.append((model, config, name, target, s, t))
    shock_scale = fit_shock({"I_h": unladen["I_h"], **arm})
    metrics = obstacle_metrics({"I_h": unladen["I_h"], **arm, "shock1_damper_scale": shock_scale,
                                "shock5_damper_scale": shock_scale})
    transient = ["| quantity | field | thesis MODEL III | ours | error vs field % |",
                 "|---|---|---|---|---|"]
    transient += [f"| {k} | {v:.3f} | {THESIS_6IN[k]:.3f} | {metrics[k]:.3f} | "
                  f"{100 * (metrics[k] / v - 1):+.1f} |" for k, v in FIELD_6IN.items()]
    summary = (f"Fitted: K_EQUIVALENT = {spring['susp1_k']:.0f} N/m (all MODEL I/II stations), "
               f"I_h unladen = {unladen['I_h']:.0f} kg m^2, I_h laden = {laden['I_h']:.0f} kg m^2, "
               f"ARM_CG l_c = {arm['l_c1']:.4f} m (all MODEL III stations).")
    worst = max(abs(r[4] / r[3] - 1) for r in rows) * 100
    text = (f"{summary} Largest error {worst:.1f} %. SHOCK_INCLINED scale on the file's curve: "
            f"{shock_scale:.3f}.\n\n{table(rows)}\n\nTransient (m113a1-B MODEL III, 6\" at "
            f"14.3 km/h, 2.5 s, 25 Hz low-pass):\n\n" + "\n".join(transient) + "\n")
    print(text)
    if args.write:
        Path(args.write).write_text(
            "# M113A1 calibration (scripts/calibrate_m113a1.py)\n\n" + (__doc__ or "") + "\n"
            + text)


if __name__ == "__main__":
    main()
