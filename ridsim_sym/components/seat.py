"""Driver's seat, the three RIDSIM options (Appendix II, "Driver's seat suspension"):
  (a) none: no seat outputs;
  (b) RigidSeat: rigidly attached to the hull at (a_0, b_0), kinematics only (eq 2.5) — the
      field-tested vehicle's measured channel, the driver-seat interface;
  (c) SuspendedSeat: driver + seat mass m_0 on its own unit perpendicular to the hull at a_0
      (eqs 2.4, 2.9-2.10, 4.31, 4.35, II.66-II.70), with a vertical coordinate y_0.
Both (b) and (c) provide the outputs seat_acc_y and seat_acc_x, the seat's vertical and fore-aft
accelerations: with the forward speed constant, the fore-aft one is the hull's pitch seen at the
seat (about -b_0 times the pitch acceleration), which ISO 2631-1 weights Wd (ride/metrics.py)."""
from __future__ import annotations

from ..core import Frame
from .hull import Hull
from .suspensions.station import perpendicular_slider
from .unit_law import UnitLaw


def _accelerations(model, point):
    model.output("seat_acc_y", model.acceleration(point[1]), "m/s^2",
                 "driver's seat vertical acceleration")
    model.output("seat_acc_x", model.acceleration(point[0]), "m/s^2",
                 "driver's seat fore-aft acceleration (forward positive)")


class RigidSeat:
    def __init__(self, hull: Hull, a0: float, b0: float):
        model = hull.model
        point = hull.point(a0, b0)
        _accelerations(model, point)
        model.output("seat_y", point[1] - hull.y_cg0 - b0, "m",
                     "driver's seat vertical displacement from the zero-force configuration")


class SuspendedSeat:
    """Seat mass at hull ordinate b0 + b_ds in the zero-force configuration (b_ds: the unit's
    free length above its base at (a0, b0)); the unit acts on r = b_ds - s (compression)."""

    def __init__(self, hull: Hull, a0: float, b0: float, b_ds: float, mass: float, law: UnitLaw):
        model = hull.model
        self.coordinate = model.coordinate("y_0", "m", "seat", "driver/seat vertical displacement")
        rest = b0 + b_ds
        point, s = perpendicular_slider(hull.frame, a0, hull.y_cg0 + rest + self.coordinate.q)
        m_0 = model.parameter("m_0", mass, "kg", 0.0, 1e4, "driver + seat suspended mass")
        model.body("seat", m_0, 0.0, Frame(point, 0), fore_aft_inertia=False)
        # a positive (compression) force pushes the seat up and its base down: the seat is the
        # end a semi-active law's skyhook holds
        law.declare(model, "seat", rest - s, "m", "seat suspension",
                    ends=(point, hull.point(a0, b0)))
        _accelerations(model, point)
        model.output("seat_y", self.coordinate.q, "m", "driver's seat vertical displacement")
        self.point = point
