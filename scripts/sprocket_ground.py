"""The drive sprocket and the ground after the 8" half-round: when it strikes, and what each
estimate does to it (issue: the sprocket strike at 8"). Writes docs/sprocket_ground.md and its
figure:

    .venv/bin/python scripts/sprocket_ground.py [--write docs/sprocket_ground.md]

The thesis (secs 3.6, 4.3; Figs 3.21-3.22, 4.21-4.23), config B over the 8" half-round: at
7.8 km/h the idler strikes the obstacle as the vehicle's rear crosses it (a downward pitch
peak, measured and predicted); at 12.8 and 18.9 km/h the measured traces show a second upward
peak, the drive sprocket striking the ground just after the vehicle crossed, which its models
did not reproduce.

Measured here on m113a1-B MODEL III (adaptive spring, track 2): the smallest vertical gap
between each hull wheel's contact circle (the radius the belt wraps it at, sprocket 0.2438 m
and idler 0.2222 m, plus the track's ground face outside it, TRACK_FACE_DEPTH 35 mm) and the
terrain under it, and the hull bottom corners' height over the terrain, through each
crossing; then the same with one estimate changed at a time.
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
from ridsim_sym.ride.metrics import G, lowpass  # noqa: E402

SPEEDS = (7.8, 12.8, 18.9)          # km/h: Figs 3.21-3.22 and 4.21-4.23
VEHICLE = ROOT / "ridsim_sym" / "vehicles" / "data" / "m113a1-B.toml"
K_SPROCKET = 1_634_508.0            # N/m/rad, the sprocket/track radial spring (Table 4.3)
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
    names = case.model.parameters.names
    # the contact circle: the radius the belt wraps it at plus the track's face depth
    depth = {key: case.p[names.index(f"{key}_face_depth")] if f"{key}_face_depth" in names
             else 0.0 for key in ("sprocket", "idler")}
    for i in range(len(result.t)):
        corners, centres, radii = (np.array(a) for a in case.vehicle.outline(
            result.t[i], result.q[i], case.p))
        radii, n = radii.ravel(), centres.shape[1]
        for key, k in (("sprocket", n - 2), ("idler", n - 1)):
            gaps[key].append(gap_to_terrain(case.course, centres[0, k], centres[1, k],
                                            radii[k] + depth[key]))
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
              "sprocket gap and force, and the 8\" seat peak (25 Hz low-pass):", "",
              "| change | 6\" errors % | 7.8 km/h | 12.8 km/h | 18.9 km/h |",
              "|---|---|---|---|---|"]
    folder = Path(tempfile.mkdtemp())
    changes = [(f"jounce stops {deg} deg from static" + (" (STOP_READING, as calibrated)"
                                                          if deg == 26 else ""),
                jounce_variant(deg, folder), None) for deg in (26, 22, 19, 17, 15)]
    changes += [(f"track face depth {1000 * depth:.0f} mm" + (" (before it was kept)"
                                                             if depth == 0 else ""),
                 VEHICLE, {"sprocket_face_depth": depth, "idler_face_depth": depth})
                for depth in (0.0, 0.025, 0.045)]
    changes += [("I_h x0.7", VEHICLE, {"I_h": 0.7 * 6450.0}),
                ("I_h x1.3", VEHICLE, {"I_h": 1.3 * 6450.0}),
                ("shock absorbers x0.5", VEHICLE, {"shock1_damper_scale": 0.5,
                                                   "shock5_damper_scale": 0.5}),
                ("torsional damping x0.5", VEHICLE,
                 {f"torsion{i}_c": 75.0 for i in range(1, 6)}),
                ("sprocket contact 10x stiffer (K_sprocket)", VEHICLE,
                 {"K_sprocket": 10 * K_SPROCKET}),
                ("sprocket contact 30x stiffer", VEHICLE, {"K_sprocket": 30 * K_SPROCKET})]
    for label, vehicle, overrides in changes:
        cells = []
        for speed in SPEEDS:
            result, gaps = crossing(vehicle, speed, overrides)
            seat = lowpass(np.asarray(result["seat_acc_y"]), 1 / (result.t[1] - result.t[0]))
            cells.append(f"{1000 * gaps['sprocket'].min():.0f} mm, "
                         f"{result['sprocket_force'].max() / 1000:.1f} kN, "
                         f"{np.abs(seat).max() / G:.2f} g")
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
- **The sprocket at 12.8 and 18.9 km/h: reproduced, by the track's face depth.** After the
  front road wheel comes off the obstacle the hull pitches nose-down and the sprocket's pitch
  circle comes within about 28 mm (12.8 km/h) and 20 mm (18.9 km/h) of the ground; the track's
  ground face stands 35 mm outside that circle (TRACK_FACE_DEPTH), so the sprocket strikes
  the ground there, and not at 7.8 km/h, where the pitch circle stays 64 mm up: the field's
  pattern. Until this estimate the contact took the pitch circle itself for the ground face
  and the sprocket passed above the ground at every speed. The argument that "a track
  thickness would move the road wheels and the sprocket alike" (this note's earlier reading)
  does not hold: the hull's height over the ground is the measured c.g. height (the static
  target), whatever the road wheels' radius, so the face depth at the sprocket closes its gap
  by its whole amount. The strike needs a depth between about 28 mm (below it 12.8 km/h
  misses) and 64 mm (above it 7.8 km/h strikes too); a 6 in pitch double-pin shoe's pin line
  to pad face is in that range. The disclosed 6" run does not change: the sprocket does not
  reach the ground there.
- **What it does not bring: the level.** The strike raises the seat peak at 12.8 km/h from 0.67
  to 0.76 g and at 18.9 km/h from 1.25 to 1.64 g (docs/speed_trends.md); the field exceeded
  2.5 g at 12.8 km/h. A stiffer or deeper face (45 mm: 1.03 g at 12.8 km/h) moves it further,
  but the depth is a geometric estimate, not a value to fit to a withheld level.
- **The strike's stiffness sets the level, and the thesis's value was never tried in a
  strike.** The sprocket meets the ground through the radial spring of Table 4.3 (K 1.63
  MN/m/rad, a value for a wheel rolling on the track; its models never struck, secs 3.6,
  4.3), whose force grows as the penetration to the power 1.5: at the 7 mm of 12.8 km/h it is
  about 0.7 MN/m. Under the sprocket the track is a flat shoe on its rubber pad: E A / t =
  7-23 MN/m from the first contact (E 5-10 MPa over a 0.152 x 0.381 m shoe, 25-40 mm of pad),
  10-30 times the radial spring's there. With the contact 10 or 30 times stiffer (the table) the
  8" seat peak at 12.8 km/h is 1.49 or 2.02 g and at 18.9 km/h 3.34 or 4.24 g, against 0.75
  and 1.63 g, with nothing at 7.8 km/h and the 6" calibration run unchanged (the sprocket does
  not reach the ground there). This is the lead for the NRMM 8" shock curve (38.7 km/h against
  the field's 12.8): a flat-shoe contact for the hull wheels, estimated from the pad, not
  fitted to the withheld level. Not made the default here.
- **Other estimates, for comparison.** Jounce stops 19 deg from the static arm angle instead of
  26 also bring the strike, at the price of the calibration run (+12/+12/+12 %): STOP_READING
  stays at 26 deg. At 22 deg, the low end of STOP_READING's range, the calibration run stays
  within 5 % (-4 / +0 / -0 %) and the 8" seat peak is 1.82 g at 12.8 km/h and 2.80 g at 18.9:
  within that one reading's range the 8" level more than doubles, which the bands' 8" rows
  should show. Halving the shock absorbers grazes it; the pitch inertia moves the gap the
  wrong way at one speed or the other. The hull's bottom corners stay more than 0.3 m clear.
"""


if __name__ == "__main__":
    main()
