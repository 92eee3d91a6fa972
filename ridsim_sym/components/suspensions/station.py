"""What every suspension type shares: the Station base (its file interface with defaults), the
wheel centres a station hands to the contact models, the perpendicular slider of the Newtonian
units, and the registry the vehicle-file schema and the layout read the types from.

A type is one module: its class declares the station's coordinates, bodies and force elements
(the kernel writes the equations), its file schema (`schema`: keys, kinds, ranges, meaning), its
construction from a checked spec with Newton's starting guesses (`from_spec`), and the rough
static deflection and linear spring rate the layout's checks use. `@register` makes it a
`type = "..."` of the vehicle files.

All coordinates are measured from the zero-force configuration (every spring at free length),
whose geometry the vehicle layer computes from the static geometry (thesis sec 2.5).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from ...core import Frame
from ...schema import Schema
from ..hull import Hull

G = 9.81
# Static-deflection estimate of a wheel on the ground, only for Newton's starting point: the
# point-contact rate of Table 4.3 (15 568 N at 0.0254 m for every model).
CONTACT_RATE_GUESS = 612_913.0

SUSPENSIONS: dict[str, type["Station"]] = {}     # file `type` -> its Station class


def register(cls):
    """Class decorator: the station type becomes `type = cls.kind` in the vehicle files."""
    SUSPENSIONS[cls.kind] = cls
    return cls


@dataclass
class Wheel:
    """A wheel centre a station carries, for the contact models."""

    number: int
    center: ca.SX
    station: int


@dataclass
class Build:
    """What a station's construction from a vehicle file needs beyond its own table."""

    index: int                 # station number, front to rear from 1
    radius: float              # its wheels' radius, m
    y_cg0: ca.SX               # the zero-force c.g. height parameter
    sprung: float              # the hull's weight per station, N
    first_wheel: int           # the number of its first wheel
    guess: dict = field(default_factory=dict)        # coordinate -> Newton's starting value
    references: list = field(default_factory=list)   # static-solution references it adds

    def contact_sink(self, spec) -> float:
        """Rough static sink of the station's wheels into the ground (Newton's start only)."""
        return (self.sprung + spec["wheel_mass"] * G) / CONTACT_RATE_GUESS


def perpendicular_slider(frame: Frame, a, height):
    """Point on the frame's perpendicular through abscissa a at global height `height`.

    Returns (point, s) with s its ordinate in the frame (eq 4.32): s = (Y - Y_o - a sin)/cos.
    """
    c, s_ = ca.cos(frame.angle), ca.sin(frame.angle)
    s = (height - frame.origin[1] - a * s_) / c
    point = ca.vertcat(frame.origin[0] + a * c - s * s_, height)
    return point, s


class Station:
    """Base of every suspension type. The defaults fit a station at `a` whose one unit is `law`
    (a rectilinear spring in N/m); a type overrides what differs."""

    kind = ""                       # its `type` in the vehicle files
    schema = Schema({})             # its own keys (beyond every station's, files.STATION_COMMON)

    def __init__(self, hull: Hull, index: int):
        self.hull, self.model, self.index = hull, hull.model, index
        self.wheels: list[Wheel] = []

    def _mass(self, name, value, doc):
        return self.model.parameter(name, value, "kg", 0.0, 1e5, doc)

    @classmethod
    def from_spec(cls, hull: Hull, spec: dict, build: Build) -> "Station":
        """The station from its checked file table; adds its starting guesses and references
        to `build`."""
        raise NotImplementedError(f"station type {cls.kind!r} cannot be built from a file")

    @classmethod
    def check_spec(cls, check, where, spec, hull, radius):
        """Checks that need more than the table (the hull, the wheel radius): check.fail(...)."""

    @classmethod
    def station_x(cls, spec) -> float:
        """The station's abscissa on the hull, m."""
        return spec["a"]

    @classmethod
    def wheel_xs(cls, spec) -> list[float]:
        """Its wheels' abscissae on the hull in the zero-force configuration, front first, m."""
        return [cls.station_x(spec)]

    @classmethod
    def linear_spring(cls, spec):
        """(rate, unit) of a linear spring that carries the station's load, or None where the
        spring is a table, a gas spring or absent (nothing for the too-soft check to judge)."""
        law = spec.get("law") or {}
        return None if "spring" in law else (law.get("k", 0.0), "N/m")

    @classmethod
    def static_deflection(cls, spec, load) -> float:
        """Rough static deflection of the suspension under `load`, m (Newton's start only)."""
        rate = (spec.get("law") or {}).get("k", 0.0)
        return load / rate if rate > 0 else 0.05
