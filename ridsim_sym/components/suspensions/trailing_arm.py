"""MODEL III road arm on a torsion bar, with bump stops and an optional inclined rectilinear unit:
a shock absorber, or a hydrogas unit in place of the torsion bar (thesis Ch. 5, sec 5.5)."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...core import Frame
from ...schema import ANY, LENGTH, NONNEG, NUM, POS, Schema
from ..hydrogas import HydrogasLaw
from ..unit_law import LAW, UnitLaw, rectilinear_unit, switch, table, unit_law
from .station import Station, Wheel, register

SHOCK = Schema({
    "a_s": (NUM, ANY, True, "hull point, forward of the c.g., m"),
    "b_s": (NUM, ANY, True, "hull point, above the c.g., m"),
    "S_a": (NUM, POS, True, "arm overhang length, m"),
    "xi_deg": (NUM, ANY, True, "overhang angle beyond the arm, deg"),
    "law": ("table", LAW, True, "shock absorber law"),
}, ranges={"a_s": LENGTH, "b_s": LENGTH, "S_a": (0.01, 5.0), "xi_deg": (-360.0, 360.0)},
   title="shock = {...} (trailing arm)", name="shock")
HYDROGAS_LAW = Schema({   # components.hydrogas.HydrogasLaw; its static point is sized by the solver
    "damper": ("custom", LAW.keys["damper"][1], False,
               "force-velocity table over the unit's compression rate"),
    "rate_ratio": (NUM, POS, False, "static rate / rate of the replaced torsion bar"),
    "n": (NUM, POS, False, "polytropic exponent, 1.0 (isothermal) to 1.4"),
    "jounce_stroke": (NUM, POS, False, "compression from static to the jounce stop, m"),
    "rebound_limit": (NUM, ANY, False, "compression where the rebound stop engages, m"),
    "stop_rate": (NUM, NONNEG, False, "stop rate, N/m"),
    "source": ("str", None, False, "where the numbers come from"),
}, ranges={"rate_ratio": (0.01, 100.0), "jounce_stroke": (1e-3, 2.0),
           "rebound_limit": (-2.0, 2.0), "stop_rate": (0.0, 1e11)},
   title="a hydrogas unit's law", name="hydrogas_law")


def _check_hydrogas(check, where, unit):
    n = unit["law"].get("n", 1.0)
    if not 1.0 <= n <= 1.4:
        check.fail(f"{where}.law.n", f"must lie in 1.0 .. 1.4 (isothermal .. adiabatic), "
                                     f"got {n!r}")


HYDROGAS = Schema(SHOCK.keys | {"law": ("table", HYDROGAS_LAW, True, "hydrogas unit law")},
                  SHOCK.ranges, check=_check_hydrogas, title="hydrogas = {...} (trailing arm)",
                  name="hydrogas")


@dataclass
class InclinedUnit:
    """A rectilinear unit (shock absorber, hydrogas) from hull point (a_s, b_s) to the road arm's
    overhang point at length S_a and angle xi beyond the arm (eqs 5.24-5.31). Its law acts on
    the unit's compression (shortening), so a damper opposes both directions and a gas spring
    pushes the points apart."""

    a_s: float
    b_s: float
    S_a: float
    xi: float
    law: UnitLaw
    kind: str = "shock"          # "shock" or "hydrogas": names the parameters


@register
class TrailingArmStation(Station):
    """MODEL III road arm on a torsion bar (Ch. 5).

    The arm angle relative to the hull is theta_w0 + theta_w{i}: the coordinate is the rotation
    from the zero-force angle theta_w0 (so q = 0 is the zero-force configuration, as for every
    station). Wheel centre at the torsion bar centre T + R_a (-cos(th + angle), -sin(th + angle))
    (eq 5.7): the arm trails, a positive angle puts the wheel below the bar, jounce decreases it.
    Arm + wheel: mass m_w with its c.g. on the arm at l_c from the torsion bar (the wheel centre,
    l_c = R_a, unless given) and inertia I_w about it (eqs 5.11, 5.15-5.17).

    Torsion bar (eq 5.32) on the jounce rotation d = -theta_w{i}; its UnitLaw's stop limits are
    jounce rotations from the zero-force angle. Table 5.2's "radial clearances" (θ^U = 26°,
    θ^L = 0°) do not say where they count from. Both from the zero-force angle give 0.13 m of
    wheel travel on the M113A1 (a 26° swing moves the wheel at most 2 R_a sin 13° = 0.143 m);
    the bundled vehicle files read the jounce stop as 26° from the static angle (the layout
    places it there from the static solution) and the rebound stop at the zero-force angle,
    which gives the 0.216 m total travel the Fig 3.15 text quotes (0.141 m up from static,
    0.079 m down to zero force). Either way the upper stop is the softer one seen at the wheel
    (its lever R_a cos is longer near the horizontal), as the Fig 3.15 text says.
    """

    kind = "trailing-arm"
    schema = Schema({
        "a_t": (NUM, ANY, True, "torsion bar centre, m"),
        "b_t": (NUM, ANY, True, "torsion bar centre, m"),
        "arm_length": (NUM, POS, True, "road arm R_a, m"),
        "arm_inertia": (NUM, NONNEG, True, "arm + wheel inertia, kg m^2"),
        "cg_distance": (NUM, POS, False, "arm + wheel c.g. from the torsion bar "
                                         "(default: the wheel centre), m"),
        "torsion": ("table", LAW, True, "torsion bar law (rad)"),
        "shock": ("table", SHOCK, False, "inclined shock absorber"),
        "hydrogas": ("table", HYDROGAS, False, "inclined hydrogas unit in place of "
                     "the torsion bar and shock absorber (sec 5.5)")},
        ranges={"a_t": LENGTH, "b_t": LENGTH, "arm_length": (0.02, 5.0),
                "arm_inertia": (0.0, 1e5), "cg_distance": (0.0, 5.0)})

    def __init__(self, hull, index, a_t, b_t, arm_length, arm_angle0, mass, inertia,
                 torsion: UnitLaw | None, unit: InclinedUnit | None = None, wheel_number=None,
                 cg_distance=None):
        super().__init__(hull, index)
        m = self.model
        i = index
        self.R_a = m.parameter(f"R_a{i}", arm_length, "m", 0.01, 5.0, f"road arm length, station {i}")
        self.coordinate = m.coordinate(f"theta_w{i}", "rad", f"station {i}",
                                       f"road arm {i} rotation from its zero-force angle")
        self.pivot = hull.point(a_t, b_t)
        absolute = hull.pitch.q + arm_angle0 + self.coordinate.q
        center = self.pivot - self.R_a * ca.vertcat(ca.cos(absolute), ca.sin(absolute))
        l_c = m.parameter(f"l_c{i}", arm_length if cg_distance is None else cg_distance, "m",
                          0.0, 5.0, f"road arm + wheel c.g. from the torsion bar, station {i}")
        m.body(f"arm{i}", self._mass(f"m_w{i}", mass, f"road arm + wheel mass, station {i}"),
               m.parameter(f"I_w{i}", inertia, "kg m^2", 0.0, 1e4,
                           f"road arm + wheel inertia about its c.g., station {i}"),
               Frame(self.pivot - l_c * ca.vertcat(ca.cos(absolute), ca.sin(absolute)), absolute))
        jounce = -self.coordinate.q
        # A hydrogas unit replaces the torsion bar (sec 5.5). Given a bar, the bar stays declared,
        # acting only while the switch hydrogas_setup is 1: the static solution settles on the
        # bars, reads the unit's sizing outputs there (eqs 5.52-5.53), then switches them off.
        # Without one, the unit comes sized.
        hydrogas = unit is not None and unit.kind == "hydrogas" and torsion is not None
        setup = switch(m, "hydrogas_setup", "1: torsion bars carry the vehicle, hydrogas units "
                        "off (their static sizing); 0: the hydrogas units alone") if hydrogas else 1.0
        bar_moment = (torsion.declare(m, f"torsion{i}", jounce, "rad", f"torsion bar {i}", setup)
                      if torsion is not None else None)
        if unit is not None:
            B = hull.point(unit.a_s, unit.b_s)
            D = self.pivot - unit.S_a * ca.vertcat(ca.cos(absolute + unit.xi),
                                                    ca.sin(absolute + unit.xi))       # eq 5.28
            prefix = f"{unit.kind}{i}"
            length, compression, _ = rectilinear_unit(m, prefix, B, D, unit.law,
                                                       f"{unit.kind} unit {i}",
                                                       1 - setup if hydrogas else 1.0)
            m.output(f"{prefix}_length", length, "m", f"{unit.kind} unit {i} length")
            if hydrogas:
                lever = -ca.jacobian(compression, self.coordinate.q)      # d_l of eq 5.51
                m.output(f"{prefix}_sizing_force", bar_moment / lever, "N",
                         f"hydrogas unit {i}: torsion bar moment / unit lever (eq 5.52)")
                m.output(f"{prefix}_sizing_rate",
                         -ca.jacobian(bar_moment, self.coordinate.q) / lever ** 2, "N/m",
                         f"hydrogas unit {i}: torsion bar rate seen at the unit")
        m.output(f"arm{i}_acc", m.acceleration(self.coordinate.q), "rad/s^2",
                 f"road arm {i} angular acceleration")
        self.wheels.append(Wheel(wheel_number or i, center, i))

    @classmethod
    def from_spec(cls, hull, spec, build):
        """The zero-force angle puts the wheel on the ground (eq 5.7 solved for it)."""
        i = build.index
        arm_angle0 = ca.asin((build.y_cg0 + spec["b_t"] - build.radius) / spec["arm_length"])
        unit = None
        if "shock" in spec:
            shock = spec["shock"]
            unit = InclinedUnit(shock["a_s"], shock["b_s"], shock["S_a"],
                                np.radians(shock["xi_deg"]), unit_law(shock["law"]))
        if "hydrogas" in spec:
            unit = _hydrogas_unit(spec["hydrogas"], i, build.references)
        station = cls(hull, i, spec["a_t"], spec["b_t"], spec["arm_length"], arm_angle0,
                      spec["wheel_mass"], spec["arm_inertia"],
                      unit_law(spec["torsion"], f"torsion{i}", build.references), unit,
                      build.first_wheel, spec.get("cg_distance"))
        k_T = spec["torsion"].get("k", 0.0)
        if k_T > 0:
            build.guess[f"theta_w{i}"] = -build.sprung * spec["arm_length"] * 0.9 / k_T
        return station

    @classmethod
    def check_spec(cls, check, where, spec, hull, radius):
        """One inclined unit; the road arm reaches the ground: the torsion bar centre, at the
        static c.g. height plus b_t, lies within R_a of the wheel centre's flat-ground height."""
        if "shock" in spec and "hydrogas" in spec:
            check.fail(where, "has both a shock and a hydrogas unit: the hydrogas unit replaces "
                              "the shock absorber (sec 5.5)")
        pivot_height = hull["cg_height"] + spec["b_t"]
        if abs(pivot_height - radius) >= spec["arm_length"]:
            check.fail(where, f"the road arm (R_a = {spec['arm_length']:g} m) cannot put a wheel "
                              f"of radius {radius:g} m on the ground from a torsion bar "
                              f"{pivot_height:.3f} m high")

    @classmethod
    def station_x(cls, spec):
        return spec["a_t"]

    @classmethod
    def linear_spring(cls, spec):
        if "spring" in spec["torsion"] or "hydrogas" in spec:
            return None
        return spec["torsion"].get("k", 0.0), "N m/rad"

    @classmethod
    def static_deflection(cls, spec, load):
        rate = spec["torsion"].get("k", 0.0) / spec["arm_length"] ** 2
        return load / rate if rate > 0 else 0.05


def _hydrogas_unit(spec, i, references) -> InclinedUnit:
    """Hydrogas unit on the shock absorber's mounting points (sec 5.5), sized by the static
    solution from the torsion bar it replaces: static force (eq 5.52), static compression
    (eq 5.53) and the bar's rate seen at the unit."""
    law = dict(spec["law"])
    law.pop("source", None)
    if "damper" in law:
        law["damper"] = table("damper", law["damper"])
    for parameter, output in (("static_force", "sizing_force"),
                              ("static_compression", "deflection"),
                              ("equivalent_rate", "sizing_rate")):
        references.append((f"hydrogas{i}_{parameter}", f"hydrogas{i}_{output}",
                           "hydrogas_setup", 0.0))
    return InclinedUnit(spec["a_s"], spec["b_s"], spec["S_a"], np.radians(spec["xi_deg"]),
                        HydrogasLaw(**law), kind="hydrogas")
