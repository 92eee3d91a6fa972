"""What the two-wheel beams (walking beam, bogie) share: their file keys, the dampers from the hull
to the beam or its wheels, and their construction's common part."""
from __future__ import annotations

from dataclasses import dataclass

from ...schema import ANY, LENGTH, NEG, NUM, POS, Schema
from ..unit_law import LAW, UnitLaw, unit_law
from .station import Station


@dataclass
class OutboardShock:
    """Damper from hull point (a, b) to a point at distance `l` along a beam (or a wheel centre)."""

    a: float
    b: float
    l: float
    law: UnitLaw


OUTBOARD = Schema({
    "a": (NUM, ANY, True, "hull point, m"), "b": (NUM, ANY, True, "hull point, m"),
    "law": ("table", LAW, True, "damper law"),
}, ranges={"a": LENGTH, "b": LENGTH}, title="shocks = [{...}] (beams)",
   name="outboard")
BEAM = Schema({
    "a": (NUM, ANY, True, "pivot, m"),
    "beam_inertia": (NUM, POS, True, "beam inertia about the pivot, kg m^2"),
    **{f"l_{end}": (NUM, sign, True, f"{end} wheel along the beam, m")      # its two wheels
       for end, sign in (("front", POS), ("rear", NEG))},
    "beam_law": ("table", LAW, False, "torque on the beam's rotation relative to the hull (rad)"),
    "shocks": ("tables", OUTBOARD, False, "dampers from the hull to the beam / wheels"),
}, ranges={"a": LENGTH, "beam_inertia": (1e-3, 1e6), "l_front": (0.05, 10.0),
           "l_rear": (-10.0, -0.05)})


class BeamStation(Station):
    """A beam with a wheel at each end, l_front > 0 and l_rear < 0 along it from the pivot; in
    the zero-force configuration the beam is level and both wheels touch the ground."""

    @classmethod
    def wheel_xs(cls, spec):
        return [spec["a"] + spec["l_front"], spec["a"] + spec["l_rear"]]

    @classmethod
    def beam_parts(cls, spec, build):
        """(wheel numbers, the outboard shocks, the beam's law or None) from the file."""
        shocks = [OutboardShock(u["a"], u["b"], l, unit_law(u["law"]))
                  for u, l in zip(spec.get("shocks", []), (spec["l_front"], spec["l_rear"]))]
        beam_law = unit_law(spec["beam_law"]) if "beam_law" in spec else None
        return (build.first_wheel, build.first_wheel + 1), shocks, beam_law
