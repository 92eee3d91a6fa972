"""Driver's seat. Rigidly attached to the hull at (a_0, b_0): thesis seat option (b), eq 2.5 —
the field-tested vehicle's measured channel is the driver-seat interface."""
from __future__ import annotations

from .hull import Hull


class RigidSeat:
    def __init__(self, hull: Hull, a0: float, b0: float):
        model = hull.model
        point = hull.point(a0, b0)
        model.output("seat_acc_y", model.acceleration(point[1]), "m/s^2",
                     "driver's seat vertical acceleration")
        model.output("seat_y", point[1] - hull.y_cg0 - b0, "m",
                     "driver's seat vertical displacement from the zero-force configuration")
