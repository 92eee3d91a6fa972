"""MODEL I independent unit: the wheel moves vertically at its hull station (thesis Ch. 2,
eqs 2.1-2.10)."""
from __future__ import annotations

import casadi as ca

from ...core import Frame
from ...schema import ANY, LENGTH, NUM, Schema
from ..unit_law import LAW, UnitLaw, unit_law
from .station import Station, Wheel, register


@register
class VerticalStation(Station):
    """MODEL I: wheel moves vertically at the hull station x = a (eqs 2.1-2.10).

    Deflection r = y_w - (vertical displacement of the attachment point (a, b)), whose small-angle
    form is eq 2.7 (y_w - y_h - a sin th); the exact form gives eq 2.2's moment arm
    a cos th - b sin th by virtual work. The wheel centre's fore-aft position is
    X_cg + a cos th - b_w sin th with b_w = Y_w - Y_cg (eq 2.6), so that a horizontal wheel force
    acts on the pitch with the lever b_w of eq 2.2 (eq 2.94 writes b_i there; the equation of
    motion decides).
    """

    kind = "vertical"
    schema = Schema({"a": (NUM, ANY, True, "station, m"), "b": (NUM, ANY, True, "attachment, m"),
                     "law": ("table", LAW, True, "suspension unit")},
                    ranges={"a": LENGTH, "b": LENGTH})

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
        law.declare(m, f"susp{index}", r, "m", f"suspension {index}", ends=(attachment, center))
        self.wheels.append(Wheel(wheel_number or index, center, index))

    @classmethod
    def from_spec(cls, hull, spec, build):
        i = build.index
        station = cls(hull, i, spec["a"], spec["b"], build.radius, spec["wheel_mass"],
                      unit_law(spec["law"], f"susp{i}", build.references), build.first_wheel)
        build.guess[f"y_w{i}"] = -build.contact_sink(spec)
        return station
