"""Symbolic model: coordinates, frames and points, bodies, force elements and outputs.

A component never writes an equation of motion. It declares
  * generalised coordinates (each with a velocity and an acceleration symbol),
  * bodies (mass and pitch inertia attached to a frame) -> kinetic energy and gravity,
  * force elements -> generalised forces by virtual work, Q = (dr/dq)^T f,
  * named outputs (any expression of t, q, qd, qdd, p).
The kernel (`assembly`) turns the whole declaration into M(q) qdd = F(t, q, qd).

Everything is planar: X forward, Y up, angles positive counter-clockwise (nose-up pitch).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from .parameters import ParameterSet


@dataclass(frozen=True)
class Coordinate:
    """A generalised coordinate with its velocity and acceleration symbols."""

    name: str
    unit: str
    owner: str
    doc: str
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX


@dataclass(frozen=True)
class Frame:
    """A planar frame: origin (2-vector expression) and orientation angle (expression)."""

    origin: ca.SX
    angle: ca.SX

    def point(self, a, b) -> ca.SX:
        """Position of the body-fixed point (a forward, b up) in the global frame."""
        c, s = ca.cos(self.angle), ca.sin(self.angle)
        return self.origin + ca.vertcat(a * c - b * s, a * s + b * c)

    def direction(self, angle_in_frame) -> ca.SX:
        """Unit vector at `angle_in_frame` measured from the frame's x axis."""
        total = self.angle + angle_in_frame
        return ca.vertcat(ca.cos(total), ca.sin(total))


@dataclass(frozen=True)
class ForceElement:
    """A compliant element along a scalar deflection delta(t, q).

    Its force f acts to reduce delta: the generalised force is Q = -f d(delta)/dq. The elastic
    part f_elastic(delta) is kept separately so that the thesis's secant ("iterative stiffness",
    eqs 2.80-2.83) matrix sum_e f_elastic/delta * J_e^T J_e can be formed at any configuration.
    `energy`, when given, is the stored elastic energy (used by conservation checks).

    applies_force=False makes a stiffness entry only: a contact model that applies its force
    directly (a thesis force formula, not a potential) declares the spring RIDSIM's secant
    matrix sees, e.g. the wheel's force over its centre's vertical deflection (eqs 2.83, I.21).
    in_secant=False keeps an element out of that matrix (the thesis's eq 2.80 has no track).
    """

    name: str
    deflection: ca.SX
    force: ca.SX
    elastic_force: ca.SX
    energy: ca.SX | None = None
    applies_force: bool = True
    in_secant: bool = True


@dataclass
class Output:
    name: str
    expr: ca.SX
    unit: str
    doc: str


@dataclass
class Model:
    """The declaration a vehicle is assembled into. Components add to it; nothing is solved here."""

    name: str = "model"
    parameters: ParameterSet = field(default_factory=ParameterSet)
    coordinates: list[Coordinate] = field(default_factory=list)
    kinetic_energy: ca.SX = field(default_factory=lambda: ca.SX(0))
    potential_energy: ca.SX = field(default_factory=lambda: ca.SX(0))
    force_elements: list[ForceElement] = field(default_factory=list)
    # Virtual-work entries (name, r, f): generalised force Q = (dr/dq)^T f, formed at assembly so
    # that coordinates declared later by other components are included.
    virtual_work: list[tuple[str, ca.SX, ca.SX]] = field(default_factory=list)
    outputs: dict[str, Output] = field(default_factory=dict)
    time: ca.SX = field(default_factory=lambda: ca.SX.sym("t"))

    def __post_init__(self):
        self.gravity = self.parameter("g", 9.81, "m/s^2", 0.0, 100.0, "gravitational acceleration")

    # -- declarations ------------------------------------------------------------------------
    def parameter(self, name, default, unit="-", lower=-ca.inf, upper=ca.inf, doc="") -> ca.SX:
        return self.parameters.add(name, default, unit, lower, upper, doc)

    def coordinate(self, name, unit="m", owner="", doc="") -> Coordinate:
        if any(c.name == name for c in self.coordinates):
            raise ValueError(f"coordinate {name!r} declared twice")
        coordinate = Coordinate(name, unit, owner, doc, ca.SX.sym(name), ca.SX.sym(name + "_d"),
                                ca.SX.sym(name + "_dd"))
        self.coordinates.append(coordinate)
        return coordinate

    def add_kinetic_energy(self, expr):
        self.kinetic_energy = self.kinetic_energy + expr

    def add_potential_energy(self, expr):
        self.potential_energy = self.potential_energy + expr

    def body(self, name, mass, inertia, frame: Frame, fore_aft_inertia=True):
        """A rigid body whose centre of mass is the frame origin: T = m|v|^2/2 + I w^2/2, U = m g Y.

        fore_aft_inertia=False drops m Xdot^2/2: the idealisation of RIDSIM's Newtonian station
        models (MODEL I/II, walking beam, bogie wheels), whose unsprung masses have only a
        vertical equation of motion because their fore-aft motion is imposed by the hull.
        """
        velocity = self.velocity(frame.origin)
        rate = self.velocity(frame.angle)
        moving = velocity if fore_aft_inertia else velocity[1]
        self.add_kinetic_energy(0.5 * mass * ca.dot(moving, moving) + 0.5 * inertia * rate ** 2)
        self.add_potential_energy(mass * self.gravity * frame.origin[1])

    def element(self, name, deflection, elastic_force, damping_force=0, energy=None,
                applies_force=True, in_secant=True) -> ForceElement:
        """A compliant element (spring, damper, contact): force = elastic + damping, reducing delta."""
        element = ForceElement(name, deflection, elastic_force + damping_force, elastic_force,
                               energy, applies_force, in_secant)
        self.force_elements.append(element)
        return element

    def point_force(self, name, point, force):
        """External force vector applied at a point: Q = (d point / dq)^T f (virtual work)."""
        self.virtual_work.append((name, ca.SX(point), ca.SX(force)))

    def force_between(self, name, point_a, point_b, force_on_b):
        """Force acting on point b and its reaction on point a."""
        self.virtual_work.append((name, ca.SX(point_b) - ca.SX(point_a), ca.SX(force_on_b)))

    def torque(self, name, angle, torque):
        """Torque acting to increase `angle`; a relative angle gives a torque between two bodies."""
        self.virtual_work.append((name, ca.SX(angle), ca.SX(torque)))

    def output(self, name, expr, unit="-", doc=""):
        if name in self.outputs:
            raise ValueError(f"output {name!r} declared twice")
        self.outputs[name] = Output(name, ca.SX(expr), unit, doc)

    # -- symbolic helpers --------------------------------------------------------------------
    @property
    def q(self) -> ca.SX:
        return ca.vertcat(*[c.q for c in self.coordinates])

    @property
    def qd(self) -> ca.SX:
        return ca.vertcat(*[c.qd for c in self.coordinates])

    @property
    def qdd(self) -> ca.SX:
        return ca.vertcat(*[c.qdd for c in self.coordinates])

    @property
    def coordinate_names(self) -> list[str]:
        return [c.name for c in self.coordinates]

    def velocity(self, expr) -> ca.SX:
        """Total time derivative of an expression of (t, q, qd): d/dt = q' d/dq + q'' d/dq' + d/dt."""
        expr = ca.SX(expr)
        return (ca.jtimes(expr, self.q, self.qd) + ca.jtimes(expr, self.qd, self.qdd)
                + ca.jacobian(expr, self.time))

    def acceleration(self, expr) -> ca.SX:
        return self.velocity(self.velocity(expr))
