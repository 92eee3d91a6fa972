"""Unsprung station: the wheel rigidly on the hull (thesis Appendix II, eqs II.4-II.8); the wheel
itself (its contact model) is the suspension."""
from __future__ import annotations

from ...core import Frame
from ...schema import ANY, LENGTH, NUM, Schema
from .station import Station, Wheel, register


@register
class UnsprungStation(Station):
    """Wheel centre rigidly at hull point (a, b) (eq II.8)."""

    kind = "unsprung"
    schema = Schema({"a": (NUM, ANY, True, "wheel centre, m"), "b": (NUM, ANY, True, "m")},
                    ranges={"a": LENGTH, "b": LENGTH})

    def __init__(self, hull, index, a, b, wheel_mass, wheel_number=None):
        super().__init__(hull, index)
        center = hull.point(a, b)
        self.model.body(f"wheel{index}", self._mass(f"m_w{index}", wheel_mass,
                                                    f"wheel mass, station {index}"),
                        0.0, Frame(center, hull.pitch.q))
        self.wheels.append(Wheel(wheel_number or index, center, index))

    @classmethod
    def from_spec(cls, hull, spec, build):
        return cls(hull, build.index, spec["a"], spec["b"], spec["wheel_mass"], build.first_wheel)

    @classmethod
    def linear_spring(cls, spec):
        return None

    @classmethod
    def static_deflection(cls, spec, load):
        return 0.0
