"""MODEL II independent unit: the wheel slides along the hull's perpendicular (thesis Ch. 4,
eqs 4.28-4.35)."""
from __future__ import annotations

from ...core import Frame
from ...schema import ANY, LENGTH, NUM, Schema
from ..unit_law import LAW, UnitLaw, unit_law
from .station import Station, Wheel, perpendicular_slider, register


@register
class PerpendicularStation(Station):
    """MODEL II: wheel slides along the hull's perpendicular through x = a (eqs 4.32-4.34).

    Coordinate y_w: the wheel centre's vertical displacement; the unit's compression is the change
    of the wheel's ordinate in the hull frame, r = b_w - b_w0 with b_w from eq 4.32.
    """

    kind = "perpendicular"
    schema = Schema({"a": (NUM, ANY, True, "station, m"),
                     "law": ("table", LAW, True, "suspension unit")}, ranges={"a": LENGTH})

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
        law.declare(m, f"susp{index}", b_w - wheel_b0, "m", f"suspension {index}",
                    ends=(hull.point(a, wheel_b0), center))
        self.wheels.append(Wheel(wheel_number or index, center, index))

    @classmethod
    def from_spec(cls, hull, spec, build):
        i = build.index
        station = cls(hull, i, spec["a"], build.radius - build.y_cg0, spec["wheel_mass"],
                      unit_law(spec["law"], f"susp{i}", build.references), build.first_wheel)
        build.guess[f"y_w{i}"] = -build.contact_sink(spec)
        return station
