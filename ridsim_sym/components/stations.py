"""Wheel stations: every RIDSIM suspension type (thesis Ch. 2, 4, 5 and Appendix II).

A station declares its coordinates, bodies and force elements; the kernel writes the equations.
All coordinates are measured from the zero-force configuration (every spring at free length),
whose geometry the vehicle layer computes from the static geometry (thesis sec 2.5).

Types (index i counts stations front to back; wheels are numbered by the vehicle):
  UnsprungStation        wheel rigidly on the hull (eqs II.4-II.8)
  VerticalStation        MODEL I independent unit, wheel moves vertically (eqs 2.1-2.10)
  PerpendicularStation   MODEL II independent unit along the hull's perpendicular (eqs 4.28-4.35)
  TrailingArmStation     MODEL III torsion bar / road arm with bump stops and an optional
                         inclined rectilinear unit (shock absorber or hydrogas) (Ch. 5)
  WalkingBeamStation     pivot on an independent unit, beam with a wheel at each end (II.29-II.48)
  BogieStation           beam pivoted on the hull, wheels on units perpendicular to it (II.49-II.65)

Unsprung masses of the Newtonian station models (MODEL I/II, walking beam, bogie) carry vertical
inertia only, as in the thesis's equations (their fore-aft motion is imposed by the hull); the
trailing arm is a full Lagrangian body (eq 5.11).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..core import Frame
from .forces import Table, bump_stop, smooth_friction
from .hull import Hull


@dataclass
class UnitLaw:
    """Force law of a suspension unit along a deflection (compression/jounce positive).

    force = k d + scale_s spring(d) + c d' + scale_d damper(d') + friction(d')
            + upper stop (d > upper_limit) + lower stop (d < lower_limit)
    Every number becomes a named parameter `<prefix>_<name>` (k, c, spring_scale, damper_scale,
    friction, friction_vs, upper_limit, lower_limit, upper_rate, lower_rate).
    """

    k: float = 0.0
    c: float = 0.0
    spring: Table | None = None
    damper: Table | None = None
    friction: float = 0.0
    friction_vs: float = 0.01
    upper_limit: float | None = None
    lower_limit: float | None = None
    upper_rate: float = 0.0
    lower_rate: float = 0.0

    def declare(self, model, prefix, deflection, unit="m", doc="", gain=1.0):
        """Declare the unit's force on `deflection`, times `gain` (a switch, see
        TrailingArmStation); returns the elastic force without the gain."""
        force_unit = "N" if unit == "m" else "N m"
        rate_unit, stiffness_unit = f"{unit}/s", f"{force_unit}/{unit}"
        k = model.parameter(f"{prefix}_k", self.k, stiffness_unit, 0.0, 1e10,
                            f"{doc}: linear rate")
        c = model.parameter(f"{prefix}_c", self.c, f"{force_unit} s/{unit}", 0.0, 1e9,
                            f"{doc}: linear damping")
        rate = model.velocity(deflection)
        elastic = k * deflection
        damping = c * rate
        if self.spring is not None:
            scale = model.parameter(f"{prefix}_spring_scale", 1.0, "-", 0.0, 100.0,
                                    f"{doc}: scale of spring table {self.spring.name}")
            elastic = elastic + scale * self.spring(deflection)
        if self.damper is not None:
            scale = model.parameter(f"{prefix}_damper_scale", 1.0, "-", 0.0, 100.0,
                                    f"{doc}: scale of damper table {self.damper.name}")
            damping = damping + scale * self.damper(rate)
        parts = {"spring": elastic, "damper": damping, "stops": ca.SX(0), "friction": ca.SX(0)}
        if self.friction:
            level = model.parameter(f"{prefix}_friction", self.friction, force_unit, 0.0, 1e8,
                                    f"{doc}: Coulomb friction level")
            smoothing = model.parameter(f"{prefix}_friction_vs", self.friction_vs, rate_unit,
                                        1e-6, 10.0, f"{doc}: friction smoothing rate")
            parts["friction"] = smooth_friction(rate, level, smoothing)
            damping = damping + parts["friction"]
        for side, limit_value, rate_value, sign, where in (
                ("upper", self.upper_limit, self.upper_rate, 1, "upper (jounce) stop engages beyond"),
                ("lower", self.lower_limit, self.lower_rate, -1, "lower (rebound) stop engages below")):
            if limit_value is None:
                continue
            limit = model.parameter(f"{prefix}_{side}_limit", limit_value, unit, -10, 10,
                                    f"{doc}: {where} this deflection")
            stop_rate = model.parameter(f"{prefix}_{side}_rate", rate_value, stiffness_unit,
                                        0.0, 1e11, f"{doc}: {side} stop rate")
            stop = sign * bump_stop(sign * deflection, sign * limit, stop_rate)
            elastic = elastic + stop
            parts["stops"] = parts["stops"] + stop
        linear_only = self.spring is None and self.upper_limit is None and self.lower_limit is None
        model.element(prefix, deflection, gain * elastic, gain * damping,
                      energy=gain * 0.5 * k * deflection ** 2 if linear_only else None,
                      parts={label: gain * part for label, part in parts.items()
                             if not _zero(part)})
        if not _zero(parts["stops"]):
            model.output(f"{prefix}_stop_force", gain * parts["stops"], force_unit,
                         f"{doc}: bump stops' force (jounce positive; 0 off the stops)")
        model.output(f"{prefix}_deflection", deflection, unit, f"{doc}: deflection")
        model.output(f"{prefix}_force", gain * (elastic + damping), force_unit,
                     f"{doc}: force (compression/jounce positive)")
        return elastic


@dataclass
class Wheel:
    """A wheel centre a station carries, for the contact models."""

    number: int
    center: ca.SX
    station: int


def perpendicular_slider(frame: Frame, a, height):
    """Point on the frame's perpendicular through abscissa a at global height `height`.

    Returns (point, s) with s its ordinate in the frame (eq 4.32): s = (Y - Y_o - a sin)/cos.
    """
    c, s_ = ca.cos(frame.angle), ca.sin(frame.angle)
    s = (height - frame.origin[1] - a * s_) / c
    point = ca.vertcat(frame.origin[0] + a * c - s * s_, height)
    return point, s


class _Station:
    def __init__(self, hull: Hull, index: int):
        self.hull, self.model, self.index = hull, hull.model, index
        self.wheels: list[Wheel] = []

    def _mass(self, name, value, doc):
        return self.model.parameter(name, value, "kg", 0.0, 1e5, doc)


class UnsprungStation(_Station):
    """Wheel centre rigidly at hull point (a, b) (eq II.8); the wheel itself is the suspension."""

    def __init__(self, hull, index, a, b, wheel_mass, wheel_number=None):
        super().__init__(hull, index)
        center = hull.point(a, b)
        self.model.body(f"wheel{index}", self._mass(f"m_w{index}", wheel_mass,
                                                    f"wheel mass, station {index}"),
                        0.0, Frame(center, hull.pitch.q))
        self.wheels.append(Wheel(wheel_number or index, center, index))


class VerticalStation(_Station):
    """MODEL I: wheel moves vertically at the hull station x = a (eqs 2.1-2.10).

    Deflection r = y_w - (vertical displacement of the attachment point (a, b)), whose small-angle
    form is eq 2.7 (y_w - y_h - a sin th); the exact form gives eq 2.2's moment arm
    a cos th - b sin th by virtual work. The wheel centre's fore-aft position is
    X_cg + a cos th - b_w sin th with b_w = Y_w - Y_cg (eq 2.6), so that a horizontal wheel force
    acts on the pitch with the lever b_w of eq 2.2 (eq 2.94 writes b_i there; the equation of
    motion decides).
    """

    def __init__(self, hull, index, a, b, wheel_y0, wheel_mass, law: UnitLaw, wheel_number=None):
        super().__init__(hull, index)
        m = self.model
        self.coordinate = m.coordinate(f"y_w{index}", "m", f"station {index}",
                                       f"road wheel {index} vertical displacement")
        attachment = hull.point(a, b)
        wheel_y = wheel_y0 + self.coordinate.q
        b_w = wheel_y - hull.frame.origin[1]                                          # eq 2.6
        center = ca.vertcat(hull.point(a, 0)[0] - b_w * ca.sin(hull.pitch.q), wheel_y)
        m.body(f"wheel{index}", self._mass(f"m_w{index}", wheel_mass, f"wheel assembly mass, "
                                           f"station {index}"), 0.0, Frame(center, 0),
               fore_aft_inertia=False)
        r = self.coordinate.q - (attachment[1] - hull.zero_force_height(b))
        law.declare(m, f"susp{index}", r, "m", f"suspension {index}")
        self.wheels.append(Wheel(wheel_number or index, center, index))


class PerpendicularStation(_Station):
    """MODEL II: wheel slides along the hull's perpendicular through x = a (eqs 4.32-4.34).

    Coordinate y_w: the wheel centre's vertical displacement; the unit's compression is the change
    of the wheel's ordinate in the hull frame, r = b_w - b_w0 with b_w from eq 4.32.
    """

    def __init__(self, hull, index, a, wheel_b0, wheel_mass, law: UnitLaw, wheel_number=None):
        super().__init__(hull, index)
        m = self.model
        self.coordinate = m.coordinate(f"y_w{index}", "m", f"station {index}",
                                       f"road wheel {index} vertical displacement")
        wheel_y0 = hull.y_cg0 + wheel_b0
        center, b_w = perpendicular_slider(hull.frame, a, wheel_y0 + self.coordinate.q)
        m.body(f"wheel{index}", self._mass(f"m_w{index}", wheel_mass, f"wheel assembly mass, "
                                           f"station {index}"), 0.0, Frame(center, 0),
               fore_aft_inertia=False)
        law.declare(m, f"susp{index}", b_w - wheel_b0, "m", f"suspension {index}")
        self.wheels.append(Wheel(wheel_number or index, center, index))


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


class TrailingArmStation(_Station):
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
        setup = _switch(m, "hydrogas_setup", "1: torsion bars carry the vehicle, hydrogas units "
                        "off (their static sizing); 0: the hydrogas units alone") if hydrogas else 1.0
        bar_moment = (torsion.declare(m, f"torsion{i}", jounce, "rad", f"torsion bar {i}", setup)
                      if torsion is not None else None)
        if unit is not None:
            B = hull.point(unit.a_s, unit.b_s)
            D = self.pivot - unit.S_a * ca.vertcat(ca.cos(absolute + unit.xi),
                                                    ca.sin(absolute + unit.xi))       # eq 5.28
            prefix = f"{unit.kind}{i}"
            length, compression, _ = _rectilinear_unit(m, prefix, B, D, unit.law,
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


@dataclass
class OutboardShock:
    """Damper from hull point (a, b) to a point at distance `l` along a beam (or a wheel centre)."""

    a: float
    b: float
    l: float
    law: UnitLaw


class WalkingBeamStation(_Station):
    """Walking beam (eqs II.29-II.44): pivot C on an independent unit perpendicular to the hull,
    beam of absolute angle theta_b with wheels at l_front > 0 and l_rear < 0 along it.

    Pivot mass m_b (both wheel sets, vertical inertia) and beam inertia I_b about C; the beam
    torque (eq II.34) acts on the beam angle relative to the hull, zero at the horizontal
    (zero-force reference: beam horizontal, eq II.44).
    """

    def __init__(self, hull, index, a, pivot_b0, mass, inertia, l_front, l_rear,
                 pivot_law: UnitLaw, beam_law: UnitLaw | None, shocks=(), wheel_numbers=None):
        super().__init__(hull, index)
        m = self.model
        i = index
        self.pivot_coordinate = m.coordinate(f"y_c{i}", "m", f"station {i}",
                                             f"walking beam {i} pivot vertical displacement")
        self.beam_coordinate = m.coordinate(f"theta_b{i}", "rad", f"station {i}",
                                            f"walking beam {i} angle (absolute)")
        pivot, s = perpendicular_slider(hull.frame, a, hull.y_cg0 + pivot_b0
                                        + self.pivot_coordinate.q)
        beam = Frame(pivot, self.beam_coordinate.q)
        m.body(f"beam{i}", self._mass(f"m_b{i}", mass, f"walking beam {i} mass (wheels incl.)"),
               m.parameter(f"I_b{i}", inertia, "kg m^2", 0.0, 1e5,
                           f"walking beam {i} inertia about its pivot"), beam,
               fore_aft_inertia=False)
        pivot_law.declare(m, f"susp{i}", s - pivot_b0, "m", f"walking beam {i} pivot unit")
        if beam_law is not None:
            beam_law.declare(m, f"beam{i}", self.beam_coordinate.q - hull.pitch.q, "rad",
                             f"walking beam {i} rotation")
        for n, shock in enumerate(shocks, start=1):
            _rectilinear_unit(m, f"shock{i}_{n}", hull.point(shock.a, shock.b),
                              beam.point(shock.l, 0), shock.law,
                              f"walking beam {i} outboard shock {n}")
        numbers = wheel_numbers or (i, i + 1)
        for number, l in zip(numbers, (l_front, l_rear)):
            self.wheels.append(Wheel(number, beam.point(l, 0), i))


class BogieStation(_Station):
    """Bogie (eqs II.49-II.60): beam pivoted on the hull at (a, b), absolute angle theta_b and
    inertia I_b about the pivot; each wheel slides on a unit perpendicular to the beam at
    l_front > 0 / l_rear < 0 (coordinates: vertical wheel displacements, vertical inertia only)."""

    def __init__(self, hull, index, a, b, inertia, l_front, l_rear, wheel_b0, wheel_masses,
                 wheel_laws, beam_law: UnitLaw | None, shocks=(), wheel_numbers=None):
        super().__init__(hull, index)
        m = self.model
        i = index
        self.beam_coordinate = m.coordinate(f"theta_b{i}", "rad", f"station {i}",
                                            f"bogie {i} beam angle (absolute)")
        pivot = hull.point(a, b)
        beam = Frame(pivot, self.beam_coordinate.q)
        m.body(f"bogie{i}", 0.0, m.parameter(f"I_b{i}", inertia, "kg m^2", 0.0, 1e5,
                                              f"bogie {i} beam inertia about its pivot"), beam)
        if beam_law is not None:
            beam_law.declare(m, f"beam{i}", self.beam_coordinate.q - hull.pitch.q, "rad",
                             f"bogie {i} beam rotation")
        numbers = wheel_numbers or (i, i + 1)
        zero_force_pivot_y = hull.zero_force_height(b)
        centers = []
        for number, l, mass, law in zip(numbers, (l_front, l_rear), wheel_masses, wheel_laws):
            y = m.coordinate(f"y_w{number}", "m", f"station {i}",
                             f"bogie {i} wheel {number} vertical displacement")
            center, s = perpendicular_slider(beam, l, zero_force_pivot_y + wheel_b0 + y.q)
            m.body(f"wheel{number}", self._mass(f"m_w{number}", mass, f"bogie wheel {number} mass"),
                   0.0, Frame(center, 0), fore_aft_inertia=False)
            law.declare(m, f"susp{number}", s - wheel_b0, "m", f"bogie {i} wheel {number} unit")
            centers.append(center)
            self.wheels.append(Wheel(number, center, i))
        for n, (shock, center) in enumerate(zip(shocks, centers), start=1):
            _rectilinear_unit(m, f"shock{i}_{n}", hull.point(shock.a, shock.b), center,
                              shock.law, f"bogie {i} outboard shock {n}")


def _zero(expr) -> bool:
    """A part that is structurally nothing (a rate or level never declared, k = 0 stays)."""
    expr = ca.SX(expr)
    return expr.is_constant() and float(expr) == 0.0


def _switch(model, name, doc):
    """A 0/1 parameter shared by every component that declares it."""
    if name in model.parameters:
        return model.parameters[name].symbol
    return model.parameter(name, 0.0, "-", 0.0, 1.0, doc)


def _rectilinear_unit(model, prefix, point_a, point_b, law, doc, gain=1.0):
    """A unit (shock absorber, hydrogas, outboard damper) between two points, its law acting on
    the shortening from its free length (the zero-force configuration, q = 0, t = 0).
    Returns (length, shortening, the law's elastic force without the gain)."""
    length = ca.norm_2(point_a - point_b)
    free = ca.substitute(ca.substitute(length, model.q, ca.DM.zeros(model.q.shape)),
                         model.time, 0)
    elastic = law.declare(model, prefix, free - length, "m", doc, gain)
    return length, free - length, elastic
