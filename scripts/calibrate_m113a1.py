"""Calibrate the M113A1's estimated values against the disclosed targets (data_and_targets.md
sec 4) and print the table that docs/calibration_m113a1.md holds. Anyone can rerun it:

    .venv/bin/python scripts/calibrate_m113a1.py [--write docs/calibration_m113a1.md]
                                                 [--update-vehicles]

What is fitted (and only this), with the secant stiffness of the thesis's sec 2.6:
  * SPRING_EQUIVALENT, the scale of Fig 3.15's equivalent vertical A1 spring (a figure only),
    and I_h unladen (OCR-damaged) to config B's MODEL I bounce and pitch (Table 3.5). The
    curve's shape is not fitted: it is MODEL III's torsion bar on its road arm seen at the wheel
    (a1_spring), with its stops where the arm meets them; the scale comes out 1.006;
  * I_h laden (lost in the OCR) to config A's MODEL I pitch. A refitted I_h within 2 % of the
    files' leaves the files' value (the pitch moves under 1 %; MODEL III and everything built on
    it stay as they are);
  * ARM_CG, the road arm + wheel c.g. distance from the torsion bar (not in Table 5.1), to the
    mean of config B's five MODEL III arm frequencies (Table 5.3);
  * SHOCK_INCLINED, the level of the Fig 3.17 shock absorber curve (a figure only), by one scale
    on the curve, to the one disclosed transient run: config B MODEL III over the 6" half-round
    at 14.3 km/h, 2.5 s, field seat peak 0.660 g, seat rms 0.197 g, pitch rms 1.60 rad/s^2
    (least squares on the log ratios of the three). The misfit is flat and, at the ride
    tolerance, not smooth: over 0.97-1.03 of the files' curve it moves by 5 % and the largest
    error stays 4.4-5.1 %, so a fitted scale inside that band leaves the files' curve as it is;
  * FRICTION_EQUIVALENT, the Coulomb level of the A1 units' friction damper (Fig 3.16), to the
    same run with MODEL I and MODEL II together (a grid, at rtol 1e-5): the one unit of hardware
    in both. Their vertical shock absorbers are not fitted: Fig 3.17's dotted curve is the solid
    one lowered by 25 % (secs 3.6.1 and 5.4.3), SHOCK_VERTICAL = 0.75.
  --update-vehicles writes the A1 unit (its table, stops, friction and vertical shock
  absorbers) into m113a1-A.toml and m113a1-B.toml; C and D extend B.

MODEL I and II against the disclosed run (issue 18's findings, in the estimates' sources):
  * the vertical shock absorbers were read first as 0.4 of the inclined slope, then (to
    35ef85e) as a level fitted on MODEL I (1.15) over a geometric equivalent, 1.04-1.07 of the
    inclined curve; the text says 0.75;
  * the friction damper of Fig 3.16 was read as viscous until 38fc458; the thesis calls it
    Coulomb friction that accounts for the suspension's hysteresis (sec 3.6.1, App. II);
  * the A1 spring was linear (125 743 N/m) until 35ef85e; Fig 3.15 is a nonlinear table, and the
    arm's kinematics make it stiff near zero force and soft in jounce (19.9 kN at MODEL II's
    0.186 m on the run, against the linear 23.4 kN). Its secant at the static position, which
    the thesis's frequencies see, is within 2.6 % of the linear fit: the frequencies hardly move.
  MODEL II keeps a high seat peak (+22 %; +47 % before): its perpendicular slider passes the
  first wheel's impact into the hull, where the trailing arm swings back ("reducing the severity
  of the impact considerably", sec 5.3), and its wheel assembly (113.5 kg at the wheel, Table
  3.4) is lighter than the arm's (153 kg seen at the wheel), so the wheel follows the obstacle
  faster. MODEL I's seat peak is low (-18 %): its idealised spring under-estimates the obstacle
  (sec 4.4.1), and its largest peak is not the first impact. No value both models share moves
  the two peaks towards the field together: more shock absorber damping raises both, MODEL I's
  towards the field and MODEL II's away from it (0.5-1.0 of the inclined curve, at 900 N of
  friction: MODEL I -18 to -16 %, MODEL II +12 to +32 %).
Everything else in the table - the wheel modes, configs C and D, MODEL III bounce and pitch and
the other configs' arms - is a prediction with those values, shown beside the targets and beside
the tangent-stiffness frequency of the same mode (paired by shape: the mass-metric MAC).
"""
from __future__ import annotations

import argparse
import re
import sys
import tomllib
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
                key = f"susp{i}_spring_scale"
                overrides[key] = overrides.get(key, case.p[names.index(key)]) * scale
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
I_H_BAND = 0.02      # refitted I_h this close to the files' moves the pitch under 1 %: kept
I_H_NOTE = (" (within 2 % of the files' {B:g} and {A:g}: the files keep theirs, and so do the "
            "table's rows and the MODEL III fits below)")
KEPT_NOTE = " (inside the flat band: the files keep their curve; the MODEL III rows are the files')"


def fit_shock(overrides, obstacle=obstacle_metrics):
    """One scale on both shock absorbers' curves; golden-section search on the log misfit of
    the disclosed run's metrics, `obstacle(overrides)` (config B's file by default;
    scripts/speed_trends.py passes a variant's)."""
    from scipy.optimize import minimize_scalar

    def misfit(log_scale):
        scaled = dict(overrides, shock1_damper_scale=float(np.exp(log_scale)),
                      shock5_damper_scale=float(np.exp(log_scale)))
        metrics = obstacle(scaled)
        return sum(np.log(metrics[k] / v) ** 2 for k, v in FIELD_6IN.items())

    best = minimize_scalar(misfit, bounds=(np.log(0.2), np.log(3.0)), method="bounded",
                           options={"xatol": 0.01})
    return float(np.exp(best.x))


STOP_TORSION = "torsion1"        # the MODEL III bar whose stops and zero-force angle Fig 3.15 sees
SHOCK_VERTICAL = 0.75            # Fig 3.17: the dotted curve is the solid one lowered by 25 %


def a1_spring(config, scale=1.0, step=0.025):
    """Fig 3.15, the A1 torsion bar seen at the wheel as one vertical spring (sec 3.6.1: look-up
    tables for the suspension's nonlinear characteristics). MODEL III's bar (K_T, Table 5.2) on
    its arm (R_a, Table 5.1), from the arm's zero-force angle theta_0 below the hull (the MODEL
    III layout's, from config `config`'s static geometry): rotated by phi the wheel rises
    d = R_a (sin theta_0 - sin(theta_0 - phi)) and, by virtual work, the bar's moment K_T phi
    pushes it with F = K_T phi / (R_a cos(theta_0 - phi)); tabulated every `step` rad, times
    `scale`. The bar's stops (K_S, Table 5.2) seen the same way where they engage: the jounce
    stop at the arm angle MODEL III places it (STOP_READING), the rebound stop at theta_0.
    Returns the table (x, y), the stops' rates (upper_rate, lower_rate), theta_0, the travel
    from zero force to the jounce stop, the stop's clearance above MODEL III's static position
    and the table's secant rate there."""
    case = pipeline.prepare(f"m113a1-{config}", "flat", model="III", compile_c=False)
    settled = pipeline.equilibrium(case)
    names = case.model.parameters.names

    def value(name):
        return float(case.p[names.index(name)])

    station = case.vehicle.spec["stations"][0]
    R_a, K_T = station["arm_length"], value(f"{STOP_TORSION}_k")
    radius = station.get("radius", case.vehicle.spec["contact"]["radius"])
    theta_0 = float(np.arcsin((value("Y_cg0") + station["b_t"] - radius) / R_a))   # eq 5.7
    phi_upper = value(f"{STOP_TORSION}_upper_limit")      # jounce rotation from zero force
    phi = np.arange(-4 * step, phi_upper + 8 * step + 1e-12, step)
    d = R_a * (np.sin(theta_0) - np.sin(theta_0 - phi))
    force = scale * K_T * phi / (R_a * np.cos(theta_0 - phi))

    def seen_at_wheel(rate, angle):
        return rate / (R_a * np.cos(angle)) ** 2

    upper = seen_at_wheel(value(f"{STOP_TORSION}_upper_rate"), theta_0 - phi_upper)
    lower = seen_at_wheel(value(f"{STOP_TORSION}_lower_rate"), theta_0)
    jounce = R_a * (np.sin(theta_0) - np.sin(theta_0 - phi_upper))
    static = -settled.q[case.model.coordinate_names.index("theta_w1")]
    static_d = R_a * (np.sin(theta_0) - np.sin(theta_0 - static))
    return {"x": d, "y": force, "upper_rate": upper, "lower_rate": lower, "theta_0": theta_0,
            "travel": jounce, "upper_clearance": jounce - static_d,
            "static_secant": float(np.interp(static_d, d, force)) / static_d}


def vertical_metrics(model, friction, spring, rtol=pipeline.RIDE_RTOL):
    """MODEL I or II on the disclosed run, the A1 units' friction damper (Fig 3.16) at
    `friction` N, their springs' scales `spring`."""
    overrides = dict(spring, **{f"susp{i}_friction": friction for i in range(1, 6)})
    case = pipeline.prepare("m113a1-B", "half-round-6in", model=model, speed_kmh=14.3,
                            overrides=overrides)
    return pipeline.run(case, 2.5, rtol=rtol)[3]


# The friction damper's grid, N: the misfit is flat near its minimum, so a grid it is, run at
# FIT_RTOL: at the ride tolerance (1e-3) the stick-slip of a friction damper puts the odd run
# several per cent off, and a search finds such outliers.
FRICTIONS = np.arange(400.0, 1601.0, 100.0)
FIT_RTOL = 1e-5


def fit_friction(spring):
    """FRICTION_EQUIVALENT, the one free value of the A1 unit's damping (SHOCK_VERTICAL is the
    text's 0.75), fitted to the disclosed run with MODEL I and MODEL II together, as
    SHOCK_INCLINED to MODEL III: least squares on the six log ratios, over the grid."""
    def misfit(friction):
        return sum(np.log(vertical_metrics(model, friction, spring, FIT_RTOL)[k] / v) ** 2
                   for model in ("I", "II") for k, v in FIELD_6IN.items())

    return float(min(FRICTIONS, key=misfit))


def estimate(config, name):
    return next(e["value"] for e in load(vehicle_path(f"m113a1-{config}"))["estimates"]
                if e["name"] == name)


def numbers(values, digits):
    return ", ".join(f"{round(v, digits) + 0.0:.{digits}f}" for v in values)   # no "-0.0"


def a1_unit(spring, friction, unit):
    """The [units] a1-unit line of a vehicle file: Fig 3.15 (`spring`, from a1_spring) with its
    stops, the friction damper at `friction` N; the wheel mass and the friction's smoothing
    kept from `unit`, the line it replaces."""
    return (f'a1-unit = {{ wheel_mass = {unit["wheel_mass"]!r}, law = {{ spring = {{ x = '
            f'[{numbers(spring["x"], 5)}], y = [{numbers(spring["y"], 1)}], '
            f'source = "estimate SPRING_EQUIVALENT" }}, '
            f'friction = {friction:.1f}, friction_vs = {unit["law"]["friction_vs"]!r}, '
            f'upper_limit = {spring["upper_clearance"]:.4f}, upper_from_static = true, '
            f'upper_rate = {spring["upper_rate"]:.0f}.0, lower_limit = 0.0, '
            f'lower_rate = {spring["lower_rate"]:.0f}.0 }} }}')


SHOCK_TABLE = re.compile(r'damper = \{ x = \[([^\]]*)\], y = \[([^\]]*)\], '
                         r'source = "estimate (SHOCK_INCLINED|SHOCK_VERTICAL)" \}')


def update_vehicle_file(config, spring, scale, friction):
    """Write the fitted A1 unit (MODEL I and II) into m113a1-<config>.toml: its a1-unit line
    (`spring`: a1_spring of the config at `scale`), its vertical shock absorbers (SHOCK_VERTICAL
    x the file's inclined curve) and the values of SPRING_EQUIVALENT and FRICTION_EQUIVALENT."""
    path = vehicle_path(f"m113a1-{config}")
    text = path.read_text()
    unit = tomllib.loads(text)["units"]["a1-unit"]
    text, count = re.subn(r"^a1-unit = .*$", lambda _: a1_unit(spring, friction, unit),
                          text, flags=re.M)
    tables = {kind: [m for m in SHOCK_TABLE.finditer(text) if m.group(3) == kind]
              for kind in ("SHOCK_INCLINED", "SHOCK_VERTICAL")}
    inclined = tables["SHOCK_INCLINED"][0]
    y = [SHOCK_VERTICAL * float(v) for v in inclined.group(2).split(",")]
    vertical = (f'damper = {{ x = [{inclined.group(1)}], y = [{numbers(y, 1)}], '
                f'source = "estimate SHOCK_VERTICAL" }}')
    text = SHOCK_TABLE.sub(
        lambda m: vertical if m.group(3) == "SHOCK_VERTICAL" else m.group(0), text)
    for name, value in (("SPRING_EQUIVALENT", f"{scale:.4f}"), ("FRICTION_EQUIVALENT",
                                                                f"{friction:.1f}")):
        text, n = re.subn(rf'(name = "{name}"\nvalue = )[^\n]*', rf"\g<1>{value}", text)
        count += n
    if count != 3 or len(tables["SHOCK_VERTICAL"]) != 4:     # MODEL I and II, stations 1, 5
        raise SystemExit(f"{path}: expected one a1-unit line, two estimates and four vertical "
                         "shock absorbers")
    path.write_text(text)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", default=None, help="markdown file for the result")
    parser.add_argument("--update-vehicles", action="store_true",
                        help="write the fitted A1 unit into m113a1-A.toml and m113a1-B.toml")
    args = parser.parse_args()
    unladen = fit("B", {}, fit_spring=True)
    spring = {k: v for k, v in unladen.items() if k.startswith("susp")}
    scale = round(estimate("B", "SPRING_EQUIVALENT") * spring["susp1_spring_scale"], 4)
    laden = fit("A", dict(spring), fit_spring=False)
    refit = {"A": laden["I_h"], "B": unladen["I_h"]}
    in_files = {c: estimate(c, "I_h") for c in "AB"}
    kept_I_h = all(abs(refit[c] / in_files[c] - 1) <= I_H_BAND for c in "AB")
    I_h = in_files if kept_I_h else refit
    arm = fit_arm_cg({"I_h": I_h["B"]})
    arm = {k: v for k, v in arm.items() if k.startswith("l_c")}
    fitted = {"A": {"I_h": I_h["A"]}, "B": {"I_h": I_h["B"]}, "C": {"I_h": I_h["B"]},
              "D": {"I_h": I_h["B"]}}
    rows = []
    for model in ("I", "III"):
        for config in "ABCD":
            overrides = {"I_h": fitted[config]["I_h"]}
            overrides.update(spring if model == "I" else arm)
            case = pipeline.prepare(f"m113a1-{config}", "flat", model=model, overrides=overrides)
            secant, tangent = secant_and_tangent(case)
            for name, target, s, t in zip(NAMES, TARGETS[(model, config)], secant, tangent):
                rows.append((model, config, name, target, s, t))
    friction = fit_friction(spring)
    vertical = {model: vertical_metrics(model, friction, spring) for model in ("I", "II")}
    shock_scale = fit_shock({"I_h": I_h["B"], **arm})
    kept = abs(shock_scale - 1) <= FLAT_BAND            # the files' curve stands (docstring)
    metrics = obstacle_metrics({} if kept else {"I_h": I_h["B"], **arm,
                                                "shock1_damper_scale": shock_scale,
                                                "shock5_damper_scale": shock_scale})
    transient = ["| model | quantity | field | thesis | ours | error vs field % |",
                 "|---|---|---|---|---|---|"]
    transient += [f"| III | {k} | {v:.3f} | {THESIS_6IN[k]:.3f} | {metrics[k]:.3f} | "
                  f"{100 * (metrics[k] / v - 1):+.1f} |" for k, v in FIELD_6IN.items()]
    transient += [f"| {model} | {k} | {v:.3f} | | {vertical[model][k]:.3f} | "
                  f"{100 * (vertical[model][k] / v - 1):+.1f} |"
                  for model in ("I", "II") for k, v in FIELD_6IN.items()]
    curves = {config: a1_spring(config, scale) for config in "AB"}
    summary = (f"Fitted: SPRING_EQUIVALENT = {scale:.4f} x Fig 3.15's kinematic curve (all "
               f"MODEL I/II stations; the files hold {estimate('B', 'SPRING_EQUIVALENT'):g}), "
               f"I_h unladen = {refit['B']:.0f} kg m^2, I_h laden = {refit['A']:.0f} kg m^2"
               f"{I_H_NOTE.format(**in_files) if kept_I_h else ''}, "
               f"ARM_CG l_c = {arm['l_c1']:.4f} m (all MODEL III stations).")
    worst = max(abs(r[4] / r[3] - 1) for r in rows) * 100
    text = (f"{summary} Largest error {worst:.1f} %. SHOCK_INCLINED scale on the file's curve: "
            f"{shock_scale:.3f}{KEPT_NOTE if kept else ''}. "
            f"SHOCK_VERTICAL {SHOCK_VERTICAL:g} of the inclined curve (the text); "
            f"FRICTION_EQUIVALENT {friction:.0f} N on MODEL I and II together (the files hold "
            f"{estimate('B', 'FRICTION_EQUIVALENT'):g} N).\n\n"
            + "\n".join(f"Fig 3.15, config {c}: zero-force arm angle "
                        f"{np.degrees(v['theta_0']):.2f} deg; the jounce stop "
                        f"{v['upper_clearance']:.4f} m above static at "
                        f"{v['upper_rate']:.0f} N/m, the rebound stop at zero force at "
                        f"{v['lower_rate']:.0f} N/m; travel {v['travel']:.3f} m (the text: "
                        f"0.216 m); secant rate at MODEL III's static arm angle "
                        f"{v['static_secant']:.0f} N/m." for c, v in curves.items())
            + f"\n\n{table(rows)}\n\nTransient (m113a1-B, 6\" at 14.3 km/h, 2.5 s, 25 Hz "
            f"low-pass; the thesis's MODEL I and II figures are not disclosed):\n\n"
            + "\n".join(transient) + "\n")
    print(text)
    if args.update_vehicles:
        for config in "AB":
            update_vehicle_file(config, curves[config], scale, friction)
    if args.write:
        Path(args.write).write_text(
            "# M113A1 calibration (scripts/calibrate_m113a1.py)\n\n" + (__doc__ or "") + "\n"
            + text)


if __name__ == "__main__":
    main()
