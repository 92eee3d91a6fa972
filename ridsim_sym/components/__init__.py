"""Vehicle components declared symbolically on a `core.Model`: they use only `core`."""
from .terrain import Profile, course, COURSES
from .hull import Hull
from .seat import RigidSeat
from .stations import VerticalStation
from .wheels import PointContactWheel

__all__ = ["Profile", "course", "COURSES", "Hull", "RigidSeat", "VerticalStation",
           "PointContactWheel"]
