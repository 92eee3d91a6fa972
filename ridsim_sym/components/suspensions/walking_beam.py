"""Walking beam: a pivot on an independent unit perpendicular to the hull, a beam with a wheel at
each end (thesis Appendix II, eqs II.29-II.48)."""
from __future__ import annotations

from ...core import Frame
from ..unit_law import LAW, UnitLaw, rectilinear_unit, unit_law
from ...schema import Schema
from .beam import BEAM, BeamStation
from .station import Wheel, perpendicular_slider, register


@register
class WalkingBeamStation(BeamStation):
    """Walking beam (eqs II.29-II.44): pivot C on an independent unit perpendicular to the hull,
    beam of absolute angle theta_b with wheels at l_front > 0 and l_rear < 0 along it.

    Pivot mass m_b (both wheel sets, vertical inertia) and beam inertia I_b about C; the beam
    torque (eq II.34) acts on the beam angle relative to the hull, zero at the horizontal
    (zero-force reference: beam horizontal, eq II.44).
    """

    kind = "walking-beam"
    schema = BEAM | Schema({"law": ("table", LAW, True, "pivot unit (perpendicular to hull)")})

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
            rectilinear_unit(m, f"shock{i}_{n}", hull.point(shock.a, shock.b),
                              beam.point(shock.l, 0), shock.law,
                              f"walking beam {i} outboard shock {n}")
        numbers = wheel_numbers or (i, i + 1)
        for number, l in zip(numbers, (l_front, l_rear)):
            self.wheels.append(Wheel(number, beam.point(l, 0), i))

    @classmethod
    def from_spec(cls, hull, spec, build):
        numbers, shocks, beam_law = cls.beam_parts(spec, build)
        station = cls(hull, build.index, spec["a"], build.radius - build.y_cg0,
                      spec["wheel_mass"], spec["beam_inertia"], spec["l_front"], spec["l_rear"],
                      unit_law(spec["law"]), beam_law, shocks, numbers)
        build.guess[f"y_c{build.index}"] = -build.contact_sink(spec)
        return station
