"""A Vehicle: the composed model plus its spec and set-up data (what vehicles/layout.py builds
and vehicles/registry.py hands out; a module of its own so neither imports the other)."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..core import Model


def layout_label(spec: dict) -> str:
    """The variant a spec was built as: "MODEL III (adaptive-spring wheels, track 2)"."""
    return f"MODEL {spec['model']} ({spec['wheel']} wheels, track {spec['track']})"


@dataclass
class Vehicle:
    name: str
    model: Model
    spec: dict                      # JSON-able description, written to every archive
    estimates: list[dict] = field(default_factory=list)   # named estimates with their source
    # Newton's start (thesis sec 2.5: static deflections estimated from approximate loads), by
    # coordinate name; missing coordinates start at 0 (the zero-force configuration). Contact
    # models with zero stiffness at zero deflection (continuous radial springs, F ~ d^1.5)
    # need the wheels already pressed in.
    initial_guess: dict = field(default_factory=dict)
    # Parameters that are the model's own state at static equilibrium (the track's initial loop
    # length, a bump stop's position measured from the static one): (parameter, output, switch,
    # offset). The pipeline settles with every switch = 1 (switch may be None), sets the
    # parameter to the output's value there plus offset (a number, or the name of the parameter
    # that holds it: a stop's clearance), and settles again with switches = 0.
    references: list = field(default_factory=list)
    # Parameters adjusted until an output takes a value at static equilibrium (the zero-force
    # c.g. height, until the static c.g. height is the measured one): (parameter, output, value).
    targets: list = field(default_factory=list)
    # (t, q, p) -> hull corners (2 x 4), wheel centres (2 x n: road wheels front to rear, then
    # sprocket and idler when tracked) and radii: what the figures and the animation draw.
    outline: object = None
    tracked: bool = False
