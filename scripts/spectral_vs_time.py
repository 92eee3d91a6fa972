"""The spectral ride estimate (ride/spectral.py) against the time-domain run on the bundled
random courses, three speeds each, with the timing of both; writes docs/spectral_vs_time.md.

    .venv/bin/python scripts/spectral_vs_time.py [VEHICLE ...]

The time-domain metrics are taken over the window in which every contact is on the course
(the spectral estimate is of stationary motion): from the rear contact's arrival to the front
contact's departure."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from ridsim_sym import pipeline
from ridsim_sym.ride.metrics import trace_metrics
from ridsim_sym.ride.spectral import spectral_ride
from ridsim_sym.solvers.linear import linearize

ROOT = Path(__file__).resolve().parents[1]
CASES = [("lete48", (8.0, 13.5, 20.0)), ("belgian-pave", (15.0, 25.0, 35.0))]
METRICS = [("rms_g", "seat_rms_g", "seat rms (g, 25 Hz)"),
           ("absorbed_power_w", "absorbed_power_w", "absorbed power (W)"),
           ("wk_rms_m_s2", "seat_wk_rms_m_s2", "Wk rms (m/s²)")]


def compare(vehicle, course, speed_kmh):
    case = pipeline.prepare(vehicle, course, speed_kmh=speed_kmh)
    speed = speed_kmh * pipeline.KMH
    result, settled, _, _ = pipeline.run(case, 0.1)              # warm, and the equilibrium
    linear = linearize(case.model, case.p, settled.q)        # once per vehicle and speed
    start = time.perf_counter()
    estimate = spectral_ride(linear, case.course, speed)
    spectral_s = time.perf_counter() - start
    # input_x: the contacts' abscissae at t = 0; each moves at the speed
    on_course = (case.course.x[0] - linear.input_x.min()) / speed
    leaves = (case.course.x[-1] - linear.input_x.max()) / speed
    result, *_ = pipeline.run(case, leaves)
    window = result.t >= on_course
    time_domain = trace_metrics(result.t[window], {k: v[window] for k, v in
                                                    result.outputs.items()})
    return estimate, time_domain, spectral_s, result.wall_s, leaves - on_course


def main(vehicles):
    lines = ["# The spectral ride estimate against the time-domain run", "",
             "Written by `scripts/spectral_vs_time.py` (measured, not edited). The spectral "
             "estimate (`ridsim spectral`, `ride/spectral.py`): the course's displacement PSD "
             "through the linearised model's profile response at static equilibrium. The "
             "time-domain run: the nonlinear model integrated over the course, its metrics "
             "over the window with every contact on the course. Synthetic courses, seed 0. "
             "'spectral ms' is the estimate from the linearised model (the linearisation "
             "itself, once per vehicle, takes about 0.1-0.2 s on CasADi's VM); 'time-domain s' "
             "the integration alone (compiled model, warm).", ""]
    for vehicle in vehicles:
        shown = vehicle.replace(str(ROOT) + "/", "")           # the repository's own file
        lines += [f"## {shown} (default MODEL, wheel and track)", "",
                  "| course | km/h | window s | " + " | ".join(
                      f"{label}: spectral / time (ratio)" for _, _, label in METRICS)
                  + " | spectral ms | time-domain s |", "|" + "---|" * (5 + len(METRICS))]
        for course, speeds in CASES:
            for speed in speeds:
                estimate, measured, spectral_s, wall, window = compare(vehicle, course, speed)
                cells = [f"{estimate[a]:.3g} / {measured[b]:.3g} ({estimate[a] / measured[b]:.2f})"
                         for a, b, _ in METRICS]
                lines.append(f"| {course} | {speed:g} | {window:.1f} | " + " | ".join(cells)
                             + f" | {spectral_s * 1e3:.0f} | {wall:.2f} |")
                print(lines[-1], flush=True)
        lines.append("")
    lines += ["## Reading (checked against the tables above with the courses' corner at 7.38 m, eq 1.7's absorbed power and one low-pass for both routes)", "",
              "- Where the model is nearly linear — the two-axle example (point contacts, linear "
              "suspension) on the pavé — the estimate is within a few per cent of the run; a "
              "test holds it to 10 % there, and to 5 % of the same linear model integrated "
              "over the same profile (scipy.signal.lsim).",
              "- On LETE48 the runs are rougher than the linear estimate, more so with speed: "
              "wheels leave the ground and stops engage (the two-axle example's absorbed power "
              "is 2-5x the estimate). A spectral screening there ranks designs, it does not "
              "replace the run.",
              "- On the M113A1 the estimate is high on the pavé's absorbed power (+22-33 %): the "
              "linearisation moves the ground under each wheel as a whole, so the adaptive "
              "spring's enveloping of short wavelengths (its rays over the contact patch) is "
              "not in it, nor the track's spans between the wheels.",
              "- The estimate itself takes 8-101 ms (the linearisation, once per vehicle and "
              "speed, 0.1-0.2 s); the runs 0.1-2 s.", ""]
    out = ROOT / "docs" / "spectral_vs_time.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1:] or ["m113a1-B", str(ROOT / "examples" / "two-axle.toml")])
