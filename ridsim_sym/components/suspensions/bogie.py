"""Bogie: a beam pivoted on the hull, each wheel on a unit perpendicular to it (thesis Appendix II,
eqs II.49-II.65)."""
from __future__ import annotations

from ...core import Frame
from ...schema import ANY, LENGTH, NUM, Schema
from ..unit_law import LAW, UnitLaw, rectilinear_unit, unit_law
from .beam import BEAM, BeamStation
from .station import Wheel, perpendicular_slider, register


@register
class BogieStation(BeamStation):
    """Bogie (eqs II.49-II.60): beam pivoted on the hull at (a, b), absolute angle theta_b and
    inertia I_b about the pivot; each wheel slides on a unit perpendicular to the beam at
    l_front > 0 / l_rear < 0 (coordinates: vertical wheel displacements, vertical inertia only)."""

    kind = "bogie"
    schema = BEAM | Schema({"b": (NUM, ANY, True, "pivot on the hull, m"),
                            "law": ("table", LAW, True, "each wheel's unit (perpendicular to "
                                                        "beam)")}, ranges={"b": LENGTH})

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
            rectilinear_unit(m, f"shock{i}_{n}", hull.point(shock.a, shock.b), center,
                              shock.law, f"bogie {i} outboard shock {n}")

    @classmethod
    def from_spec(cls, hull, spec, build):
        numbers, shocks, beam_law = cls.beam_parts(spec, build)
        half = spec["wheel_mass"] / 2
        station = cls(hull, build.index, spec["a"], spec["b"], spec["beam_inertia"],
                      spec["l_front"], spec["l_rear"], build.radius - build.y_cg0 - spec["b"],
                      (half, half), (unit_law(spec["law"]), unit_law(spec["law"])), beam_law,
                      shocks, numbers)
        for n in numbers:
            build.guess[f"y_w{n}"] = -build.contact_sink(spec) / 2
        return station
