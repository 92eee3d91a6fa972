"""Calibrate the synthetic random courses against the thesis's statements about the M113A1 on
them, and print the table that docs/calibration_courses.md holds. Anyone can rerun it:

    .venv/bin/python scripts/calibrate_courses.py [--seeds 3] [--write docs/calibration_courses.md]

The courses (components/terrain.py, RANDOM_COURSES) are ISO 8608-shaped random profiles
(Gd ∝ n^-w, waviness w = 2 as for ISO 8608's classes) with Table 3.1's length, spacing and rms
roughness (the rms elevation about the mean: the definition Table 3.1's sine and half-round rows
show). What Table 3.1 does not say is how the rms splits between long and short waves: an n^-2
spectrum puts nearly all of it in the longest waves. The spectrum rolls off below a corner
wavelength (first-order high-pass: Gd = C / (n^2 + n_c^2) for w = 2), and that corner,
CORNER_WAVELENGTH, is the one value fitted: for a given rms the short waves a tracked vehicle
feels scale with 1 / CORNER_WAVELENGTH (a discrete cut of the spectrum would move only in steps
of length / i).

Targets (thesis sec 3.5, the text of Fig 3.12): on LETE48 the ride-limiting speed (6 W absorbed
power at the driver's seat) is about 17.5 km/h unladen (config B) and 14 km/h laden (config A).
Fit: both, by least squares: the mean of log(AP / 6 W) of A at 14 km/h and of B at 17.5 km/h
(each the mean over the seeds) to zero, by secant steps on log CORNER_WAVELENGTH; the absorbed
power of each run's stationary part (speeds.RunPlan.window: from when the vehicle's rear is on
the course plus 2 s, to when its front leaves it); MODEL III, default wheel and track.

Both statements, because one course parameter cannot meet them both: our laden vehicle absorbs
less power than our unladen one at every speed (the vehicle model's ordering; the field's laden
vehicle rode better only below 8 km/h), so a course that puts B at 17.5 km/h puts A near 18.6
(+33 %, the B-only fit of 8.56 m to 38fc458), and the least squares fit shares the error out
between the two. What it cannot do is turn the ordering: that is the vehicle model's, not the
course's (the reading below).

Checks with the fitted value (predictions, not fitted):
  * the ride-limiting speeds of A and B themselves (`speeds.limiting_speeds`, per seed, mean
    and spread);
  * absorbed power at 13.5 km/h on LETE48 below 6 W for configs A-D (the text of Table 3.7);
  * the Belgian pave, same CORNER_WAVELENGTH (LETE reported both courses' roughness the same
    way): absorbed power below 6 W for A and B up to 35 km/h, and falling with speed (the text
    of Fig 3.14).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ridsim_sym import pipeline  # noqa: E402
from ridsim_sym.components import terrain  # noqa: E402
from ridsim_sym.speeds import RIDE_LIMIT_W, RunPlan, limiting_speeds  # noqa: E402

READING = """What the tables show (as measured at the fit, 7.38 m, seeds 0-2, on the default absorbed
power, eq 1.7 (docs/ride_metrics.md), with the track's face depth at the sprocket
(TRACK_FACE_DEPTH, docs/speed_trends.md). The corner moved twice this round: 6.23 -> 6.55 m
for eq 1.7, which absorbs 8-11 % more here than the NRMM-style filter; 6.55 -> 7.38 m for
the face depth, with which the sprocket's face meets LETE48's larger features at 17.5 km/h
(config B's absorbed power there x1.48 at 6.55 m); the fitted speeds moved under 0.3 km/h):

- The ride-limiting speeds, the fitted statements: B 15.3 km/h against 17.5 (-12 %), A 15.9
  against 14 (+14 %), both inside the 20 % the issue allows. Before this model (an n^-2
  spectrum cut at 10 m, its rms scaled after a 3 m high-pass) the same vehicle absorbed 143 W
  at 12.9 km/h and was ride-limited below 6 km/h.
- The ordering is not met: our laden vehicle is ride-limited at a higher speed than the
  unladen one, the field's at a lower one (the thesis: laden rides better below 8 km/h, worse
  above). B alone fitted (8.56 m) gave B 17.3 (-1 %) and A 18.6 km/h (+33 %). It is the vehicle
  model's, and the thesis itself says its laden parameters "were only roughly estimated"
  (sec 4.3, of the estimates of sec 3.6.1). Not the bump stops as placed (estimate
  STOP_READING: both configurations keep 26 deg of jounce travel from their own static arm
  angle): with the stops fixed to the hull where config B has them, the laden arms keep
  0.37-0.43 rad instead of 0.454, and config A's absorbed power moved by 1-6 % (measured at
  7.03 m on the whole-run average: 2.04 against 1.98 W at 13.5 km/h), far from the 2.3x at
  14 km/h the ordering needs. Candidates left: the laden I_h (fitted to MODEL I's pitch, while
  the sine course measured the laden pitch at 1.41 Hz, above the unladen 1.28 Hz) and the
  ballast's own compliance (sand bags in a plywood box, sec 3.6.1).
- The absorbed power is that of each run's stationary part (every wheel on the course and 2 s
  settled, until the front leaves it), as `ridsim limits` and `ridsim nrmm` take it.
- Below 6 W at 13.5 km/h for A-D: met (2.3-3.6 W; seed by seed at most 4.5 W).
- The pave below 6 W up to 35 km/h: met (at most 0.9 W), and laden rides better than unladen
  there, as the thesis says. Falling with speed: not met, it rises (0.22, 0.55, 0.91 W for B at
  15, 25, 35 km/h). The pave's waviness is the one spectral parameter that could turn that
  trend (a displacement PSD ~ n^-w puts a temporal PSD ~ V^(w-1) under the vehicle), and the
  last table shows it cannot: lower w raises the power and flattens its rise, it never falls.
  A profile given every 0.3048 m has no wavelengths below 0.61 m, so it cannot carry the
  brick-scale texture (setts of ~0.1-0.2 m) whose excitation passes above the seat's band as
  speed grows; that term is not modelled, and the pave keeps w = 2.
- Seeds: one sample against another moves a ride-limiting speed by up to +-14 % (A: 14.3 to
  17.9 km/h), absorbed power at a fixed speed by up to +-24 % on LETE48 and +-4 % on the 243 m
  pave; a single sample of LETE48 is not a measurement of the course.
"""
TARGETS = {"A": 14.0, "B": 17.5}          # km/h: ride-limiting speeds on LETE48 (sec 3.5)
PAVE_WAVINESS = (2.0, 1.5, 1.0, 0.5)


def set_wavelength(value):
    terrain.CORNER_WAVELENGTH = value
    for spec in terrain.RANDOM_COURSES.values():
        spec["corner_wavelength"] = value


def absorbed_power(config, course, speed_kmh, seed):
    """Absorbed power of one run, over its stationary part, as `ridsim limits` takes it."""
    case = pipeline.prepare(f"m113a1-{config}", course, model="III", speed_kmh=speed_kmh,
                            seed=seed)
    plan = RunPlan.make(case.vehicle.spec, case.course, "ride", (speed_kmh, speed_kmh))
    t_end, window = plan.window(speed_kmh)
    return pipeline.run(case, t_end, window=window)[3]["absorbed_power_w"]


def misfits(seeds):
    """log(mean AP / 6 W) of each config at its stated ride-limiting speed."""
    return {config: float(np.log(np.mean([absorbed_power(config, "lete48", speed, seed)
                                          for seed in seeds]) / RIDE_LIMIT_W))
            for config, speed in TARGETS.items()}


def fit(seeds, start, log):
    """Secant steps on log(wavelength) for the mean of A's and B's log misfits: the least
    squares fit of the two stated speeds, for each config's absorbed power grows with speed at
    about the same power (V^3.4 near 6 W), so a log misfit m is a log speed error of about
    -m / 3.4 and the squares' sum is least where the two cancel. The first step takes AP ~
    wavelength^-2.8 (config B at 17.5 km/h, seeds 0-2: 3.1 W at 20 m, 14.4 W at 11.5 m; steeper
    than a linear vehicle's 1 / wavelength: the wheels lose contact and meet their stops)."""
    x, history = np.log(start), []
    for _ in range(6):
        set_wavelength(float(np.exp(x)))
        each = misfits(seeds)
        mean = float(np.mean(list(each.values())))
        history.append((float(np.exp(x)), mean))
        log(f"wavelength {np.exp(x):.3f} m: log(AP/6 W) "
            + ", ".join(f"{c} {m:+.4f}" for c, m in each.items()) + f", mean {mean:+.4f}")
        if abs(mean) < 0.02:
            break
        if len(history) == 1:
            x = x + mean / 2.8                           # AP ~ wavelength^-2.8
        else:
            (x0, m0), (x1, m1) = [(np.log(w), m) for w, m in history[-2:]]
            x = x1 - m1 * (x1 - x0) / (m1 - m0) if m1 != m0 else x1 + m1
    return history


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--start", type=float, default=terrain.CORNER_WAVELENGTH,
                        help="first CORNER_WAVELENGTH tried, m")
    parser.add_argument("--write", default=None, help="markdown file for the result")
    args = parser.parse_args()
    seeds = range(args.seeds)
    log = lambda text: print(text, file=sys.stderr, flush=True)
    history = fit(seeds, args.start, log)
    wavelength = history[-1][0]
    set_wavelength(wavelength)

    lines = [f"Fitted CORNER_WAVELENGTH = {wavelength:.2f} m (seeds 0-{args.seeds - 1}; "
             "iterations, the mean of log(AP / 6 W) of A at 14 km/h and B at 17.5 km/h: "
             + ", ".join(f"{w:.2f} m -> {m:+.3f}" for w, m in history) + ")",
             "", "Ride-limiting speed on LETE48 (6 W), MODEL III:", "",
             "| config | thesis km/h | mean km/h | per seed km/h | error of the mean % |",
             "|---|---|---|---|---|"]
    for config, target in TARGETS.items():
        found = limiting_speeds(f"m113a1-{config}", "lete48", seeds, kind="ride",
                                bracket=(6.0, 40.0), model="III")
        speeds = [found.by_seed[s].speed_kmh for s in seeds]
        shown = ", ".join("none" if v is None else f"{v:.1f}" for v in speeds)
        summary = found.as_dict()
        mean = summary.get("mean_kmh")
        lines.append(f"| {config} | {target:g} | "
                     f"{'-' if mean is None else format(mean, '.1f')} | {shown} | "
                     f"{'-' if mean is None else format(100 * (mean / target - 1), '+.1f')} |")
    lines += ["", "Absorbed power at 13.5 km/h on LETE48 (thesis: below 6 W for A-D):", "",
              "| config | mean W | per seed W |", "|---|---|---|"]
    for config in "ABCD":
        values = [absorbed_power(config, "lete48", 13.5, seed) for seed in seeds]
        lines.append(f"| {config} | {np.mean(values):.2f} | "
                     + ", ".join(f"{v:.2f}" for v in values) + " |")
    lines += ["", "Belgian pave, absorbed power (thesis: below 6 W for A and B up to 35 km/h, "
              "the ride improving with speed):", "",
              "| config | speed km/h | mean W | per seed W |", "|---|---|---|---|"]
    for config in "AB":
        for speed in (15.0, 25.0, 35.0):
            values = [absorbed_power(config, "belgian-pave", speed, seed) for seed in seeds]
            lines.append(f"| {config} | {speed:g} | {np.mean(values):.2f} | "
                         + ", ".join(f"{v:.2f}" for v in values) + " |")
    # the pave's waviness, the one spectral parameter that could turn its trend with speed
    lines += ["", "Belgian pave, config B, absorbed power against the pave's waviness alone "
              "(ISO 8608 w; the rms and corner kept; the thesis: falling with speed):", "",
              "| waviness | 15 km/h W | 25 km/h W | 35 km/h W |", "|---|---|---|---|"]
    for waviness in PAVE_WAVINESS:
        terrain.RANDOM_COURSES["belgian-pave"]["waviness"] = waviness
        means = [np.mean([absorbed_power("B", "belgian-pave", speed, seed) for seed in seeds])
                 for speed in (15.0, 25.0, 35.0)]
        lines.append(f"| {waviness:g} | " + " | ".join(f"{m:.2f}" for m in means) + " |")
    terrain.RANDOM_COURSES["belgian-pave"]["waviness"] = 2.0
    text = "\n".join(lines) + "\n\n" + READING
    print(text)
    if args.write:
        Path(args.write).write_text("# Synthetic course calibration (scripts/calibrate_courses.py)"
                                    "\n\n" + (__doc__ or "") + "\n" + text)


if __name__ == "__main__":
    main()
