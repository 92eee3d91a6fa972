"""The M113A1 (config B) with semi-active shock absorbers against the passive vehicle;
writes docs/active_m113a1.md.

    .venv/bin/python scripts/active_m113a1.py [--write docs/active_m113a1.md]

Semi-active: examples/m113a1-b-semiactive.toml (continuous skyhook within 0.2-2 x Fig 3.17's
curve, 10 ms valve lag; components/semi_active.py), at stations 1 and 5 (MODEL III, as
field-tested) and at every station (III-shocks-all, sec 5.4.3), each against the passive
vehicle with the same shocks. Active: examples/m113a1-b-active.toml, a 10 kN actuator beside
each shock at 1-5 under the LQR of `ridsim control design` (its committed gain file). The
linear prediction is the spectral estimate of the model linearised at its static equilibrium
(ride/spectral.py)."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from ridsim_sym import pipeline
from ridsim_sym.ride.metrics import trace_metrics
from ridsim_sym.ride.spectral import spectral_ride
from ridsim_sym.solvers.linear import linearize
from ridsim_sym.speeds import limiting_speed, limiting_speeds

ROOT = Path(__file__).resolve().parents[1]
SEMI = str(ROOT / "examples" / "m113a1-b-semiactive.toml")
ACTIVE = str(ROOT / "examples" / "m113a1-b-active.toml")
CONFIGS = [("passive, shocks at 1 and 5", "m113a1-B", "III"),
           ("semi-active at 1 and 5", SEMI, "III"),
           ("passive, shocks at 1-5", "m113a1-B", "III-shocks-all"),
           ("semi-active at 1-5", SEMI, "III-shocks-all"),
           ("LQR active at 1-5 (with the shocks)", ACTIVE, "III-active")]
# the semi-active vehicle with its law switched off: c_sky = 0 asks for no force, so the
# valve stays open (F_min, 0.2 x the passive curve), which is what the linearisation sees
OPEN = ("semi-active at 1 and 5, c_sky = 0 (valve open)", SEMI, "III",
        {"shock1_sa_c_sky": 0.0, "shock5_sa_c_sky": 0.0})
LETE48_KMH = (12.0, 14.0, 16.0)
OBSTACLES = [("half-round-6in", 14.3), ("half-round-6in", 29.4), ("half-round:10in", 8.0),
             ("half-round:10in", 12.0)]
BRACKET = (3.0, 64.0)


def lete48(vehicle, model, speed_kmh, overrides=None):
    """Absorbed power over the window with every contact on the course, the run's actuator
    metrics there, and the linearised model's spectral estimate (as scripts/
    spectral_vs_time.py)."""
    case = pipeline.prepare(vehicle, "lete48", model=model, speed_kmh=speed_kmh,
                            overrides=overrides)
    speed = speed_kmh * pipeline.KMH
    _, settled, _, _ = pipeline.run(case, 0.1)
    linear = linearize(case.model, case.p, settled.q)
    estimate = spectral_ride(linear, case.course, speed)
    on_course = (case.course.x[0] - linear.input_x.min()) / speed
    leaves = (case.course.x[-1] - linear.input_x.max()) / speed
    result, *_ = pipeline.run(case, leaves)
    window = result.t >= on_course
    measured = trace_metrics(result.t[window], {k: v[window] for k, v in result.outputs.items()})
    return measured, estimate["absorbed_power_w"], leaves - on_course


def obstacle(vehicle, model, course, speed_kmh, t_end=3.0):
    case = pipeline.prepare(vehicle, course, model=model, speed_kmh=speed_kmh)
    return pipeline.run(case, t_end)[3]


def cell(metrics, key, digits=3):
    value = metrics.get(key)
    return "-" if value is None else f"{value:.{digits}g}"


def main(write):
    start = time.perf_counter()
    lines = ["# Semi-active shock absorbers on the M113A1 (config B)", "",
             "Written by `scripts/active_m113a1.py` (measured, not edited). Semi-active: "
             "`examples/m113a1-b-semiactive.toml`, continuous skyhook (Karnopp: the force "
             "-c_sky v of a damper to the sky on the hull's vertical velocity at the shock's "
             "hull mount, c_sky = 20 kN s/m, estimate SEMI_ACTIVE_SKYHOOK) within 0.2-2 x Fig "
             "3.17's curve, 10 ms valve lag (`components/semi_active.py`); each against the "
             "passive vehicle with the same shock stations. Active: "
             "`examples/m113a1-b-active.toml`, a 10 kN, 5 Hz, 200 kN/s actuator beside the "
             "shock at every station (estimate ACTIVE_ACTUATOR) under the LQR `ridsim control "
             "design` found on the model's exact linearisation (Bryson's rule: 3 m/s^2 of "
             "seat acceleration, 5 cm of travel, 10 kN; `examples/m113a1-b-active-gain.toml`). "
             "MODEL III, adaptive spring, track 2; LETE48 synthetic (seed 0).", ""]
    lines += ["## LETE48: absorbed power, and the linear prediction", "",
              "Absorbed power at the driver's seat over the window with every contact on the "
              "course (W; the field's limit is 6 W); 'linear': the spectral estimate of the "
              "model linearised at its static equilibrium; actuator: the largest unit's rms "
              "force, the units' mean power taken from the motion (a damper's: positive) and "
              "the mean power they give it (an active unit's supply, no regeneration), and a "
              "unit's mean time at its envelope's bound or its force limit.", "",
              "| configuration | km/h | absorbed power W | linear W | seat rms g | actuator rms N "
              "| power taken W | power given W | window s | at a bound s |", "|" + "---|" * 10]
    power = {}
    for label, vehicle, model, *overrides in [*CONFIGS, OPEN]:
        for speed in LETE48_KMH:
            measured, linear, window = lete48(vehicle, model, speed, *overrides)
            power[label, speed] = measured["absorbed_power_w"], linear
            lines.append(f"| {label} | {speed:g} | {measured['absorbed_power_w']:.2f} | "
                         f"{linear:.2f} | {measured['seat_rms_g']:.3f} | "
                         f"{cell(measured, 'actuator_rms_force_n', 4)} | "
                         f"{cell(measured, 'actuator_mean_power_w', 4)} | "
                         f"{cell(measured, 'actuator_drive_power_w', 4)} | "
                         f"{window:.1f} | "
                         f"{cell(measured, 'actuator_saturated_s', 3)} |")
            print(lines[-1], flush=True)
    lines += ["", "## Half-round obstacles: seat peak (g, 25 Hz low-pass, 3 s from rest)", "",
              "| configuration | " + " | ".join(f"{c.replace('half-round-', '').replace('half-round:', '')} at {v:g} km/h"
                                             for c, v in OBSTACLES) + " | actuator peak N (last) |",
              "|" + "---|" * (len(OBSTACLES) + 2)]
    peaks = {}
    for label, vehicle, model in CONFIGS:
        runs = [obstacle(vehicle, model, course, speed) for course, speed in OBSTACLES]
        peaks[label] = [r["seat_peak_g"] for r in runs]
        lines.append(f"| {label} | " + " | ".join(f"{r['seat_peak_g']:.2f}" for r in runs)
                     + f" | {cell(runs[-1], 'actuator_peak_force_n', 4)} |")
        print(lines[-1], flush=True)
    lines += ["", "## Limiting speeds", "",
              "Ride: 6 W absorbed power on LETE48, seeds 0-2 (mean, and the seeds' range); "
              "shock: 2.5 g seat peak over the 10 in half-round; the search of `ridsim limits` "
              f"over {BRACKET[0]:g}-{BRACKET[1]:g} km/h.", "",
              "| configuration | ride limit km/h | seeds' range | shock limit (10 in) km/h |",
              "|---|---|---|---|"]
    for label, vehicle, model in CONFIGS:
        ride = limiting_speeds(vehicle, "lete48", (0, 1, 2), kind="ride", model=model,
                               bracket=BRACKET).as_dict()
        shock = limiting_speed(vehicle, "half-round:10in", kind="shock", model=model,
                               bracket=BRACKET)
        span = (f"{ride['min_kmh']:.1f}-{ride['max_kmh']:.1f}" if ride.get("found") else "-")
        ride_text = f"{ride['speed_kmh']:.1f}" if ride["speed_kmh"] is not None else "none"
        shock_text = f"{shock.speed_kmh:.1f}" if shock.speed_kmh is not None else shock.note
        lines.append(f"| {label} | {ride_text} | {span} | {shock_text} |")
        print(lines[-1], flush=True)
    lines += ["", "## Reading", "", *reading(power, peaks), "",
              f"(scripts/active_m113a1.py: {(time.perf_counter() - start) / 60:.1f} min on this "
              "machine)", ""]
    text = "\n".join(lines)
    if write:
        Path(write).write_text(text)
    print(text)


def reading(power, peaks) -> list[str]:
    """What the tables say, with their numbers."""
    slow, fast = LETE48_KMH[0], LETE48_KMH[-1]
    passive, semi, passive_all, semi_all, lqr = (c[0] for c in CONFIGS)
    held = OPEN[0]
    W = lambda label, speed: power[label, speed][0]
    linear = lambda label, speed: power[label, speed][1]
    return [
        f"- On LETE48 skyhook lowers the absorbed power the more the rougher the ride: at "
        f"{fast:g} km/h x{W(passive, fast) / W(semi, fast):.1f} with the shocks at 1 and 5 and "
        f"x{W(passive_all, fast) / W(semi_all, fast):.1f} at 1-5; its valves sit at a bound "
        "of their envelope most of the time (c_sky asks for more than twice the passive curve "
        "gives), and the dampers dissipate kilowatts (the valves' heat, not a supply: a "
        "semi-active unit needs none).",
        f"- The LQR actuators (10 kN beside the passive shocks at 1-5) give {W(lqr, slow):.2f}, "
        f"{W(lqr, LETE48_KMH[1]):.2f} and {W(lqr, fast):.2f} W at {slow:g}, "
        f"{LETE48_KMH[1]:g} and {fast:g} km/h against the passive vehicle's "
        f"{W(passive_all, slow):.2f}, {W(passive_all, LETE48_KMH[1]):.2f} and "
        f"{W(passive_all, fast):.2f} W, within their limit (the last column), on the mean "
        "supply of the 'power given' column. The design's "
        "weights were chosen so (3 m/s^2 of seat acceleration acceptable; see "
        "examples/m113a1-b-active.toml): an LQR assumes no saturation, and one that asks more "
        "drives the actuators into their limit and rides worse than the passive vehicle.",
        "- The linear prediction and the run (run / linear): passive at 1 and 5 "
        + ", ".join(f"{W(passive, v) / linear(passive, v):.2f}" for v in LETE48_KMH)
        + ", LQR " + ", ".join(f"{W(lqr, v) / linear(lqr, v):.2f}" for v in LETE48_KMH)
        + f" at {', '.join(f'{v:g}' for v in LETE48_KMH)} km/h: the linear model is the "
        "passive and LQR vehicles' own linearisation, and the run leaves it as the stops "
        "engage and the wheels lift, more so with speed. For the semi-active vehicles it "
        "parts from the run by construction: a semi-active damper is "
        "bilinear, F_min(v) + s (F_max(v) - F_min(v)), so at the static equilibrium, where the "
        "rate v is 0, the valve's opening has no first-order effect, and the linearisation "
        "sees a fixed damper at the rest opening (1.4 % closed: 0.22 x the passive curve), "
        f"whatever c_sky is. The spectral estimate is the same for the valve held open "
        f"(c_sky = 0: {linear(held, fast):.2f} W at {fast:g} km/h, as for skyhook, "
        f"{linear(semi, fast):.2f} W), whose run gives {W(held, fast):.2f} W against "
        f"skyhook's {W(semi, fast):.2f} W: the control acts only in the run. Tune a "
        "semi-active law in the time domain (`ridsim optimize` over `*_sa_c_sky`).",
        f"- On the obstacles neither control is uniformly better. Skyhook at 1-5 takes the "
        f"10 in at 12 km/h from {peaks[passive_all][3]:.2f} to {peaks[semi_all][3]:.2f} g, "
        f"but raises the 6 in at 29.4 km/h from {peaks[passive][1]:.2f} to "
        f"{peaks[semi][1]:.2f} g (shocks at 1 and 5): while a wheel drives its unit into "
        "compression and the hull rises, the skyhook force (pulling the hull down) is one a "
        "damper cannot give, so the valve opens (the mechanism as we read it; not isolated "
        "here). The LQR raises the 10 in peak at 8 km/h "
        f"from {peaks[passive_all][2]:.2f} to {peaks[lqr][2]:.2f} g: its terrain reference "
        "(the configuration of rest on the ground under the contacts) jumps as a wheel meets "
        "the obstacle, and the actuators push the hull towards it (again a reading).",
        "- Not here: an observer. The LQR reads every state, and the terrain under its "
        "contacts, as if measured (a MODEL's control.sensors adds delays and noise to what it "
        "reads; an output feedback over chosen outputs is a gain file's other form).",
    ]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", help="the Markdown file to write")
    main(parser.parse_args().write)
