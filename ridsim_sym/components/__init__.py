"""Vehicle components declared symbolically on a `core.Model`: they use only `core`."""
from .terrain import Profile, course, COURSES
from .forces import Table, bump_stop, smooth_friction
from .hull import Hull
from .seat import RigidSeat, SuspendedSeat
from .suspensions import (SUSPENSIONS, BogieStation, InclinedUnit, OutboardShock,
                          PerpendicularStation, TrailingArmStation, UnsprungStation,
                          VerticalStation, WalkingBeamStation, Wheel, perpendicular_slider)
from .unit_law import UnitLaw
from .hydrogas import HydrogasLaw
from .wheels import MODELS as WHEEL_MODELS, Contact, PointContactWheel, RimSampler, wheel_contact

__all__ = ["Profile", "course", "COURSES", "Table", "bump_stop", "smooth_friction", "Hull",
           "RigidSeat", "SuspendedSeat", "SUSPENSIONS", "BogieStation", "InclinedUnit", "OutboardShock",
           "PerpendicularStation", "TrailingArmStation", "UnitLaw", "UnsprungStation",
           "VerticalStation", "WalkingBeamStation", "Wheel", "perpendicular_slider",
           "HydrogasLaw", "PointContactWheel", "WHEEL_MODELS", "Contact", "RimSampler",
           "wheel_contact"]
