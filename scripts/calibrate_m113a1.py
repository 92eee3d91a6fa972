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
    (least squares on the log ratios of the three). The misfit is flat and, at the ride
    tolerance, not smooth: over 0.97-1.03 of the files' curve it moves by 5 % and the largest
    error stays 4.4-5.1 %, so a fitted scale inside that band leaves the files' curve as it is
    (the files took 0.969 of the previous curve in issue 18, when the fit reported it);
  * SHOCK_VERTICAL, the level of MODEL I and II's vertical shock absorbers on the inclined
    unit's vertical equivalent by its geometry (vertical_shock_curve: the unit's stroke per
    metre of wheel travel at the static position, r = 0.952, so r F(r v)), and
    FRICTION_EQUIVALENT, the Coulomb level of the A1 units' friction damper (Fig 3.16), together
    to the same run with MODEL I, as SHOCK_INCLINED's to MODEL III (a grid, at rtol 1e-5).
    MODEL II (its own contact and track models) and configs A, C and D follow.

Why MODEL I and II were 23-52 % high (issue 18's findings, in the estimates' sources):
  * the vertical shock absorbers were read as 0.4 of the inclined slope ("the unit moves about
    0.6x the wheel"), but the inclined unit's own geometry (Table 5.1: lever 0.278 m/rad on an
    arm whose wheel travels 0.292 m/rad) makes it stroke 0.95x the wheel: 0.91 of the inclined
    slope at the wheel, 2.3x what MODEL I and II had. The thesis's text calls the dotted curve
    of Fig 3.17 both the vertical equivalent (sec 3.6.1) and the inclined curve lowered by 25 %
    (sec 5.4.3): 0.75, between the two;
  * the friction damper of Fig 3.16 was read as viscous (MODEL III's 150 N m s/rad over
    (R_a cos theta_s)^2 = 1759 N s/m). The thesis calls it Coulomb friction that accounts for
    the suspension's hysteresis (sec 3.6.1, App. II). Viscous, it left MODEL I's seat rms +20 %
    at every shock absorber level (0.8-1.8) and +12 % at best over 0.5-4x its level: a viscous
    damper strong enough to damp the hull's slow bounce and pitch passes the first wheel's
    impact into the hull. Coulomb friction damps the slow motions with a force that stays
    bounded at impact velocities; its level is fitted (1200 N, 17 % of a station's static load).
MODEL II keeps a high seat peak (+49 %): on this obstacle its adaptive continuous spring on
perpendicular units gives the high footprint forces the thesis itself reports for MODEL II
("relatively high primarily due to the adaptive foot-print formulation", sec 4.3); with the
idealised spring the same MODEL II is within 7 % (validate's wheel-model comparison).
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
from ridsim_sym.vehicles import vehicle_path  # noqa: E402
from ridsim_sym.vehicles.files import load  # noqa: E402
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


FLAT_BAND = 0.03     # a fitted SHOCK_INCLINED scale this close to 1 leaves the files' curve
KEPT_NOTE = " (inside the flat band: the files keep their curve; the MODEL III rows are the files')"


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


def unit_motion_ratio(config="B", station=1):
    """MODEL III's inclined shock absorber at `station`: its stroke per metre of vertical wheel
    travel at the static position, d(unit length)/d(arm angle) over R_a cos(theta_s), the
    wheel centre's vertical travel per radian: a_t - a_w, the torsion bar's and the wheel's
    horizontal distances from the c.g. (Table 5.1; the MODEL I station's a is a_w)."""
    case = pipeline.prepare(f"m113a1-{config}", "flat", model="III", compile_c=False)
    settled = pipeline.equilibrium(case)
    names, outputs = case.model.coordinate_names, case.model.output_names
    a_t = case.vehicle.spec["stations"][station - 1]["a_t"]
    a_w = load(vehicle_path(f"m113a1-{config}"))["models"]["I"]["stations"][station - 1]["a"]
    k, step = names.index(f"theta_w{station}"), 1e-6
    zeros = np.zeros(len(names))

    def length(q):
        values = case.model.functions["outputs"](0.0, q, zeros, zeros, case.p)
        return float(values[outputs.index(f"shock{station}_length")])

    moved = settled.q.copy()
    moved[k] += step
    lever = (length(moved) - length(settled.q)) / step
    return lever / (a_t - a_w)


def vertical_shock_curve(inclined_x, inclined_y, ratio, level=1.0):
    """Fig 3.17's dotted curve, the vertical equivalent of the inclined unit: at wheel velocity v
    the unit strokes at r v and its force F(r v) acts on the wheel as r F(r v) (virtual work);
    the break velocity moves to v_b / r. `level` scales the forces."""
    x = np.asarray(inclined_x, dtype=float)
    wheel_x = np.where(np.abs(x) < np.max(np.abs(x)), x / ratio, x)       # the break moves
    return wheel_x, level * ratio * np.interp(ratio * wheel_x, x, np.asarray(inclined_y))


def vertical_metrics(model, level_scale, friction, viscous=0.0, rtol=pipeline.RIDE_RTOL):
    """MODEL I or II on the disclosed run: the vertical shock absorbers' curves scaled by
    `level_scale`, the A1 units' friction damper (Fig 3.16) at `friction` N, and `viscous`
    N s/m of linear damping beside it (the former reading of Fig 3.16)."""
    overrides = {"susp1_damper_scale": level_scale, "susp5_damper_scale": level_scale}
    for i in range(1, 6):
        overrides.update({f"susp{i}_friction": friction, f"susp{i}_c": viscous})
    case = pipeline.prepare("m113a1-B", "half-round-6in", model=model, speed_kmh=14.3,
                            overrides=overrides)
    return pipeline.run(case, 2.5, rtol=rtol)[3]


FORMER_LEVEL, FORMER_VISCOUS = 1.25, 1759.0   # Fig 3.16 read as viscous (to 38fc458), its fit

# The grids of the vertical shock absorbers' level (on the geometric curve) and of the friction
# damper's level, N: the misfit is flat near its minimum, so a grid it is, run at FIT_RTOL: at
# the ride tolerance (1e-3) the stick-slip of a friction damper puts the odd run several per
# cent off (friction 1700 N, level 1.0: seat peak +5.7 % against -4.3 % converged, while its
# neighbours agree within 1 %), and a search over the grid finds such outliers.
LEVELS = np.round(np.arange(0.9, 1.41, 0.05), 2)
FRICTIONS = np.arange(800.0, 2001.0, 100.0)
FIT_RTOL = 1e-5


def in_files_friction():
    """The friction damper's level the file holds (its A1 units, every MODEL I station)."""
    return load(vehicle_path("m113a1-B"))["models"]["I"]["stations"][0]["law"]["friction"]


def fit_vertical_damping(in_files):
    """SHOCK_VERTICAL's level and FRICTION_EQUIVALENT fitted together to the disclosed run with
    MODEL I, as SHOCK_INCLINED to MODEL III: least squares on the three log ratios, over the
    grid. MODEL II's contact and track models are its own: a prediction with these values."""
    def misfit(point):
        metrics = vertical_metrics("I", point[0] / in_files, point[1], rtol=FIT_RTOL)
        return sum(np.log(metrics[k] / v) ** 2 for k, v in FIELD_6IN.items())

    level, friction = min(((lv, f) for lv in LEVELS for f in FRICTIONS), key=misfit)
    return float(level), float(friction)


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
    in_files = next(e["value"] for e in load(vehicle_path("m113a1-B"))["estimates"]
                    if e["name"] == "SHOCK_VERTICAL")       # the level the files' curves hold
    level, friction = fit_vertical_damping(in_files)
    vertical = {model: {"fit": vertical_metrics(model, level / in_files, friction),
                        "former": vertical_metrics(model, FORMER_LEVEL / in_files, 0.0,
                                                   viscous=FORMER_VISCOUS)}
                for model in ("I", "II")}
    shock_scale = fit_shock({"I_h": unladen["I_h"], **arm})
    kept = abs(shock_scale - 1) <= FLAT_BAND            # the files' curve stands (docstring)
    metrics = obstacle_metrics({} if kept else {"I_h": unladen["I_h"], **arm,
                                                "shock1_damper_scale": shock_scale,
                                                "shock5_damper_scale": shock_scale})
    transient = ["| model | quantity | field | thesis | ours | error vs field % |",
                 "|---|---|---|---|---|---|"]
    transient += [f"| III | {k} | {v:.3f} | {THESIS_6IN[k]:.3f} | {metrics[k]:.3f} | "
                  f"{100 * (metrics[k] / v - 1):+.1f} |" for k, v in FIELD_6IN.items()]
    for model in ("I", "II"):
        fitted_run, former = vertical[model]["fit"], vertical[model]["former"]
        transient += [f"| {model} | {k} | {v:.3f} | | {fitted_run[k]:.3f} (viscous reading: "
                      f"{former[k]:.3f}) | {100 * (fitted_run[k] / v - 1):+.1f} "
                      f"({100 * (former[k] / v - 1):+.1f}) |" for k, v in FIELD_6IN.items()]
    summary = (f"Fitted: K_EQUIVALENT = {spring['susp1_k']:.0f} N/m (all MODEL I/II stations), "
               f"I_h unladen = {unladen['I_h']:.0f} kg m^2, I_h laden = {laden['I_h']:.0f} kg m^2, "
               f"ARM_CG l_c = {arm['l_c1']:.4f} m (all MODEL III stations).")
    worst = max(abs(r[4] / r[3] - 1) for r in rows) * 100
    text = (f"{summary} Largest error {worst:.1f} %. SHOCK_INCLINED scale on the file's curve: "
            f"{shock_scale:.3f}{KEPT_NOTE if kept else ''}. "
            f"SHOCK_VERTICAL level on the geometric vertical equivalent "
            f"(MODEL I): {level:.3f}, FRICTION_EQUIVALENT {friction:.0f} N (the files hold "
            f"{in_files:g} and {in_files_friction():g} N).\n\n{table(rows)}\n\nTransient "
            f"(m113a1-B, 6\" at 14.3 km/h, 2.5 s, 25 Hz low-pass; the thesis's MODEL I and II "
            f"figures are not disclosed):\n\n" + "\n".join(transient) + "\n")
    print(text)
    if args.write:
        Path(args.write).write_text(
            "# M113A1 calibration (scripts/calibrate_m113a1.py)\n\n" + (__doc__ or "") + "\n"
            + text)


if __name__ == "__main__":
    main()
