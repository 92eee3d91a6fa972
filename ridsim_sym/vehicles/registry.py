"""Bundled vehicles by name; a Vehicle is the composed model plus its spec and set-up data."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..core import Model
from ..core.parameters import unknown_name_message
from ..errors import InputError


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
    # length): (parameter, output, switch). The pipeline settles with switch = 1, sets the
    # parameter to the output's value there, and settles again with switch = 0.
    references: list = field(default_factory=list)


def vehicle(name: str, course, model: str = "I", wheel: str = "point", track: str = "none"
            ) -> Vehicle:
    from . import m113a1
    builders = {f"m113a1-{c}": (m113a1.build, c) for c in m113a1.CONFIGS}
    if name not in builders:
        raise InputError(unknown_name_message("vehicle", name, VEHICLES))
    builder, config = builders[name]
    return builder(config, course, model=model, wheel=wheel, track=track)


VEHICLES = {
    "m113a1-B": "M113A1 APC, unladen, nominal track tension — simplified MODEL I "
                "(5 vertical stations, linear springs/dampers, any wheel model, no track)",
}
