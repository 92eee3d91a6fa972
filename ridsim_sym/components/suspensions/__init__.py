"""Every RIDSIM suspension type, one module each (thesis Ch. 2, 4, 5 and Appendix II):

  unsprung        UnsprungStation        wheel rigidly on the hull (eqs II.4-II.8)
  vertical        VerticalStation        MODEL I independent unit, wheel moves vertically
  perpendicular   PerpendicularStation   MODEL II unit along the hull's perpendicular
  trailing_arm    TrailingArmStation     MODEL III torsion bar / road arm with bump stops and an
                                         inclined shock absorber or hydrogas unit (Ch. 5)
  walking_beam    WalkingBeamStation     pivot on an independent unit, a wheel at each beam end
  bogie           BogieStation           beam pivoted on the hull, wheels on units along it

Unsprung masses of the Newtonian station models (MODEL I/II, walking beam, bogie) carry vertical
inertia only, as in the thesis's equations (their fore-aft motion is imposed by the hull); the
trailing arm is a full Lagrangian body (eq 5.11). SUSPENSIONS maps a vehicle file's station
`type` to its class; a new type is one module with `@register` (station.py says what it holds),
imported here.
"""
from .station import SUSPENSIONS, Build, Station, Wheel, perpendicular_slider, register
from .unsprung import UnsprungStation
from .vertical import VerticalStation
from .perpendicular import PerpendicularStation
from .trailing_arm import InclinedUnit, TrailingArmStation
from .beam import OutboardShock
from .walking_beam import WalkingBeamStation
from .bogie import BogieStation

__all__ = ["SUSPENSIONS", "Build", "Station", "Wheel", "perpendicular_slider", "register",
           "UnsprungStation", "VerticalStation", "PerpendicularStation", "InclinedUnit",
           "TrailingArmStation", "OutboardShock", "WalkingBeamStation", "BogieStation"]
