"""The M113A1's ride over the 6" and 8" half-rounds against speed, and the mechanisms that act
only at speed, one at a time (issue: too harsh at speed, and the sprocket strike at 8").
Writes docs/speed_trends.md and its figure:

    .venv/bin/python scripts/speed_trends.py [--write docs/speed_trends.md]

The field's pattern (the issue; the levels are withheld): on the 6" obstacle the seat peak at
28-29 km/h is about what it is at 20-22 km/h and the pitch rms does not rise; MODEL III's seat
peak at 29 km/h lies above MODEL II's (sec 5.3); at 8" the drive sprocket strikes the ground
just after the vehicle crossed at 12.8 and 18.9 km/h, not at 7.7 (secs 3.6, 4.3).

Every run is at rtol 1e-4 (STUDY_RTOL): at the ride tolerance a peak's step-sequence error
is the size of the differences between the mechanisms.

What is measured:
  * Table 3.3's runs (configs B, C, D at their actual speeds and record windows): seat peak,
    seat rms, pitch rms, and the ratios peak(28-29) / peak(20-22), pitch(28-29) / pitch(20-22)
    that the done-when states (within 10 %, at most +5 %);
  * the force path (solvers/force_path.py, `simulate --forces`) of config B at 14.3, 20.1 and
    29.4 km/h: which forces' parts of the seat acceleration grow with speed;
  * every mechanism the issue names that a parameter or an overlay vehicle file can express,
    on its own: its trend ratios, the disclosed run's errors, and the 8" sprocket gap and force
    (scripts/sprocket_ground.py's crossing);
  * the two contact damping laws (the file's and eq 2.29's) on MODEL III and II, and eq 2.29's
    with SHOCK_INCLINED refitted to the disclosed run, alone and with the shock absorbers held
    at their 2 m/s force beyond it;
  * seat peak, seat rms and pitch rms against speed, 10-35 km/h, both obstacles, configs B, C
    and D, MODEL II and III (the figure), and the sine course's pitch rms;
  * the pitch energy against the record windows, and the seat peak through a cushion filter
    (the measured channel is the driver-seat interface);
  * the obstacle's drag: how much speed a free hull would lose, before the seat peak and over
    the record (a fore-aft degree of freedom against the imposed speed);
  * the upper strand against the road wheels' tops: how far the strand of track model 2 passes
    through them, at rest and during the crossings (the thesis's Fig 4.5 found it resting on
    wheels 3 and 4, which its model leaves out), and what resting on them changes
    (`[track] rests_on_wheels`).
"""
from __future__ import annotations

import argparse
import fnmatch
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from ridsim_sym import pipeline  # noqa: E402
from ridsim_sym.components.track import (belt_tangent, quadratic_strand,  # noqa: E402
                                         taut_path_excess)
from ridsim_sym.ride.metrics import lowpass  # noqa: E402
from ridsim_sym.solvers.force_path import force_path, grouped  # noqa: E402
from ridsim_sym.validate import FIELD_6IN, run_window  # noqa: E402
from calibrate_m113a1 import fit_shock  # noqa: E402
from sprocket_ground import crossing  # noqa: E402

DATA = ROOT / "ridsim_sym" / "vehicles" / "data"
TABLE_3_3 = {"B": [(14.3, 3.0), (20.1, 2.5), (29.4, 1.8)],
             "C": [(14.9, 2.5), (22.3, 2.0), (28.2, 1.6)],
             "D": [(15.4, 2.5), (22.3, 2.0), (28.5, 1.6)]}
SPROCKET_SPEEDS = (7.7, 12.8, 18.9)
SWEEP_KMH = (10.0, 14.0, 18.0, 22.0, 26.0, 30.0, 35.0)
KEYS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")
# the M113A1's A1 unit friction (FRICTION_EQUIVALENT, 900 N at the wheel) seen at the bar
# through the static lever R_a cos(theta_s) = 0.295 m: the same hardware's friction torque
A1_FRICTION_TORQUE = 900.0 * 0.295

# Each mechanism: (label, what the thesis says of it, overlay TOML text for [units] or None,
# parameter changes {pattern: ("scale" | "set", value)}).
BEFORE = {"*_face_depth": ("set", 0.0)}     # the model as it stood at 6c37e63
MIDPOINT = '[contact]\ndamping_law = "terrain-midpoint"\n'     # eqs 2.28-2.29 as written
STRAND_ON_WHEELS = "[track]\nrests_on_wheels = true\n"        # Fig 4.5's strand on the wheels
STRAND_SUPPORTS = "[track]\nstrand_supports = [3, 4]\n"        # and at rest on wheels 3 and 4
_CLAMPED_2 = ('[units.arm-shock.shock.law.damper]\nx = [-2.0, -0.4064, 0.0, 0.4064, 2.0]\n'
              'y = [-7875.0, -4007.0, 0.0, 4007.0, 7875.0]\nbeyond = "clamp"\n')
MECHANISMS = [
    ("as now (TRACK_FACE_DEPTH 35 mm kept)", "the one mechanism kept: the sprocket's pitch "
     "circle is not the track's ground face", None, {}),
    ("before: no track face depth (6c37e63)", "", None, BEFORE),
    ("C_rw = 0 on every contact",
     "secs 4.3, 5.3: C_rw = 5 kN s/m was introduced because it 'smoothened the ride'; 0 is "
     "MODEL I as first published", None, {"C_wheel?": ("set", 0.0)}),
    ("C_rw halved", "the caption OCR '5.0 N.s/m' against the text's '5 kN.s/m'", None,
     {"C_wheel?": ("scale", 0.5)}),
    ("shock absorbers held at their 2 m/s force beyond it",
     "Fig 3.17 is read to 2 m/s; beyond it the table extrapolates its upper slope; a "
     "blow-off valve holds the force instead", _CLAMPED_2, {}),
    ("shock absorbers held at their 1 m/s force beyond it",
     "as above, blowing off at half the velocity",
     '[units.arm-shock.shock.law.damper]\nx = [-1.0, -0.4064, 0.0, 0.4064, 1.0]\n'
     'y = [-5448.0, -4007.0, 0.0, 4007.0, 5448.0]\nbeyond = "clamp"\n', {}),
    ("shock absorbers halved", "Fig 3.17's level is the fitted SHOCK_INCLINED", None,
     {"shock?_damper_scale": ("scale", 0.5)}),
    ("torsional damping as friction (150 N m s/rad to 266 N m)",
     "sec 5.3: 'a frictional damping torque of magnitude of 150 (N.m.s/rad)'; eq 5.32's text: "
     "'a torsional damper, which may have highly non-linear characteristics such as Coulomb "
     "friction'; capped at the A1 unit's friction seen at the bar",
     f"[units.arm.torsion]\nc = 0.0\nfriction = {A1_FRICTION_TORQUE:.1f}\n"
     f"friction_vs = {A1_FRICTION_TORQUE / 150.0:.4f}\n", {}),
    ("torsional damping doubled", "150 N m s/rad is one number of Table 5.2's text", None,
     {"torsion?_c": ("scale", 2.0)}),
    ("jounce stops 4x softer", "Table 5.2's stop rate read as a rubber stop's, not steel's",
     None, {"torsion?_upper_rate": ("scale", 0.25)}),
    ("no jounce stops", "how much of the trend the stops make", None,
     {"torsion?_upper_rate": ("set", 0.0)}),
    ("blow-off at 2 m/s with jounce stops 4x softer",
     "the two together: Fig 3.17's curve held beyond its 2 m/s, and Table 5.2's stop rate read "
     "as a rubber stop's", _CLAMPED_2, {"torsion?_upper_rate": ("scale", 0.25)}),
    ("blow-off at 2 m/s without jounce stops",
     "how much of the capped dampers' growth the stops take", _CLAMPED_2,
     {"torsion?_upper_rate": ("set", 0.0)}),
    ("the contact damping by eq 2.29 (terrain-midpoint)",
     "secs 2.4.1, 4.2.1: C_rw times the terrain-imposed rate at the patch's mid-point, "
     "V_x tan(gamma) cos(gamma) - Ydot cos(gamma) (eqs 2.28-2.29), where the file's law takes "
     "the exact rate of the chord patch's deflection", MIDPOINT, {}),
    ("eq 2.29 with the shock absorbers held at their 2 m/s force beyond it",
     "the two together: the thesis's contact damping, and Fig 3.17's curve not extrapolated "
     "past its last reading", MIDPOINT + _CLAMPED_2, {}),
    ("the upper strand resting on the road wheels (rests_on_wheels)",
     "sec 4.2.2.1: the measured strand 'rests on top of the third and fourth road wheels' "
     "(Fig 4.5), which the thesis's model does not consider", STRAND_ON_WHEELS, {}),
    ("the slack strand lying on road wheels 3 and 4 (strand_supports)",
     "Fig 4.5, sec 4.2.2.1: the measured strand sags less than the model's, resting on the "
     "third and fourth road wheels, more so at the lower pre-tensions", STRAND_SUPPORTS, {}),
    ("eq 2.29, the shocks held beyond 2 m/s, and the strand on wheels 3 and 4",
     "the three together, each a reading of the thesis's own text and figures",
     MIDPOINT + _CLAMPED_2 + STRAND_SUPPORTS, {}),
    ("track face depth 25 mm", "TRACK_FACE_DEPTH's range, low end", None,
     {"*_face_depth": ("set", 0.025)}),
    ("track face depth 45 mm", "TRACK_FACE_DEPTH's range, high end", None,
     {"*_face_depth": ("set", 0.045)}),
]


def variant(config, overlay, folder) -> Path:
    """The bundled configuration, or an overlay that extends it with `overlay`."""
    base = DATA / f"m113a1-{config}.toml"
    if overlay is None:
        return base
    path = folder / f"m113a1-{config}-{abs(hash(overlay)) % 10 ** 8}.toml"
    path.write_text(f'extends = "{base}"\nname = "{path.stem}"\n{overlay}')
    return path


def prepared(vehicle, course, speed, changes, model="III"):
    case = pipeline.prepare(str(vehicle), course, model=model, speed_kmh=speed)
    names = case.model.parameters.names
    for pattern, (how, value) in changes.items():
        matched = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        assert matched, pattern
        for name in matched:
            k = names.index(name)
            case.p[k] = case.p[k] * value if how == "scale" else value
    return case


# The trend study's tolerance: at the ride tolerance (1e-3) a peak carries its step sequence's
# error, up to 2.4 % on these runs (config C's 6" at 22.3 km/h: 0.905 g against 0.884 g at
# 1e-5), the size of the differences between the mechanisms' ratios; 1e-4 holds the peaks
# within about 0.1 % (docs/performance.md).
STUDY_RTOL = 1e-4


def metrics(vehicle, course, speed, window, changes, model="III"):
    case = prepared(vehicle, course, speed, changes, model)
    result, _, _, m = pipeline.run(case, window, rtol=STUDY_RTOL)
    return case, result, m


def trend(vehicles, changes, model="III"):
    """Table 3.3's runs: {config: [(peak, rms, pitch) per speed]}, and the two ratios."""
    rows = {}
    for config, runs in TABLE_3_3.items():
        rows[config] = [tuple(metrics(vehicles[config], "half-round-6in", v, w, changes,
                                      model)[2][k] for k in KEYS) for v, w in runs]
    ratios = {c: (r[2][0] / r[1][0], r[2][2] / r[1][2]) for c, r in rows.items()}
    return rows, ratios


def disclosed(vehicle, changes, model="III"):
    m = metrics(vehicle, "half-round-6in", 14.3, 2.5, changes, model)[2]
    return [100 * (m[k] / FIELD_6IN[k] - 1) for k in KEYS]


def damping_laws(plain, folder) -> list[str]:
    """The two contact damping laws, on MODEL III and II: the disclosed run, config B's 6"
    peaks at Table 3.3's speeds, the trend ratios; and the eq 2.29 law with SHOCK_INCLINED
    refitted as scripts/calibrate_m113a1.py fits it (MODEL I/II's vertical shock absorbers are
    0.75 of that curve, SHOCK_VERTICAL, so they take the same scale)."""
    midpoint = {c: variant(c, MIDPOINT, folder) for c in TABLE_3_3}
    held = {c: variant(c, MIDPOINT + _CLAMPED_2, folder) for c in TABLE_3_3}
    fit = lambda vehicles: fit_shock({}, lambda overrides: metrics(
        vehicles["B"], "half-round-6in", 14.3, 2.5,
        {name: ("set", value) for name, value in overrides.items()})[2])
    scale, held_scale = fit(midpoint), fit(held)
    refitted = {"III": {"shock?_damper_scale": ("scale", scale)},
                "II": {"susp?_damper_scale": ("scale", scale)}}
    lines = ["## The contact damping law (eqs 2.28-2.30)", "",
             "The radial springs' damping is C_rw (5 kN s/m) times a rate. The file's law takes "
             "the exact rate of the chord patch's deflection R (1 - cos a); eq 2.29 takes the "
             "terrain-imposed rate at the patch's mid-point, Xdot sin(gamma) - Ydot "
             "cos(gamma), gamma the terrain's slope there (`[contact] damping_law`, "
             "components/wheels.py). On one straight patch they agree. Where a road wheel on "
             "the ground first grazes the obstacle ahead, the chord's front end runs along the "
             "rim at a rate without bound, and the first law's damping spikes, in proportion "
             "to the speed; eq 2.29's mid-point then still lies over the ground between the "
             "two patches.", "",
             "| law | MODEL | disclosed run % (peak / rms / pitch) | B seat peak 14.3 / 20.1 / "
             "29.4 km/h, g | B peak, pitch | C peak, pitch | D peak, pitch |",
             "|---|---|---|---|---|---|---|"]
    none = {"III": {}, "II": {}}
    for label, vehicles, by_model in (("patch-deflection (the file's)", plain, none),
                                      ("terrain-midpoint (eq 2.29)", midpoint, none),
                                      (f"terrain-midpoint, SHOCK_INCLINED refitted "
                                       f"(x{scale:.2f})", midpoint, refitted),
                                      ("terrain-midpoint, the shocks held beyond 2 m/s", held,
                                       {"III": {}}),
                                      (f"terrain-midpoint, the shocks held beyond 2 m/s, "
                                       f"SHOCK_INCLINED refitted (x{held_scale:.2f})", held,
                                       {"III": {"shock?_damper_scale": ("scale", held_scale)}})):
        for model, changes in by_model.items():
            rows, ratios = trend(vehicles, changes, model)
            errors = disclosed(vehicles["B"], changes, model)
            lines.append(f"| {label} | {model} | " + " / ".join(f"{e:+.1f}" for e in errors)
                         + " | " + " / ".join(f"{r[0]:.3f}" for r in rows["B"]) + " | "
                         + " | ".join(f"x{p:.2f}, x{q:.2f}" for p, q in ratios.values()) + " |")
    return lines + [""]


def sprocket(vehicle, changes):
    """(gap mm, force kN) of the sprocket at each SPROCKET_SPEEDS on the 8"."""
    out = []
    for speed in SPROCKET_SPEEDS:
        overrides = None
        if changes:
            case = prepared(vehicle, "half-round-8in", speed, changes)
            names = case.model.parameters.names
            overrides = {n: case.p[names.index(n)] for pattern in changes
                         for n in names if fnmatch.fnmatchcase(n, pattern)}
        result, gaps = crossing(vehicle, speed, overrides)
        out.append((1000 * gaps["sprocket"].min(), result["sprocket_force"].max() / 1000))
    return out


def group(name):
    head = name.split(" ")[0]
    for key in ("torsion", "shock", "contact_wheel", "track_wheel", "susp"):
        if head.startswith(key):
            part = name.split(" ")[1] if " " in name else ""
            return f"{key}s {part}".strip() if key != "contact_wheel" else "road wheel contacts"
    return name


def force_table(vehicle):
    """Each force group's part of the seat acceleration at the seat peak (m/s^2, 25 Hz, from
    rest) and its own rms, config B MODEL III at Table 3.3's speeds."""
    table, peaks = {}, []
    for speed, window in TABLE_3_3["B"]:
        case, result, _ = metrics(vehicle, "half-round-6in", speed, window, {})
        path = grouped(force_path(case.model.equations, result, case.p), group).from_rest()
        parts = np.column_stack([lowpass(path.output[:, c], 150.0)
                                 for c in range(len(path.names))])
        total = parts.sum(axis=1)
        k = int(np.argmax(np.abs(total)))
        peaks.append((float(result.t[k]), float(total[k])))
        for c, name in enumerate(path.names):
            table.setdefault(name, []).append((float(parts[k, c]),
                                               float(np.sqrt(np.mean(parts[:, c] ** 2)))))
    return table, peaks


def windows_and_interface(vehicle, law="the file's contact damping", others=None) -> list[str]:
    """Two readings of the 6" trend that no parameter expresses, on config B's Table 3.3 runs:
    (1) the pitch acceleration's energy (its square integrated over the record) against the
    record window, which shortens with speed (3.0, 2.5, 1.8 s): an rms over a shorter record
    of the same transient is higher by sqrt(T1 / T2); (2) the measured channel is the
    driver-seat interface (sec 3.5), not the seat base the model (seat option (b)) gives:
    the seat's vertical acceleration through a cushion-and-occupant base-excitation filter
    (natural frequency f_n, damping ratio z) before the 25 Hz low-pass, with the disclosed
    run's seat peak and rms errors through it, and the same ratio for `others` ({config:
    vehicle}) at the seated occupant's settings (CUSHIONS)."""
    import scipy.signal
    runs = TABLE_3_3["B"]
    traces = []
    for v, w in [(14.3, 2.5), *runs]:            # the disclosed run's window first
        _, result, m = metrics(vehicle, "half-round-6in", v, w, {})
        t = np.asarray(result.t)
        traces.append((t, np.asarray(result.outputs["seat_acc_y"]),
                       lowpass(np.asarray(result.outputs["pitch_acc"]), 150.0), m))
    disclosed_run, traces = traces[0], traces[1:]
    lines = [f"## The record windows, and the seat interface (config B, {law})", "",
             "| km/h | window s | pitch rms rad/s² | pitch energy (rad/s²)² s | the rms the "
             "14.3 km/h energy would give over this window |", "|---|---|---|---|---|"]
    energy0 = None
    for (v, w), (t, _, pitch, m) in zip(runs, traces):
        energy = float(np.sum(pitch ** 2) * (t[1] - t[0]))
        energy0 = energy if energy0 is None else energy0
        lines.append(f"| {v:g} | {w:g} | {m['pitch_rms_rad_s2']:.3f} | {energy:.2f} | "
                     f"{np.sqrt(energy0 / w):.3f} |")

    def through(t, a, fn, z):
        """(peak, rms) in g of the seat acceleration through the cushion, 25 Hz low-pass."""
        wn = 2 * np.pi * fn
        _, y, _ = scipy.signal.lsim(([2 * z * wn, wn ** 2], [1, 2 * z * wn, wn ** 2]), a, t)
        filtered = lowpass(y, 150.0)
        return float(np.max(np.abs(filtered))) / 9.81, float(np.sqrt(np.mean(filtered ** 2))) / 9.81

    lines += ["", "The seat peak through a cushion-and-occupant filter (base excitation): the "
              "disclosed run's seat peak and rms errors against the field through it, and the "
              "peak's ratio 29.4 / 20.1 km/h (the field: within 1.10; as run, rigid: "
              f"x{traces[2][3]['seat_peak_g'] / traces[1][3]['seat_peak_g']:.2f})", "",
              "| f_n Hz | damping ratio | disclosed seat peak % | disclosed seat rms % | "
              "29.4 / 20.1 km/h |", "|---|---|---|---|---|"]
    for fn in (4.0, 5.0, 6.0, 8.0, 10.0):
        for z in (0.2, 0.3, 0.5):
            peak, rms = through(disclosed_run[0], disclosed_run[1], fn, z)
            p = [through(t, a, fn, z)[0] for t, a, _, _ in traces]
            lines.append(f"| {fn:g} | {z:g} | {100 * (peak / FIELD_6IN['seat_peak_g'] - 1):+.0f}"
                         f" | {100 * (rms / FIELD_6IN['seat_rms_g'] - 1):+.0f} | "
                         f"x{p[2] / p[1]:.2f} |")
    for config, other in (others or {}).items():
        seat = [(np.asarray(r.t), np.asarray(r.outputs["seat_acc_y"]))
                for r in (metrics(other, "half-round-6in", v, w, {})[1]
                          for v, w in TABLE_3_3[config][1:])]
        ratios = [through(*seat[1], fn, z)[0] / through(*seat[0], fn, z)[0]
                  for fn, z in CUSHIONS]
        lines.append("")
        lines.append(f"Config {config}, the ratio at 28-29 over 20-22 km/h through the cushion: "
                     + ", ".join(f"{fn:g} Hz / {z:g} x{r:.2f}"
                                 for (fn, z), r in zip(CUSHIONS, ratios)))
    return lines + [""]


# a seated occupant on a foam cushion: the vertical resonance about 4-5 Hz, heavily damped
CUSHIONS = ((4.0, 0.3), (4.0, 0.5), (5.0, 0.3), (5.0, 0.5))


def drag(vehicle) -> list[str]:
    """The obstacle's drag against the imposed constant speed (a fore-aft degree of freedom of
    the hull, the thesis's sec 7.3): on config B's Table 3.3 runs, the rearward impulse of the
    wheels' and hull wheels' contact forces over the record, and the speed it would take from
    the hull and the arms (their masses alone: an upper bound, the track's mass left out),
    over the whole record and up to the seat peak."""
    lines = ["## The obstacle's drag, against the imposed speed (config B)", "",
             "| km/h | rearward contact impulse, record N s | to the seat peak N s | "
             "speed lost, record | to the seat peak |", "|---|---|---|---|---|"]
    for v, w in TABLE_3_3["B"]:
        case, result, _ = metrics(vehicle, "half-round-6in", v, w, {})
        t, o = np.asarray(result.t), result.outputs
        fx = sum(np.asarray(o[n]) for n in o if n.endswith("_Fx") and not n.startswith("track_"))
        names = case.model.parameters.names
        mass = sum(case.p[k] for k, n in enumerate(names)
                   if n == "m_h" or fnmatch.fnmatchcase(n, "m_w?"))
        seat = lowpass(np.asarray(o["seat_acc_y"]), 1 / (t[1] - t[0]), 25.0)
        upto = t <= t[np.argmax(np.abs(seat))]
        rearward = np.minimum(fx, 0.0)
        whole, early = (float(np.trapezoid(rearward[k], t[k])) for k in (slice(None), upto))
        speed = v * pipeline.KMH
        lines.append(f"| {v:g} | {-whole:.0f} | {-early:.0f} | {100 * -whole / mass / speed:.1f} % "
                     f"| {100 * -early / mass / speed:.1f} % |")
    lines.append("")
    return lines


def strand_sag(law: dict, hanging_length: float) -> float:
    """The sag of track model 2's strand at a hanging length (eq 4.18), and at the point of
    stretching's sag S_T1 while stretched: the strand's shape there (the model then pulls
    sprocket and idler along AB, as the thesis's taut strand)."""
    stretching = law["point_of_stretching"]
    if hanging_length <= stretching["L_h1_m"]:
        return stretching["S_T1_m"]
    b0, b1, b2 = law["sag_fit_b"]
    return max(b0 + b1 * hanging_length + b2 * hanging_length ** 2, 1e-4)


def strand_clearance(case, t, q, sag):
    """Height of the upper strand (the quadratic through the idler's top A, the sprocket's top B
    and the sag point, eqs 4.7-4.9) above each road wheel's top, m: negative where the strand
    passes through the wheel; the length of the taut path from B to A over the wheels' tops
    (their upper hull: the shortest a strand lifted by them can be); and |AB|."""
    _, centers, radii = (np.array(v) for v in case.vehicle.outline(t, q, case.p))
    centers, radii = centers.T, radii.ravel()        # road wheels 1..N, sprocket, idler
    B, A, _ = (np.array(v).ravel() for v in belt_tangent(centers[-2], radii[-2],
                                                        centers[-1], radii[-1]))
    weight = case.vehicle.spec["track_spec"]["data"]["weight"]
    tan_A, tan_B = (float(v) for v in quadratic_strand(A, B, sag, weight)[3:])
    curvature = (tan_B - tan_A) / (2 * (B[0] - A[0]))            # y = tan_A x + curvature x^2
    x = centers[:-2, 0] - A[0]
    tops = np.column_stack([centers[:-2, 0], centers[:-2, 1] + radii[:-2]])
    chord = float(np.linalg.norm(B - A))
    excess = taut_path_excess(len(tops) + 2)(np.column_stack([B, *tops, A]))[0]
    return A[1] + tan_A * x + curvature * x ** 2 - tops[:, 1], chord + float(excess), chord


def upper_strand(folder) -> list[str]:
    """The strand against the road wheels' tops: at rest for configs A-D, and its least height
    above each wheel over config B's Table 3.3 runs."""
    lines = ["## The upper strand against the road wheels' tops (track model 2)", "",
             "The strand's height above each road wheel's top, m (negative: the strand passes "
             "through the wheel). At rest:", "",
             "| config | pre-tension kN | sag m | wheel 1 | wheel 2 | wheel 3 | wheel 4 | wheel 5 |",
             "|---|---|---|---|---|---|---|---|"]
    for config in "ABCD":
        case = pipeline.prepare(str(DATA / f"m113a1-{config}.toml"), "flat")
        settled, _ = pipeline.modes(case)
        track = case.vehicle.spec["track_spec"]
        # at rest the loop has its initial length (L0_track), so the strand its initial L_h0
        sag = strand_sag(track["strand_law"], track["strand_law"]["initial_hanging_length_m"])
        cells = " | ".join(f"{v:+.3f}" for v in strand_clearance(case, 0.0, settled.q, sag)[0])
        lines.append(f"| {config} | {track['data']['pretension'] / 1e3:g} | {sag:.3f} | {cells} |")
    lines += ["", "Over config B's Table 3.3 runs: each wheel's least height of the strand above "
              "its top (when); how far the taut path over the wheels' tops, B to A, runs longer "
              "than the chord AB at most (when), and longer than the strand's length in the "
              "model (its hanging length L_h while slack, L_h1 at the point of stretching while "
              "stretched: the model keeps the S_T1 shape and stretches the belt):", "",
              "| km/h | wheel 1 | wheel 2 | wheel 3 | wheel 4 | wheel 5 | path over AB, most | "
              "path over the strand's length, most | seat peak at |",
              "|---|---|---|---|---|---|---|---|---|"]
    for v, w in TABLE_3_3["B"]:
        case, result, _ = metrics(DATA / "m113a1-B.toml", "half-round-6in", v, w, {})
        law = case.vehicle.spec["track_spec"]["strand_law"]
        stretching = law["point_of_stretching"]["L_h1_m"]
        hanging = result.outputs["track_hanging_length"]
        each = [strand_clearance(case, t, q, strand_sag(law, float(h)))
                for t, q, h in zip(result.t, result.q, hanging)]
        heights = np.array([height for height, _, _ in each])
        over_chord = np.array([taut - chord for _, taut, chord in each])
        over_strand = np.array([taut - max(float(h), stretching)
                                for (_, taut, _), h in zip(each, hanging)])
        least = heights.argmin(axis=0)
        seat = lowpass(np.asarray(result.outputs["seat_acc_y"]), 150.0, 25.0)
        most = lambda x: f"{1e3 * x.max():+.1f} mm ({result.t[int(np.argmax(x))]:.2f} s)"
        cells = " | ".join(f"{heights[k, i]:+.3f} ({result.t[k]:.2f} s)"
                           for i, k in enumerate(least))
        lines.append(f"| {v:g} | {cells} | {most(over_chord)} | {most(over_strand)} | "
                     f"{result.t[int(np.argmax(np.abs(seat)))]:.2f} s |")
    lines += ["", "With the strand resting on the wheels (`[track] rests_on_wheels`: the strand "
              "runs over the wheels that rise above AB, and their lift takes up its length), "
              "config B:", "", "| km/h | largest lift (when) | largest change of the track "
              "tension | seat peak, seat rms, pitch rms against the file's |", "|---|---|---|---|"]
    for v, w in TABLE_3_3["B"]:
        runs = [metrics(vehicle, "half-round-6in", v, w, {}) for vehicle in
                (DATA / "m113a1-B.toml", variant("B", STRAND_ON_WHEELS, folder))]
        (_, file, file_m), (_, strand, strand_m) = runs
        lift = strand.outputs["track_strand_lift"]
        change = np.abs(strand.outputs["track_tension"] - file.outputs["track_tension"]).max()
        lines.append(f"| {v:g} | {1e3 * lift.max():.1f} mm ({strand.t[int(np.argmax(lift))]:.2f} "
                     f"s) | {change / 1e3:.1f} kN | "
                     + ", ".join(f"{100 * (strand_m[k] / file_m[k] - 1):+.1f} %" for k in KEYS)
                     + " |")
    lines.append("")
    return lines


PRETENSIONS_N = (7500.0, 10000.0, 12500.0)      # configs C, B and D's settings


def pretension(folder) -> list[str]:
    """Config D's Table 3.3 runs (22.3 and 28.5 km/h) at each of the three configurations'
    track pre-tensions, under the file's contact damping and under eq 2.29's with the shocks
    held beyond 2 m/s: how the trend ratios follow the belt's tension alone."""
    lines = ["## The track's pre-tension and the trend (config D's runs)", "",
             "Config D's Table 3.3 runs at 22.3 and 28.5 km/h with the track pre-tension "
             "of config C, B or D, all else D's: the ratios 28.5 / 22.3 km/h (the field, on B, "
             "C and D alike: peak within 1.10, pitch at most 1.05).", "",
             "| pre-tension kN | the file's: peak, pitch | eq 2.29, shocks held beyond 2 m/s: "
             "peak, pitch |", "|---|---|---|"]
    for tension in PRETENSIONS_N:
        cells = []
        for law in ("", MIDPOINT + _CLAMPED_2):
            vehicle = variant("D", law + f"[track]\npretension = {tension}\n", folder)
            rows = [tuple(metrics(vehicle, "half-round-6in", v, w, {})[2][k] for k in KEYS)
                    for v, w in TABLE_3_3["D"][1:]]
            cells.append(f"x{rows[1][0] / rows[0][0]:.2f}, x{rows[1][2] / rows[0][2]:.2f}")
        lines.append(f"| {tension / 1e3:g} | " + " | ".join(cells) + " |")
    return lines + [""]


def sweep(vehicles, model, changes=None):
    """{(config, course): [(speed, peak, rms, pitch)]} over SWEEP_KMH."""
    out = {}
    for config in TABLE_3_3:
        for course in ("half-round-6in", "half-round-8in"):
            out[(config, course)] = [
                (v, *(metrics(vehicles[config], course, v, run_window(v), changes or {},
                              model)[2][k] for k in KEYS)) for v in SWEEP_KMH]
    return out


def figure(sweeps, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), sharex=True)
    labels = ("seat peak (g)", "seat rms (g)", "pitch rms (rad/s²)")
    for row, course in enumerate(("half-round-6in", "half-round-8in")):
        for col, label in enumerate(labels):
            ax = axes[row, col]
            for key, style in (("III", "-"), ("III before", ":"), ("II", "--")):
                for config, color in zip(TABLE_3_3, ("C0", "C1", "C2")):
                    rows = sweeps[key][(config, course)]
                    ax.plot([r[0] for r in rows], [r[col + 1] for r in rows], style,
                            color=color, marker="o", ms=3, label=f"{config} MODEL {key}")
            ax.set_title(f"{course}: {label}", fontsize=9)
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("speed (km/h)")
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", default=str(ROOT / "docs" / "speed_trends.md"))
    args = parser.parse_args()
    start = time.perf_counter()
    log = lambda text: print(text, file=sys.stderr, flush=True)
    folder = Path(tempfile.mkdtemp())
    plain = {c: DATA / f"m113a1-{c}.toml" for c in TABLE_3_3}
    lines = [__doc__.split("\n\nWhat is measured")[0].replace(
        "Writes\ndocs/speed_trends.md and its figure:", "Made by").strip(), ""]

    log("Table 3.3's runs, MODEL III and II")
    for model in ("III", "II"):
        rows, ratios = trend(plain, {}, model)
        lines += [f"## Table 3.3's 6\" runs, MODEL {model} (as calibrated)", "",
                  "| config | km/h | window s | seat peak g | seat rms g | pitch rms rad/s² |",
                  "|---|---|---|---|---|---|"]
        for config, runs in TABLE_3_3.items():
            lines += [f"| {config} | {v:g} | {w:g} | {r[0]:.3f} | {r[1]:.3f} | {r[2]:.3f} |"
                      for (v, w), r in zip(runs, rows[config])]
        lines += ["", "Ratios 28-29 km/h over 20-22 km/h (the field: peak within 1.10, pitch at "
                  "most 1.05): " + ", ".join(f"{c} peak x{p:.2f}, pitch x{q:.2f}"
                                             for c, (p, q) in ratios.items()), ""]
        if model == "III":
            iii_29 = rows["B"][2][0]
        else:
            lines += [f"At 29.4 km/h (config B) MODEL III's seat peak is {iii_29:.3f} g and "
                      f"MODEL II's {rows['B'][2][0]:.3f} g: the thesis (sec 5.3) has MODEL III "
                      "above MODEL II there.", ""]

    log("force path")
    table, peaks = force_table(plain["B"])
    lines += ["## The force path, config B MODEL III", "",
              "Each force's part of the seat's vertical acceleration (m/s², 25 Hz low-pass, "
              "from rest; solvers/force_path.py) at the seat peak, and the rms of the part over "
              "the window; the parts sum to the seat's acceleration. Seat peaks: "
              + ", ".join(f"{v:g} km/h {p / 9.81:+.3f} g at {t:.3f} s"
                          for (v, _), (t, p) in zip(TABLE_3_3["B"], peaks)), "",
              "| force | " + " | ".join(f"at the peak, {v:g} km/h" for v, _ in TABLE_3_3["B"])
              + " | " + " | ".join(f"rms, {v:g} km/h" for v, _ in TABLE_3_3["B"]) + " |",
              "|---|" + "---|" * 6]
    for name, cells in table.items():
        if max(abs(a) for a, _ in cells) < 0.01 and max(b for _, b in cells) < 0.01:
            continue
        lines.append(f"| {name} | " + " | ".join(f"{a:+.2f}" for a, _ in cells) + " | "
                     + " | ".join(f"{b:.2f}" for _, b in cells) + " |")
    lines.append("")

    log("windows and the seat interface")
    lines += windows_and_interface(plain["B"])
    lines += windows_and_interface(variant("B", MIDPOINT, folder), "eq 2.29's contact damping",
                                   {c: variant(c, MIDPOINT, folder) for c in ("C", "D")})
    log("the obstacle's drag")
    lines += drag(plain["B"])
    log("the upper strand")
    lines += upper_strand(folder)
    log("the track's pre-tension")
    lines += pretension(folder)

    log("mechanisms")
    lines += ["## Each mechanism on its own (MODEL III)", "",
              "Trend: seat peak and pitch rms at 28-29 over 20-22 km/h, Table 3.3's runs; the "
              "disclosed run's errors against the field (seat peak / seat rms / pitch rms, "
              "must stay within 5 %); the sprocket's smallest gap and largest force after the "
              "8\" at 7.7 / 12.8 / 18.9 km/h (the field: a strike at 12.8 and 18.9 only).", "",
              "| mechanism | B peak, pitch | C peak, pitch | D peak, pitch | disclosed run % | "
              "sprocket 7.7 / 12.8 / 18.9 km/h | the thesis |", "|---|---|---|---|---|---|---|"]
    for label, reason, overlay, changes in MECHANISMS:
        log(f"  {label}")
        vehicles = {c: variant(c, overlay, folder) for c in TABLE_3_3}
        _, ratios = trend(vehicles, changes)
        errors = disclosed(vehicles["B"], changes)
        gaps = sprocket(vehicles["B"], changes)
        lines.append(f"| {label} | " + " | ".join(f"x{p:.2f}, x{q:.2f}"
                                                  for p, q in ratios.values())
                     + f" | {errors[0]:+.0f} / {errors[1]:+.0f} / {errors[2]:+.0f} | "
                     + " / ".join(f"{g:.0f} mm, {f:.1f} kN" for g, f in gaps)
                     + f" | {reason} |")
    lines.append("")

    log("the contact damping laws")
    lines += damping_laws(plain, folder)

    log("sweeps")
    sweeps = {"III": sweep(plain, "III"), "III before": sweep(plain, "III", BEFORE),
              "II": sweep(plain, "II")}
    figure_path = Path(args.write).with_suffix(".png")
    figure(sweeps, figure_path)
    lines += ["## Against speed, 10-35 km/h (the record: the crossing plus 1 s)", "",
              f"![seat peak, seat rms and pitch rms against speed]({figure_path.name})", "",
              "| course | config | MODEL | " + " | ".join(f"{v:g} km/h" for v in SWEEP_KMH)
              + " |", "|---|---|---|" + "---|" * len(SWEEP_KMH)]
    for model in sweeps:
        for (config, course), rows in sweeps[model].items():
            lines.append(f"| {course} | {config} | {model} | "
                         + " | ".join(f"{r[1]:.2f} g, {r[3]:.2f}" for r in rows) + " |")
    lines += ["", "(each cell: seat peak, pitch rms rad/s²; \"III before\": without the track's "
              "face depth, as at 6c37e63; dotted in the figure)", ""]

    log("sine")
    lines += ["## Pitch on the sine course (config B, 5 s)", "",
              "| km/h | MODEL III pitch rms rad/s² | MODEL II pitch rms rad/s² |", "|---|---|---|"]
    for speed in (5.4, 6.7):
        cells = [metrics(plain["B"], "sine", speed, 5.0, {}, model)[2]["pitch_rms_rad_s2"]
                 for model in ("III", "II")]
        lines.append(f"| {speed:g} | {cells[0]:.3f} | {cells[1]:.3f} |")
    lines += ["", READING, f"(scripts/speed_trends.py: {(time.perf_counter() - start) / 60:.1f} "
              "min on this machine)"]
    Path(args.write).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.write} and {figure_path}")


READING = """## Reading

- **The 6" trend is not reproduced at the calibration; no mechanism tried here brings it with
  the disclosed run within 5 %** (one pair brings the seat peak's part, below). Config B's
  seat peak rises 0.82 -> 1.05 g from 20.1 to 29.4 km/h (x1.28; the field: within 1.10), C
  x1.20, D x1.13, and the pitch rms x1.08-1.17 (the field: at most 1.05). The peak is the
  first road wheel's impact in every run (0.19 s, 0.14 s). The force path says what grows: at
  the peak, from 20.1 to 29.4 km/h, the shock absorbers' part +0.7 m/s^2, the torsional
  dampers' +0.6, the jounce stops' +0.6 (0 below 29 km/h), the torsion springs' +0.4, the road
  wheel contacts' +0.1. The dampers grow with the arm's rate (Fig 3.17's curve is extrapolated
  to 4.3 m/s at 29 km/h), and every change that caps them (a blow-off at 2 or 1 m/s, the
  torsional damping read as friction, weaker shocks) raises the peak further (x1.42-1.81, with
  the file's contact damping): at 29 km/h the wheel climbs the 0.152 m obstacle in about 0.05
  s, faster than the hull can rise, and the arm has 0.141 m (26 deg) of jounce travel from
  static, so what the dampers do not take the stops do. Softer or absent stops move it by
  under 4 %; C_rw is the other way (its damping smooths the ride, as secs 4.3 and 5.3 say).
  None is kept.
- **With the file's contact damping two together come closest, and are not kept either.** A
  blow-off at 2 m/s with the jounce stops 4x softer (or none) takes config B's ratio to
  x1.16-1.17 (0.76 -> 0.89 g): the dampers' growth with the impact's rate is what the field
  does not show, once the stops do not take up what the capped dampers leave. But the
  disclosed run's seat peak falls to -5.6 % (beyond the 5 %: the 14.3 km/h impact also strokes
  the shocks past 2 m/s), the pitch ratio stays x1.15-1.16, and neither change has more behind
  it than a reading: Fig 3.17 ends at 2 m/s and says nothing of a valve; Table 5.2 gives one
  stop rate and no material.
- **The contact damping law: the thesis's eq 2.29 is gentler at speed, and not kept as the
  default.** The file's radial springs damp C_rw (5 kN s/m) times the exact rate of the chord
  patch's deflection; eq 2.29 takes the terrain-imposed rate at the patch's mid-point. They
  agree on a straight patch. But where a road wheel on the ground first grazes the obstacle
  ahead, the chord's new front end runs along the rim at a rate without bound, and the file's
  law puts a damping spike of hundreds of kN into every obstacle crossing, in proportion to
  the speed (tests/test_contact_kernel.py); eq 2.29's mid-point still lies over the ground
  there. With eq 2.29 (the table above) MODEL III's ratios fall to B x1.23 / x1.08, C x1.16 /
  x1.12, D x1.10 / x1.02, and MODEL II comes to the thesis's MODEL II: its disclosed seat peak
  +10 % (the file's law +22 %; the thesis's own within about 7 %), its peak x1.19 from 20 to
  29 km/h (x1.66) and 1.06 g at 29.4 km/h (1.70 g). But MODEL III's disclosed seat peak falls
  to -12 % (the thesis's own MODEL III: -11.7 %, Table 5.4), and refitting SHOCK_INCLINED
  (x1.37) brings it back only by taking the pitch rms to -10 % and the peak ratio back to
  x1.25. The file keeps its law, since the disclosed run within 5 % is this model's
  calibration; eq 2.29's is `[contact] damping_law = "terrain-midpoint"` (or a MODEL's own
  `damping_law`: the M113A1 files' MODEL III-midpoint, a form of the bands). Its peaks are
  also better conditioned: at the ride tolerance (rtol 1e-3) the 6" seat peak at 29.4 km/h is
  within 0.06 % of an rtol 1e-6 run, against 0.8 % with the file's law (docs/performance.md).
  MODEL II stays above MODEL III at 29.4 km/h under both. On the NRMM curves (`ridsim nrmm
  m113a1-B --model III-midpoint --seeds 3`) the ride limits stay within the search's 0.2 km/h
  of the file's, but the 8" shock limit moves from 38.7 to 51.2 km/h, further from the field,
  which passes 2.5 g at 12.8 km/h: the file's law's spike is part of the 8" peaks too.
- **Eq 2.29 with the shock absorbers held beyond Fig 3.17's 2 m/s meets the seat peak's
  pattern, and not the rest.** Under the file's law a blow-off made the trend worse (x1.43:
  the first impact's damping spike then went into the stops); under eq 2.29, which has no
  spike, the same blow-off gives peak ratios of B x1.10, C x1.07 and D x1.05, the field's
  "within 10 %" on all three (the table above; config B 0.58 / 0.67 / 0.74 g at 14.3 / 20.1
  / 29.4 km/h). The pitch ratios stay x1.07 (B), x1.12 (C) and x1.01 (D), against at most
  1.05, and the disclosed run is eq 2.29's -12 / -3 / -5 %: the blow-off does not act at
  14.3 km/h. Refitting SHOCK_INCLINED to the disclosed run (x1.37: the valve's force scales
  with it) brings its seat peak to -3 % but its pitch rms to -10 %, and the ratios to B
  x1.12, C x1.09, D x1.05, pitch x1.12 / x1.14 / x1.03. So the pair is not kept as the
  default: no single estimate, refitted, holds the disclosed run's seat peak and pitch rms
  within 5 % together under eq 2.29 (more shock damping lowers the pitch; in scratch runs, not
  in the tables, C_rw raised 1.5x or 2.5x lowered all three: -12.6 / -4.5 / -6.9 % and
  -14.2 / -7.6 / -9.3 %). Where eq 2.29
  is short on the disclosed run is the thesis's own MODEL III's shortfall (-11.7 % on the
  seat peak, Table 5.4); what the default law's onset spike supplies there, the field's
  channel does not say.
- **MODEL II at 29 km/h** (1.70 g against MODEL III's 1.05 g; the thesis has III above II):
  MODEL II's own force path puts 0.76 g of its peak in its jounce stops (the A1 unit's 0.141 m
  of jounce, reached on the first impact), where MODEL III's arm swings back. Not changed
  here; MODEL I and II on the disclosed run are as issue 18 left them (validate).
- **Kept: the track's face depth at the sprocket (TRACK_FACE_DEPTH, 35 mm).** The sprocket's
  radius is its pitch circle, and the ground meets the track's outer face, the shoe below the
  pin line. With it the sprocket strikes the ground after the 8" at 12.8 km/h (3.5 kN) and
  18.9 km/h (11 kN) and not at 7.7 km/h, the field's pattern, and the disclosed run, Tables
  3.5 and 5.3 and every 6" run are unchanged to the digit (the sprocket never reaches the
  ground there, and nothing static moves). Any depth from about 28 to 64 mm gives the same
  pattern (25 mm misses 12.8 km/h by 2 mm; 45 mm strikes harder). It raises the 8" seat peak
  at 12.8 and 18.9 km/h (docs/sprocket_ground.md) but not to the field's level above 2.5 g.
- **The pitch rms's growth is the record window's.** Config B's pitch energy over the record
  is nearly the same at 14.3, 20.1 and 29.4 km/h (the table above): the model's pitch rms
  rises because Table 3.3's windows shorten (3.0 -> 2.5 -> 1.8 s; sqrt(2.5 / 1.8) = 1.18, the
  x1.17 it rises). For the field's pitch rms not to rise over the same windows, the field's
  pitch energy must fall by about 15 % from 20 to 29 km/h: the transient the hull receives
  shrinks with speed, which a damper force that stops growing with the impact's rate (a
  blow-off) would do, had the stops room for what the dampers then leave. Eq 2.29's contact
  damping does it: its pitch energy falls 16 % from 20.1 to 29.4 km/h (5.88 to 4.93, the
  second windows table), and its pitch ratios are x1.08 (B), x1.12 (C), x1.02 (D).
- **The seat interface is not it alone; with eq 2.29's damping it is the nearest pair yet.**
  The field channel is the driver-seat interface (sec 3.5: the B&K seat pad between driver and
  cushion), the model's the seat base. With the file's damping, a cushion and its occupant
  (f_n 4-10 Hz, damping ratios 0.2-0.5) leave the ratio 29.4 / 20.1 km/h at x1.23-1.47 (the
  first table above). With eq 2.29's (the second), a cushion of 4-5 Hz at damping ratio
  0.3-0.5, the range of a seated occupant on a foam cushion, gives x1.11-1.15 (config B; C
  x1.09-1.10, D x1.03-1.08 but x1.20 at 4 Hz and 0.3) and puts the disclosed
  seat peak within -7 to +6 % of the field, where neither change alone comes near. But the
  same cushion raises the disclosed seat rms by 11-21 %, beyond the 5 %. Not kept: it would
  also move every absorbed power, the ride limits and the synthetic courses calibrated on
  them (docs/calibration_courses.md). It is the lead this study leaves: a seat-interface
  model (the thesis's suspended seat, eq 2.4, with the occupant on the cushion) on eq 2.29's
  contact damping, calibrated afresh.
- **The track's moving mass is not it either.** The belt runs round the wheels at the
  vehicle's speed relative to the hull, so the load it puts on a wheel it wraps is (T - m v^2)
  times the wrap's geometry (an axially moving belt: m = 670 N/m / g = 68.3 kg/m; m v^2 is 1.1
  kN at 14.3 km/h and 4.6 kN at 29.4, against T0 = 10 kN). Tried in a branch (the track's
  forces of models 1-3 times that; not kept, so not in the table): B peak x1.27, pitch x1.20
  (C x1.22 / x1.20, D x1.15 / x1.12), and the disclosed run's pitch rms -7.6 % (beyond 5 %):
  the pitch ratio moves the wrong way.
- **A fore-aft degree of freedom is not it** (the thesis's sec 7.3 names it for the fore-aft
  accelerations and the power, not the vertical ride). Before the seat peak, which comes with
  the first road wheel's impact, the obstacle's drag takes a few per cent of the speed at most
  (the table above: the hull's and the arms' masses alone, an upper bound), and the most at the
  lowest speed. So the imposed speed overstates the impact's rate by no more than that, and a
  free hull would lower the 14-20 km/h peaks more than the 29 km/h one: it would steepen the
  trend the field does not show, not flatten it.
- **The upper strand resting on the road wheels is not it either** (the upper strand's tables
  above, and its row of the mechanisms). The thesis's Fig 4.5 measured the strand resting on
  wheels 3 and 4, the more so at the lower pre-tensions, which its model, and ours, leave out
  (sec 4.2.2.1). At rest track model 2's strand, at its sag S_T1 = 0.152 m (0.181 m in config
  C), passes 1-6 cm through wheels 2-5 (4-8 cm in C), as the field's profile says, and during
  the crossings each wheel's top rises 11-22 cm through that sagging curve. But the strand's
  tension then rises to 30 kN (the loop's lower run lengthens over the obstacle), and what a
  wheel must lift to carry the strand is the span from sprocket to idler: the taut path over
  the wheels' tops runs at most 1.7-6.3 mm longer than AB, mid-crossing (0.5-0.8 s), not at
  the first impact, and never as long as the strand's own length (9-14 mm short of it). With
  the strand resting on the wheels (`[track] rests_on_wheels`, built here: the strand runs
  over the wheels that rise above AB, and their lift takes up its length; a potential on track
  model 1, tests/test_track_models.py) the lift stays within 2-6 mm, the tension moves by at
  most 2 kN, the seat peak by 0.3 % at most, and the trend ratios by 0.01 at most (B x1.29 /
  x1.17). It does make the 8" sprocket strike harder (5.3 kN at 12.8 km/h, 15.2 kN at 18.9,
  against 3.5 and 11.0), which is the field's direction, but far from a 2.5 g seat peak. Not
  kept as the default: it moves the 6" pattern nowhere.
- **The pitch's growth follows the track's tension in the model; the field's does not** (the
  pre-tension table above). On config D's runs with only the pre-tension changed, the pitch
  ratio falls from x1.16 (7.5 kN) to x1.13 (10 kN) to x1.08 (12.5 kN) with the file's contact
  damping, and from x1.10 to x1.07 to x1.01 under eq 2.29 with the shocks held beyond 2 m/s;
  the field's pitch rms does not rise on B, C and D alike. A belt that acts tighter than the
  model's at the lower tensions would close that gap, and the thesis measured one: at the
  lower pre-tensions the strand sags less than its model says, resting on wheels 3 and 4
  (Fig 4.5, sec 4.2.2.1). `rests_on_wheels` above takes the wheels that rise above the span
  AB; the slack strand lying on wheels below AB is built too (`[track] strand_supports = [3,
  4]`, the mechanisms' table). Its free spans are shorter, so its tension rises faster with
  the loop's length: for parabolic spans at one horizontal tension the slack goes as the sum
  of the spans' lengths cubed, which supports at wheels 3 and 4 cut 6.1-fold, so the
  thesis's strand law serves with the weight scaled by 0.405, and the two wheels carry the
  weight between their spans' mid-points while the strand is slack (tests/
  test_track_models.py). The supports stay where they are at rest. On its own it keeps the
  disclosed run within 5 % (+2 / +3 / -4 %) and the frequencies (B and D to the digit, C's
  arm modes 1 % lower, nearer Table 5.3), and moves the ratios little (B x1.25 / x1.16). With
  eq 2.29 and the shocks held beyond 2 m/s it gives the nearest result of this study: B x1.09
  / x1.05 and D x1.06 / x1.00, the field's pattern on both, C x1.05 / x1.12 (the pitch still
  grows), and the disclosed run -4 / +3 / -5.2 % (the pitch rms 0.2 points beyond the 5 %).
  Config B's 29.4 km/h seat peak comes to 0.78 g (1.05 g as calibrated); the 8" sprocket
  still strikes at 12.8 and 18.9 km/h and not at 7.7, more softly (2.1 and 4.0 kN against
  3.5 and 11.0), so the NRMM shock curve's 3x at 8" would not close. Not made the
  default here: the disclosed pitch rms is outside its 5 %, C's pitch is not the field's, and
  the NRMM curves, the bands and the course calibrations would all move; it is the candidate
  the next change of the calibration should start from.
- **What is left to try** (not expressible as a parameter or an overlay, so not in the
  table): the track between the road wheels and the obstacle (the wheels roll on shoes laid
  over it, and at speed the belt bridges it: the contact models see the bare profile); the
  second ground impact (sec 4.3's peak S5) against the first, which needs the field traces to
  compare.

The candidate above as an overlay of config B (`ridsim simulate FILE --course half-round-6in
--speed 29.4 --t-end 1.8 --rtol 1e-4` gives its 0.776 g):

```toml
extends = "m113a1-B"                      # the bundled file
name = "m113a1-B-candidate"
[contact]
damping_law = "terrain-midpoint"          # eq 2.29
[units.arm-shock.shock.law.damper]        # Fig 3.17's curve, held beyond its 2 m/s
x = [-2.0, -0.4064, 0.0, 0.4064, 2.0]
y = [-7875.0, -4007.0, 0.0, 4007.0, 7875.0]
beyond = "clamp"
[track]
strand_supports = [3, 4]                  # Fig 4.5
```
"""

if __name__ == "__main__":
    main()
