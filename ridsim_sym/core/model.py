"""Symbolic model: coordinates, frames and points, bodies, force elements and outputs.

A component never writes an equation of motion. It declares
  * generalised coordinates (each with a velocity and an acceleration symbol),
  * bodies (mass and pitch inertia attached to a frame) -> kinetic energy and gravity,
  * force elements -> generalised forces by virtual work, Q = (dr/dq)^T f,
  * named outputs (any expression of t, q, qd, qdd, p),
  * calls of never-inlined CasADi Functions (contact models, the track loop): their results are
    placeholder symbols, so that the kernel differentiates each call by its own small Jacobian
    (chain rule) instead of sweeping the whole model through it once per coordinate.
The kernel (`assembly`) turns the whole declaration into M(q) qdd = F(t, q, qd).

Everything is planar: X forward, Y up, angles positive counter-clockwise (nose-up pitch).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from .parameters import ParameterSet


@dataclass(frozen=True)
class Coordinate:
    """A generalised coordinate with its velocity and acceleration symbols.

    `first_order`: a state of a first-order equation q' = rate (Model.state: a valve, a filter,
    a delay), not a mechanical coordinate. It keeps the coordinate's slots so that every
    solver's x = [q; qd] stays as it is: its q slot holds the state, its qd slot is unused (held
    at 0: its "acceleration" is 0) and the kernel puts the rate in its place in x'."""

    name: str
    unit: str
    owner: str
    doc: str
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    first_order: bool = False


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
    `parts` ({label: force}, summing to the force) names what the force is made of (a unit's
    spring, stops, damper, friction) for the force-path diagnostic (solvers/force_path.py);
    the equations use the force alone.
    """

    name: str
    deflection: ca.SX
    force: ca.SX
    elastic_force: ca.SX
    energy: ca.SX | None = None
    applies_force: bool = True
    in_secant: bool = True
    parts: dict | None = None


_INLINABLE: dict[str, ca.Function] = {}
_JACOBIANS: dict[str, tuple] = {}
_DIFFERENTIABLE: dict[str, ca.Function] = {}


def never_inlined(name, inputs, outputs, names_in=None, names_out=None, jacobian=None,
                  differentiable=None) -> ca.Function:
    """A Function that stays one call node wherever it is called (its code and derivatives are
    generated once and shared by every caller), for use with `Model.call`. Its inlinable twin is
    kept, so that the kernel can differentiate its graph into a per-call Jacobian; or the
    component gives that Jacobian itself: `jacobian` = (rows, cols, [*outputs, D]), expressions
    in `inputs` of the outputs again (computed with D: they may share its work) and of D =
    d(outputs[rows]) / d(inputs[cols]), both stacked column-wise.

    `differentiable`: the same outputs as expressions CasADi can differentiate, for a function
    whose `outputs` call code it cannot (a C kernel); the twin and `differentiable_twin` use it."""
    names = [] if names_in is None else [names_in, names_out]
    function = ca.Function(name, inputs, outputs, *names, {"never_inline": True})
    reference = outputs if differentiable is None else differentiable
    _INLINABLE[name] = ca.Function(name, inputs, reference, *names)
    _DIFFERENTIABLE[name] = (function if differentiable is None else
                             ca.Function(f"{name}_differentiable", inputs, reference, *names,
                                         {"never_inline": True}))
    if jacobian is not None:
        rows, cols, values_and_D = jacobian
        _JACOBIANS[name] = (tuple(rows), tuple(cols), ca.Function(
            f"{name}_value_and_jacobian", inputs, list(values_and_D), {"never_inline": True}))
    return function


def inlinable(function: ca.Function) -> ca.Function:
    """The twin of a `never_inlined` Function whose calls inline its (differentiable) graph."""
    return _INLINABLE[function.name()]


def differentiable_twin(function: ca.Function) -> ca.Function:
    """The never-inlined Function itself, or its differentiable version where it has one."""
    return _DIFFERENTIABLE[function.name()]


def given_jacobian(function: ca.Function):
    """(rows, cols, args -> (outputs..., D)) when the component gave the Jacobian, else None."""
    return _JACOBIANS.get(function.name())


@dataclass(frozen=True)
class Call:
    """One call of a never-inlined Function: `results` are the placeholder symbols that stand for
    its outputs in every expression of the model; `args` are expressions of (t, q, qd, p)."""

    function: ca.Function
    args: tuple
    results: tuple


@dataclass(frozen=True)
class CallInput:
    """An external input u of the linearised model that enters one call's arguments: argument
    `arg`, component `index`, shifted by `sign` u, and argument `rate_arg` (same component) by
    `sign` du/dt. (A terrain elevation under a contact: raising the ground under a wheel by u
    acts on the contact as lowering its centre by u.)"""

    name: str
    unit: str
    call: int
    arg: int
    rate_arg: int
    index: int
    sign: float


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
    calls: list[Call] = field(default_factory=list)
    inputs: list[CallInput] = field(default_factory=list)
    # further calls an input of `inputs` shifts by the same amount (its name): a controller's
    # look-up of the terrain under a contact moves with that contact's elevation input
    echoes: list[CallInput] = field(default_factory=list)
    time: ca.SX = field(default_factory=lambda: ca.SX.sym("t"))
    # first-order states (Model.state): name -> rate expression of (t, q, qd, qdd, p)
    rates: dict[str, ca.SX] = field(default_factory=dict)
    # actuators' demands: the state an actuator's demand drives -> the parameter standing for
    # the demand in its rate (a controller adds its feedback there: components/active.py)
    demands: dict[str, ca.SX] = field(default_factory=dict)

    def __post_init__(self):
        self.gravity = self.parameter("g", 9.81, "m/s^2", 0.0, 100.0, "gravitational acceleration")

    # -- declarations ------------------------------------------------------------------------
    def parameter(self, name, default, unit="-", lower=-ca.inf, upper=ca.inf, doc="") -> ca.SX:
        return self.parameters.add(name, default, unit, lower, upper, doc)

    def coordinate(self, name, unit="m", owner="", doc="", first_order=False) -> Coordinate:
        if any(c.name == name for c in self.coordinates):
            raise ValueError(f"coordinate {name!r} declared twice")
        coordinate = Coordinate(name, unit, owner, doc, ca.SX.sym(name), ca.SX.sym(name + "_d"),
                                ca.SX.sym(name + "_dd"), first_order)
        self.coordinates.append(coordinate)
        return coordinate

    def state(self, name, unit="-", owner="", doc="") -> Coordinate:
        """A first-order state s (Coordinate.first_order), s' = the expression given to `rate`:
        a valve's opening, a sensor's delay. It may enter forces and outputs, not positions:
        no body, point or deflection may depend on it (assemble checks)."""
        return self.coordinate(name, unit, owner, doc, first_order=True)

    def rate(self, state: Coordinate, expr):
        """s' = expr, an expression of (t, q, qd, qdd, p): the accelerations are the model's
        (a sensor may read an acceleration), the other states' values are in q."""
        if not state.first_order:
            raise ValueError(f"{state.name} is a mechanical coordinate: its rate is its velocity")
        if state.name in self.rates:
            raise ValueError(f"the rate of {state.name!r} given twice")
        self.rates[state.name] = ca.SX(expr)

    @property
    def first_order(self) -> list[int]:
        """Indices of the first-order states among the coordinates."""
        return [k for k, c in enumerate(self.coordinates) if c.first_order]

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
                applies_force=True, in_secant=True, parts=None) -> ForceElement:
        """A compliant element (spring, damper, contact): force = elastic + damping, reducing
        delta; `parts`: what the force is made of, by label (ForceElement)."""
        element = ForceElement(name, deflection, elastic_force + damping_force, elastic_force,
                               energy, applies_force, in_secant,
                               None if parts is None else {k: ca.SX(v) for k, v in parts.items()})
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

    def call(self, function: ca.Function, *args) -> list[ca.SX]:
        """Call `function` on `args` (expressions of t, q, qd, p, not of another call's results);
        returns one placeholder symbol per output, to be used like the output itself."""
        if function.name() not in _INLINABLE:
            raise ValueError(f"{function.name()}: Model.call takes a Function made by "
                             f"never_inlined")
        args = tuple(ca.SX(a) for a in args)
        for earlier in self.calls:
            if any(ca.depends_on(a, ca.vertcat(*[ca.vec(r) for r in earlier.results]))
                   for a in args):
                raise ValueError(f"{function.name()}: a call's arguments may not use another "
                                 f"call's results")
        number = len(self.calls)
        results = tuple(ca.SX.sym(f"{function.name()}#{number}.{function.name_out(i)}",
                                  function.sparsity_out(i)) for i in range(function.n_out()))
        self.calls.append(Call(function, args, results))
        return list(results)

    def call_input(self, name, unit, arg, rate_arg, index, sign=-1.0, echo=False):
        """Declare an input of the linearised model entering the last call (CallInput); with
        `echo`, the last call takes the existing input `name` too (Model.echoes)."""
        if not self.calls:
            raise ValueError(f"input {name!r}: no call to enter")
        declared = any(i.name == name for i in self.inputs)
        if declared != echo:
            raise ValueError(f"input {name!r} declared twice" if declared
                             else f"input {name!r} to echo is not declared")
        entry = CallInput(name, unit, len(self.calls) - 1, arg, rate_arg, index, float(sign))
        (self.echoes if echo else self.inputs).append(entry)

    def resolve(self, *exprs, differentiable=False) -> list[ca.SX]:
        """The expressions with every call's placeholders replaced by the call itself (one call
        node per call, shared by all the expressions); `differentiable`: by the calls'
        differentiable twins (for CasADi's own derivatives of the result)."""
        calls = [c for c in self.calls
                 if any(ca.depends_on(e, stacked(c.results)) for e in exprs)]
        if not calls:
            return list(exprs)
        placeholders = ca.vertcat(*[stacked(c.results) for c in calls])
        pick = differentiable_twin if differentiable else (lambda function: function)
        values = ca.vertcat(*[stacked(pick(c.function).call(list(c.args))) for c in calls])
        return ca.substitute([ca.SX(e) for e in exprs], [placeholders], [values])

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
        """Total time derivative of an expression of (t, q, qd): d/dt = q' d/dq + q'' d/dq' + d/dt.
        Not of a first-order state's (its q' is its rate, not its velocity slot)."""
        expr = ca.SX(expr)
        states = [c.q for c in self.coordinates if c.first_order]
        if states and ca.depends_on(expr, ca.vertcat(*states)):
            raise ValueError("the time derivative of an expression of a first-order state: its "
                             "rate is Model.rate's, not a velocity")
        return (ca.jtimes(expr, self.q, self.qd) + ca.jtimes(expr, self.qd, self.qdd)
                + ca.jacobian(expr, self.time))

    def acceleration(self, expr) -> ca.SX:
        return self.velocity(self.velocity(expr))


def stacked(matrices) -> ca.SX:
    """The matrices' entries as one column (each matrix column by column)."""
    return ca.vertcat(*[ca.vec(m) for m in matrices])
