"""M113A1 armoured personnel carrier (thesis Ch. 3, Tables 3.4, 5.1, 5.2; data_and_targets.md §2).

This first layout is the simplified MODEL I used to prove the pipeline end to end: hull bounce
and pitch, five vertical independent stations with linear springs and dampers, road wheels with
any of the six contact models (point contact by default), driver's seat rigid on the hull
(option (b), eq 2.5), and optionally a track (models 1-4, Diehl 213G data of sec 3.2 at the
nominal 10 kN) with sprocket and idler meeting the terrain through it.
The full MODEL I/II/III layouts (look-up-table springs, bump stops, trailing arms, track) replace
it as later components land; the name and CLI stay.
"""
from __future__ import annotations

from ..components import Hull, RigidSeat, UnitLaw, VerticalStation, wheel_contact
from ..components.track import TRACK_MODELS, Track, TrackData, touches_terrain
from ..components.wheels import IDLER, ROAD_WHEEL, SPROCKET
from ..core import Model
from ..errors import InputError
from .registry import Vehicle

G = 9.81
CONFIGS = ("B",)

# Unladen geometry and masses (Table 3.4 / data_and_targets.md §2), per side, SI.
UNLADEN = {
    "m_h": 3660.0, "m_w": 113.5, "R_w": 0.3048, "h_cg": 0.928,
    "a": [1.327, 0.654, 0.004, -0.679, -1.347],
    "b_s": -0.311, "a_0": 0.998, "b_0": 0.211, "a_F": 2.337, "a_R": -2.527, "b_T": 0.803, "b_B": -0.311,
    "sprocket": (1.981, -0.406, 0.2438), "idler": (-2.005, -0.531, 0.2222),   # a, b, R
}
# Point-contact road wheel/track rate (Table 4.3), for the zero-force estimate only.
K_POINT = 612_913.0
# Torsion bar and arm (Tables 5.1-5.2), used to derive the equivalent vertical rates below.
K_T, R_A, C_T = 9_884.0, 0.317, 150.0

ESTIMATES = [
    {"name": "I_h", "value": 6600.0, "unit": "kg m^2",
     "source": "Table 3.4 OCR '6ass' read as 6 4xx-6 8xx; midpoint taken",
     "calibrated_against": "none yet (issue 'Vehicle library' calibrates against Table 3.5/5.3)"},
    {"name": "k_s", "value": K_T / R_A ** 2, "unit": "N/m",
     "source": "equivalent vertical rate of the torsion bar, K_T / R_a^2 with the arm horizontal "
               "(K_T = 9 884 N m/rad, R_a = 0.317 m); stands in for the Fig 3.15 curve",
     "calibrated_against": "none yet"},
    {"name": "c_friction", "value": C_T / R_A ** 2, "unit": "N s/m",
     "source": "torsional friction damping 150 N m s/rad (sec 5.3) over R_a^2, as a linear "
               "viscous equivalent of the Fig 3.16 friction damper, all stations",
     "calibrated_against": "none yet"},
    {"name": "c_shock", "value": 6000.0, "unit": "N s/m",
     "source": "linear vertical equivalent of the Fig 3.17 shock absorber at stations 1 and 5; "
               "the curve is a figure only, the value is a placeholder estimate",
     "calibrated_against": "none yet (to be fitted with the full MODEL I)"},
]


def build(config: str, course, model="I", wheel="point", track="none") -> Vehicle:
    if model != "I":
        raise InputError(f"m113a1-{config}: MODEL {model} is not built yet (only the simplified "
                         f"MODEL I layout exists so far)")
    if track not in TRACK_MODELS:
        raise InputError(f"unknown track model {track!r}: use one of {', '.join(TRACK_MODELS)}")
    d = UNLADEN
    estimate = {e["name"]: e["value"] for e in ESTIMATES}
    n = len(d["a"])

    # Zero-force configuration (sec 2.5): every spring at free length, wheels just touching flat
    # ground. The c.g. sits above its static height by the static deflections under equal loads;
    # Newton then finds the exact static equilibrium from there.
    sprung_load = d["m_h"] * G / n
    wheel_load = sprung_load + d["m_w"] * G
    y_cg0 = d["h_cg"] + sprung_load / estimate["k_s"] + wheel_load / K_POINT   # an estimate:
    # Newton removes its error, whatever the wheel model

    m = Model(f"m113a1-{config}-I")
    hull = Hull(m, d["m_h"], estimate["I_h"], y_cg0=y_cg0, x_cg0=-d["a_F"])
    RigidSeat(hull, d["a_0"], d["b_0"])
    road_wheels = []
    for i, a in enumerate(d["a"], start=1):
        damping = estimate["c_friction"] + (estimate["c_shock"] if i in (1, n) else 0.0)
        law = UnitLaw(k=estimate["k_s"], c=damping)
        station = VerticalStation(hull, i, a, d["b_s"], d["R_w"], d["m_w"], law)
        wheel_contact(m, f"wheel{i}", wheel, station.wheels[0].center, d["R_w"], course)
        road_wheels.append((station.wheels[0].center, m.parameters[f"R_wheel{i}"].symbol))
    references = []
    if track != "none":
        # The hull wheels meet the terrain through the track (sec 2.3.1, Table 4.3 constants);
        # without a track there is no pad to carry them, and the layout leaves them out.
        hull_wheels = []
        for name, constants in (("sprocket", SPROCKET), ("idler", IDLER)):
            a, b, radius = d[name]
            center = hull.point(a, b)
            if touches_terrain(a, d["a"]):
                wheel_contact(m, name, wheel, center, radius, course, constants=constants)
            else:
                m.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
            hull_wheels.append((center, m.parameters[f"R_{name}"].symbol))
        fitted = Track(m, track, hull_wheels[0], hull_wheels[1], road_wheels, course, TrackData())
        if track != "4":
            references.append(("L0_track", "track_loop_length", "track_setup"))
    spec = {
        "vehicle": f"m113a1-{config}", "model": model, "wheel": wheel, "track": track,
        "description": "M113A1 APC, unladen, simplified MODEL I (pipeline proof)",
        "geometry": d, "zero_force": {"Y_cg0_m": y_cg0, "Y_w0_m": d["R_w"]},
        "wheel_constants": {"model": wheel, "K": ROAD_WHEEL[wheel][0],
                            "C_N_s_m": ROAD_WHEEL[wheel][1], "source": "Table 4.3"},
        "estimates": ESTIMATES,
        "track": fitted.spec() if track != "none" else None,
    }
    guess = {"y_h": -(sprung_load / estimate["k_s"] + wheel_load / K_POINT)}
    guess.update({f"y_w{i}": -wheel_load / K_POINT for i in range(1, n + 1)})
    return Vehicle(f"m113a1-{config}", m, spec, ESTIMATES, guess, references)
