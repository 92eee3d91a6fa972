"""Why the drive sprocket never meets the ground after the 8" half-round, and what would have to
differ for it to (issue: "What the field saw and the model misses"). Writes
docs/sprocket_ground.md and its figure:

    .venv/bin/python scripts/sprocket_ground.py [--write docs/sprocket_ground.md]

The thesis (secs 3.6, 4.3; Figs 3.21-3.22, 4.21-4.23), config B over the 8" half-round: at
7.8 km/h the idler strikes the obstacle as the vehicle's rear crosses it (a downward pitch
peak, measured and predicted); at 12.8 and 18.9 km/h the measured traces show a second upward
peak, the drive sprocket striking the ground just after the vehicle crossed, which its models
did not reproduce.

Measured here on m113a1-B MODEL III (adaptive spring, track 2): the smallest vertical gap
between each hull wheel's circle (sprocket R 0.2438 m, idler R 0.2222 m: the radii the
contact model takes, the track wrapped at them as on the road wheels) and the terrain under
it, and the hull bottom corners' height over the terrain, through each crossing; then the
same gap with one estimate changed at a time.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ridsim_sym import pipeline  # noqa: E402

SPEEDS = (7.8, 12.8, 18.9)          # km/h: Figs 3.21-3.22 and 4.21-4.23
VEHICLE = ROOT / "ridsim_sym" / "vehicles" / "data" / "m113a1-B.toml"
FIELD_6IN = np.array([0.660, 0.197, 1.60])


def gap_to_terrain(course, cx, cy, r) -> float:
    """Smallest vertical gap between a circle (centre, radius) and the terrain under it."""
    x = cx + r * np.linspace(-1.0, 1.0, 81)
    ground = np.array(course.height(ca.DM(x[None, :]))).ravel()
    return float(np.min(cy - np.sqrt(np.maximum(r ** 2 - (x - cx) ** 2, 0.0)) - ground))


def crossing(vehicle, speed, overrides=None):
    """One 8" crossing: time, the sprocket's and idler's gaps and forces, the hull bottom
    corners' heights over the terrain, the seat trace."""
    case = pipeline.prepare(str(vehicle), "half-round-8in", model="III", speed_kmh=speed,
                            overrides=overrides)
    hull = case.vehicle.spec["hull"]
    result = pipeline.run(case, (case.course.length + hull["front"] - hull["rear"])
                          / (speed * pipeline.KMH) + 1.0)[0]
    gaps = {"sprocket": [], "idler": [], "hull front": [], "hull rear": []}
    for i in range(len(result.t)):
        corners, centres, radii = (np.array(a) for a in case.vehicle.outline(
            result.t[i], result.q[i], case.p))
        radii, n = radii.ravel(), centres.shape[1]
        for key, k in (("sprocket", n - 2), ("idler", n - 1)):
            gaps[key].append(gap_to_terrain(case.course, centres[0, k], centres[1, k], radii[k]))
        bottom = corners[:, np.argsort(corners[1])[:2]]
        for key, point in (("hull front", bottom[:, np.argmax(bottom[0])]),
                           ("hull rear", bottom[:, np.argmin(bottom[0])])):
            ground = float(np.array(case.course.height(ca.DM([[point[0]]]))).ravel()[0])
            gaps[key].append(float(point[1] - ground))
    return result, {k: np.array(v) for k, v in gaps.items()}


def jounce_variant(degrees, folder) -> Path:
    """m113a1-B with every arm's jounce stop `degrees` from its static angle (26 in the file)."""
    path = folder / f"m113a1-B-jounce{degrees}.toml"
    path.write_text(f'extends = "{VEHICLE}"\nname = "m113a1-B-jounce{degrees}"\n[units.arm]\n'
                    f"torsion = {{ upper_limit = {np.radians(degrees):.6f} }}\n")
    return path


def six_inch_errors(vehicle) -> np.ndarray:
    case = pipeline.prepare(str(vehicle), "half-round-6in", model="III", speed_kmh=14.3)
    m = pipeline.run(case, 2.5)[3]
    values = np.array([m["seat_peak_g"], m["seat_rms_g"], m["pitch_rms_rad_s2"]])
    return 100 * (values / FIELD_6IN - 1)


def figure(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, len(runs), figsize=(13, 8), sharex="col", squeeze=False)
    for column, (speed, (result, gaps)) in enumerate(runs.items()):
        gap_ax, force_ax, seat_ax = axes[:, column]
        for key, style in (("sprocket", "C0"), ("idler", "C1")):
            gap_ax.plot(result.t, 1000 * gaps[key], color=style, label=key)
            force_ax.plot(result.t, result[f"{key}_force"] / 1000, color=style, label=key)
        gap_ax.axhline(0, color="C3", lw=0.8)
        gap_ax.set_title(f"8 in half-round, {speed:g} km/h", fontsize=10)
        seat_ax.plot(result.t, result["seat_acc_y"] / 9.81, color="0.3", lw=0.8)
        seat_ax.set_xlabel("time (s)")
        if column == 0:
            gap_ax.set_ylabel("gap to terrain (mm)")
            force_ax.set_ylabel("contact force (kN)")
            seat_ax.set_ylabel("seat vertical (g), unfiltered")
            gap_ax.legend(fontsize=8)
        for ax in (gap_ax, force_ax, seat_ax):
            ax.grid(alpha=0.3)
        gap_ax.set_ylim(-80, 300)
    fig.suptitle("m113a1-B MODEL III: sprocket and idler against the terrain, 8 in half-round")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    import tempfile
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", default=str(ROOT / "docs" / "sprocket_ground.md"))
    args = parser.parse_args()
    nominal = {v: crossing(VEHICLE, v) for v in SPEEDS}
    figure_path = Path(args.write).with_suffix(".png")
    figure(nominal, figure_path)
    lines = ["# The sprocket and the ground after the 8\" half-round (scripts/sprocket_ground.py)",
             "", (__doc__ or "").strip(), "", "## As calibrated", "",
             "| km/h | sprocket: smallest gap, largest force | idler: smallest gap, largest force "
             "| hull bottom front / rear, lowest | pitch range |", "|---|---|---|---|---|"]
    def cell(result, gaps, key):
        return f"{1000 * gaps[key].min():.0f} mm, {result[key + '_force'].max() / 1000:.1f} kN"

    for speed, (result, gaps) in nominal.items():
        pitch = np.degrees(result["theta_h"])
        lines.append(f"| {speed:g} | {cell(result, gaps, 'sprocket')} | "
                     f"{cell(result, gaps, 'idler')} | "
                     f"{gaps['hull front'].min():.2f} / {gaps['hull rear'].min():.2f} m | "
                     f"{pitch.min():.1f} to {pitch.max():.1f} deg |")
    lines += ["", f"![gaps, forces and seat traces]({figure_path.name})", "",
              "## What would have to differ", "",
              "One estimate changed at a time (MODEL III, config B); the 6\" calibration run's "
              "errors against the field (seat peak / seat rms / pitch rms) beside the 8\" "
              "sprocket gap and force:", "",
              "| change | 6\" errors % | 7.8 km/h | 12.8 km/h | 18.9 km/h |",
              "|---|---|---|---|---|"]
    folder = Path(tempfile.mkdtemp())
    changes = [(f"jounce stops {deg} deg from static" + (" (STOP_READING, as calibrated)"
                                                          if deg == 26 else ""),
                jounce_variant(deg, folder), None) for deg in (26, 22, 19, 17, 15)]
    changes += [("I_h x0.7", VEHICLE, {"I_h": 0.7 * 6450.0}),
                ("I_h x1.3", VEHICLE, {"I_h": 1.3 * 6450.0}),
                ("shock absorbers x0.5", VEHICLE, {"shock1_damper_scale": 0.5,
                                                   "shock5_damper_scale": 0.5}),
                ("torsional damping x0.5", VEHICLE,
                 {f"torsion{i}_c": 75.0 for i in range(1, 6)})]
    for label, vehicle, overrides in changes:
        cells = []
        for speed in SPEEDS:
            result, gaps = crossing(vehicle, speed, overrides)
            cells.append(f"{1000 * gaps['sprocket'].min():.0f} mm, "
                         f"{result['sprocket_force'].max() / 1000:.1f} kN")
        if overrides is None:
            errors = six_inch_errors(vehicle)
        else:
            case = pipeline.prepare(str(vehicle), "half-round-6in", model="III",
                                    speed_kmh=14.3, overrides=overrides)
            m = pipeline.run(case, 2.5)[3]
            errors = 100 * (np.array([m["seat_peak_g"], m["seat_rms_g"],
                                      m["pitch_rms_rad_s2"]]) / FIELD_6IN - 1)
        lines.append(f"| {label} | " + " / ".join(f"{e:+.0f}" for e in errors) + " | "
                     + " | ".join(cells) + " |")
        print(lines[-1], file=sys.stderr, flush=True)
    Path(args.write).write_text("\n".join(lines) + "\n\n" + READING)
    print(f"wrote {args.write} and {figure_path}")


READING = """## Reading

- **The idler at 7.8 km/h: reproduced.** As the rear crosses the obstacle the idler strikes it
  (tens of kN through its radial spring), the downward pitch peak the thesis measured and
  predicted. At 12.8 and 18.9 km/h the rear crosses faster and the idler clears it.
- **The sprocket at 12.8 and 18.9 km/h: not reproduced, and the gap is small.** After the front
  road wheel comes off the obstacle the hull pitches nose-down and the sprocket comes within
  about 27 mm (12.8 km/h) and 15 mm (18.9 km/h) of the ground, without touching. The hull's
  bottom corners stay more than 0.3 m clear: a hull-terrain contact would not change these
  runs, so none is added. The track is wrapped around the sprocket at the same radius the
  road wheels roll on, so a track thickness would move both alike and not close the gap.
- **What closes it: less jounce travel at the front arms.** With the jounce stops 19 deg from
  the static arm angle instead of 26 the sprocket strikes at 12.8 and 18.9 km/h and not at
  7.8, as in the field; at 22 deg it misses by 7-9 mm. The stops' reference is the one open
  reading of Table 5.2 (data_and_targets.md: "the text does not pin down from which reference
  the clearances are measured"); 26 deg from static is the reading that gives Fig 3.15's total
  wheel travel of 0.216 m, and 19 deg would give about 0.18 m. The price is the calibration run:
  the 6" errors grow from -4/-2/-4 % to about +12/+12/+12 % (the same stops, closer, over the
  6" obstacle). Halving the shock absorbers brings the sprocket to touch
  at 12.8 km/h (2 kN) and to graze it at 18.9 (0.1 kN); the pitch inertia moves the gap the
  wrong way at one speed or the other.
- **Not tuned.** STOP_READING stays at 26 deg: the two disclosed statements it would trade
  between (Fig 3.15's travel and the 6" run against the sprocket impact seen in the field)
  cannot both be met by it, and the 8" runs are not a calibration target. The figures above
  say how far the model is from the impact, and what the impact costs elsewhere.
"""


if __name__ == "__main__":
    main()
