"""A suspension unit's force law along its deflection (UnitLaw), and a rectilinear unit between
two points: what every suspension type, the suspended seat and the dampers of the beams share.

Also the law's part of a vehicle file (LAW, a force table's CURVE) and its construction from a
checked law table (unit_law), so that the schema and the builder stay side by side.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..errors import InputError
from ..schema import ANY, NONNEG, NUM, POS, Custom, Schema
from .forces import Table, bump_stop, smooth_friction, validated_points
from .active import Active
from .active import schema as active_schema
from .semi_active import SemiActive, semi_active
from .semi_active import schema as semi_active_schema

@dataclass
class UnitLaw:
    """Force law of a suspension unit along a deflection (compression/jounce positive).

    force = k d + scale_s spring(d) + c d' + scale_d damper(d') + friction(d')
            + upper stop (d > upper_limit) + lower stop (d < lower_limit)
    Every number becomes a named parameter `<prefix>_<name>` (k, c, spring_scale, damper_scale,
    friction, friction_vs, upper_limit, lower_limit, upper_rate, lower_rate, upper_clearance).
    `upper_clearance`: the jounce stop's clearance from the static position, a parameter the
    static set-up reads (the vehicle's references place upper_limit at the static deflection
    plus it), so that a study or a band can vary where the stop sits.
    """

    k: float = 0.0
    c: float = 0.0
    spring: Table | None = None
    damper: Table | None = None
    friction: float = 0.0
    friction_vs: float = 0.01
    upper_limit: float | None = None
    lower_limit: float | None = None
    upper_rate: float = 0.0
    lower_rate: float = 0.0
    upper_clearance: float | None = None
    semi_active: SemiActive | None = None      # the damper's force set by a control law
    active: Active | None = None                # an actuator in parallel (components/active.py)

    def declare(self, model, prefix, deflection, unit="m", doc="", gain=1.0, ends=None):
        """Declare the unit's force on `deflection`, times `gain` (a switch, see
        TrailingArmStation); returns the elastic force without the gain. `ends`: the unit's
        (hull end, wheel end) points, which a semi-active damper's law senses."""
        force_unit = "N" if unit == "m" else "N m"
        rate_unit, stiffness_unit = f"{unit}/s", f"{force_unit}/{unit}"
        k = model.parameter(f"{prefix}_k", self.k, stiffness_unit, 0.0, 1e10,
                            f"{doc}: linear rate")
        c = model.parameter(f"{prefix}_c", self.c, f"{force_unit} s/{unit}", 0.0, 1e9,
                            f"{doc}: linear damping")
        rate = model.velocity(deflection)
        elastic = k * deflection
        damping = c * rate
        if self.spring is not None:
            scale = model.parameter(f"{prefix}_spring_scale", 1.0, "-", 0.0, 100.0,
                                    f"{doc}: scale of spring table {self.spring.name}")
            elastic = elastic + scale * self.spring(deflection)
        if self.damper is not None:
            scale = model.parameter(f"{prefix}_damper_scale", 1.0, "-", 0.0, 100.0,
                                    f"{doc}: scale of damper table {self.damper.name}")
            damping = damping + scale * self.damper(rate)
        if self.semi_active is not None:
            no_damper = self.c == 0 and self.damper is None
            if unit != "m" or (no_damper and self.semi_active.minimum is None):
                raise InputError(f"{doc}: a semi_active damper needs a rectilinear unit (m) "
                                 "with a passive damper (c or damper) to scale, or min and "
                                 "max force tables")
            damping = self.semi_active.force(model, prefix, doc, rate, damping, ends)
        actuator = ca.SX(0)
        if self.active is not None:
            if unit != "m":
                raise InputError(f"{doc}: an active actuator acts on a rectilinear unit (m)")
            actuator = self.active.force(model, prefix, doc, rate)
        parts = {"spring": elastic, "damper": damping, "stops": ca.SX(0), "friction": ca.SX(0),
                 "actuator": actuator}
        damping = damping + actuator
        if self.friction:
            level = model.parameter(f"{prefix}_friction", self.friction, force_unit, 0.0, 1e8,
                                    f"{doc}: Coulomb friction level")
            smoothing = model.parameter(f"{prefix}_friction_vs", self.friction_vs, rate_unit,
                                        1e-6, 10.0, f"{doc}: friction smoothing rate")
            parts["friction"] = smooth_friction(rate, level, smoothing)
            damping = damping + parts["friction"]
        for side, limit_value, rate_value, sign, where in (
                ("upper", self.upper_limit, self.upper_rate, 1, "upper (jounce) stop engages beyond"),
                ("lower", self.lower_limit, self.lower_rate, -1, "lower (rebound) stop engages below")):
            if limit_value is None:
                continue
            limit = model.parameter(f"{prefix}_{side}_limit", limit_value, unit, -10, 10,
                                    f"{doc}: {where} this deflection")
            stop_rate = model.parameter(f"{prefix}_{side}_rate", rate_value, stiffness_unit,
                                        0.0, 1e11, f"{doc}: {side} stop rate")
            stop = sign * bump_stop(sign * deflection, sign * limit, stop_rate)
            elastic = elastic + stop
            parts["stops"] = parts["stops"] + stop
        if self.upper_clearance is not None:
            model.parameter(f"{prefix}_upper_clearance", self.upper_clearance, unit, 0.0, 10.0,
                            f"{doc}: jounce stop clearance from the static position (the "
                            "static set-up places the upper stop there)")
        linear_only = self.spring is None and self.upper_limit is None and self.lower_limit is None
        model.element(prefix, deflection, gain * elastic, gain * damping,
                      energy=gain * 0.5 * k * deflection ** 2 if linear_only else None,
                      parts={label: gain * part for label, part in parts.items()
                             if not _zero(part)})
        if not _zero(parts["stops"]):
            model.output(f"{prefix}_stop_force", gain * parts["stops"], force_unit,
                         f"{doc}: bump stops' force (jounce positive; 0 off the stops)")
        model.output(f"{prefix}_deflection", deflection, unit, f"{doc}: deflection")
        model.output(f"{prefix}_force", gain * (elastic + damping), force_unit,
                     f"{doc}: force (compression/jounce positive)")
        return elastic


def _zero(expr) -> bool:
    """A part that is structurally nothing (a rate or level never declared, k = 0 stays)."""
    expr = ca.SX(expr)
    return expr.is_constant() and float(expr) == 0.0


def switch(model, name, doc):
    """A 0/1 parameter shared by every component that declares it."""
    if name in model.parameters:
        return model.parameters[name].symbol
    return model.parameter(name, 0.0, "-", 0.0, 1.0, doc)


def rectilinear_unit(model, prefix, point_a, point_b, law, doc, gain=1.0):
    """A unit (shock absorber, hydrogas, outboard damper) between two points, point_a on the
    hull, its law acting on the shortening from its free length (the zero-force configuration,
    q = 0, t = 0). Returns (length, shortening, the law's elastic force without the gain)."""
    length = ca.norm_2(point_a - point_b)
    free = ca.substitute(ca.substitute(length, model.q, ca.DM.zeros(model.q.shape)),
                         model.time, 0)
    elastic = law.declare(model, prefix, free - length, "m", doc, gain, ends=(point_a, point_b))
    return length, free - length, elastic


CURVE_X, CURVE_Y = 1e4, 1e9      # |x| (m, rad, m/s) and |y| (N, N m) of a force table


def _check_curve(check, where, v):
    if not isinstance(v, dict) or set(v) - {"x", "y", "source", "beyond"} or not {"x", "y"} <= set(v):
        check.fail(where, "must be a table {x = [...], y = [...], source = \"...\"}")
    if any(isinstance(item, bool) for key in ("x", "y") if isinstance(v[key], list)
           for item in v[key]):
        check.fail(where, "x and y must be numbers (true/false found)")
    try:
        x, y = validated_points("", v["x"], v["y"])
    except (InputError, TypeError, ValueError) as error:
        check.fail(where, str(error).lstrip(": ") or "bad points")
    if abs(x).max() > CURVE_X or abs(y).max() > CURVE_Y:
        check.fail(where, f"values outside the physical range (|x| <= {CURVE_X:g}, "
                          f"|y| <= {CURVE_Y:g}, SI units)")


CURVE = Custom(_check_curve, "table {x, y, source}", "curve", {
    "type": "object", "required": ["x", "y"], "additionalProperties": False,
    "properties": {"x": {"type": "array", "items": {"type": "number"}, "minItems": 2},
                   "y": {"type": "array", "items": {"type": "number"}, "minItems": 2},
                   "source": {"type": "string"},
                   "beyond": {"enum": ["extrapolate", "clamp"]}}})


def _check_law(check, where, law):
    if law.get("upper_from_static") and "upper_limit" not in law:
        check.fail(f"{where}.upper_from_static", "needs upper_limit (the clearance it counts "
                                                 "from the static position)")


LAW = Schema({
    "k": (NUM, NONNEG, False, "linear rate, N/m or N m/rad"),
    "c": (NUM, NONNEG, False, "linear damping, N s/m or N m s/rad"),
    "spring": ("custom", CURVE, False, "spring force table {x = [...], y = [...], source = ...}"),
    "damper": ("custom", CURVE, False, "damper force table over the rate"),
    "friction": (NUM, NONNEG, False, "Coulomb friction level"),
    "friction_vs": (NUM, POS, False, "friction smoothing rate"),
    "upper_limit": (NUM, ANY, False, "jounce stop clearance (from the zero-force position)"),
    "upper_from_static": ("bool", None, False, "count upper_limit from the static position"),
    "lower_limit": (NUM, ANY, False, "rebound stop clearance"),
    "upper_rate": (NUM, NONNEG, False, "jounce stop rate"),
    "lower_rate": (NUM, NONNEG, False, "rebound stop rate"),
    "active": ("table", active_schema(), False, "an active actuator in parallel with the unit "
                                                "(components/active.py)"),
    "semi_active": ("table", semi_active_schema(CURVE), False,
                    "the damper's force set by a control law within an envelope "
                    "(components/semi_active.py)"),
    "source": ("str", None, False, "where the numbers come from"),
}, ranges={"k": (0.0, 1e10), "c": (0.0, 1e8), "friction": (0.0, 1e7),
           "friction_vs": (1e-6, 1e3), "upper_limit": (-10.0, 10.0),
           "lower_limit": (-10.0, 10.0), "upper_rate": (0.0, 1e11), "lower_rate": (0.0, 1e11)},
   check=_check_law, title="law tables (law, torsion, beam_law, a seat's law, a shock's law)",
   label="law table", name="law")

FAR = 10.0   # a stop placed beyond any travel until the static solution places it


def table(name, spec) -> Table:
    """A force table from a checked CURVE table."""
    return Table(name, spec["x"], spec["y"], spec.get("beyond", "extrapolate"),
                 spec.get("source", ""))


def unit_law(law: dict, prefix=None, references=None) -> UnitLaw:
    """UnitLaw from a checked LAW table. With upper_from_static the jounce clearance counts from
    the static position: the stop starts out of reach and the static solution moves it to the
    static deflection plus the clearance, the parameter `<prefix>_upper_clearance` (a
    reference, see vehicles.Vehicle.references)."""
    tables = {key: table(key, law[key]) for key in ("spring", "damper") if key in law}
    if "semi_active" in law:
        tables["semi_active"] = semi_active(law["semi_active"], table)
    if "active" in law:
        tables["active"] = Active(**{k: v for k, v in law["active"].items() if k != "source"})
    numbers = {k: v for k, v in law.items() if k not in
               ("spring", "damper", "source", "upper_from_static", "semi_active", "active")}
    if law.get("upper_from_static"):
        references.append((f"{prefix}_upper_limit", f"{prefix}_deflection", None,
                           f"{prefix}_upper_clearance"))
        numbers["upper_clearance"], numbers["upper_limit"] = numbers["upper_limit"], FAR
    return UnitLaw(**numbers, **tables)
