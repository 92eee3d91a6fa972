"""Active actuator in parallel with a suspension unit, and the state feedback that commands it
(the thesis's sec 7.3: "active and semi-active controls ... in conjunction with the
suspension model").

Actuator. A force f on the unit's deflection (compression positive: f > 0 pushes the hull up
and the wheel down), a first-order state that follows the demand u through its bandwidth, its
force limit and its rate limit:

    f' = R sat((2 pi f_b) (F sat(u / F) - f) / R),     sat(x) = tanh(x),

with f_b `bandwidth_hz`, F `force_limit_n`, R `rate_limit_n_s`. Both saturations have unit
slope at 0, so about the static equilibrium (u = f = 0) the linearisation is exactly the
actuator's first-order lag f' = 2 pi f_b (u - f), which is the plant `ridsim control design`
designs on; the run meets the limits as they are. Its demand is u = `<unit>_act_demand` (a
parameter: an open-loop offset, 0 by default) plus the feedback's part.

Feedback (a MODEL's `control` table): u = -K (x - x_ref - S z) for the gain K of a file
(.npz, .mat, or the .toml `ridsim control design` writes) over named states of the linearised
model (the coordinates, their rates `<name>_d`, the first-order states) or named outputs (an
output feedback: any output is a sensor, the seat's acceleration, a unit's deflection), x_ref
the static equilibrium (an output's: its static value): each coordinate's reference is a parameter that the static solution sets to the
coordinate's value there (the vehicle's references), with the feedback off (`control_setup`
1) while it settles; the rates' references are 0. So the closed loop rests where the open one
does, and its linearisation is A - B K. With the file's terrain reference (S, and the contacts
it names), z is the terrain's elevation under those contacts and S z the configuration the
vehicle would rest in on it (the linearisation's quasi-static response, -A^-1 B_z): the
feedback acts on the departure from resting on the ground below, not from resting on flat
ground, as a quarter car's LQR acts on suspension and tyre deflections rather than on
absolute heights. It assumes the elevation under each contact is known to the controller (a
terrain sensor, or the contacts' deflections measured). The look-ups take the contacts'
elevation inputs too (core Model.echoes), so the closed loop's linearisation sees them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import InputError
from ..schema import NUM, POS, Custom, Schema, json_schema
from .sensors import schema as sensor_schema
from .sensors import sensed, sensor_options


@dataclass
class Active:
    """An actuator's limits (module docstring)."""

    bandwidth_hz: float = 5.0
    force_limit_n: float = 1.0e4
    rate_limit_n_s: float = 1.0e6

    def force(self, model, prefix, doc, rate):
        """The actuator's force state, declared with its parameters `<prefix>_act_*`, its demand
        (model.demands: the feedback adds to it) and the outputs `<prefix>_actuator_*`."""
        def p(name, value, unit, low, high, text):
            return model.parameter(f"{prefix}_act_{name}", value, unit, low, high,
                                   f"{doc}: active actuator {text}")
        bandwidth = p("bandwidth", self.bandwidth_hz, "Hz", 0.01, 1000.0, "bandwidth")
        limit = p("force_limit", self.force_limit_n, "N", 1.0, 1e8, "force limit")
        rate_limit = p("rate_limit", self.rate_limit_n_s, "N/s", 1.0, 1e12, "rate limit")
        demand = p("demand", 0.0, "N", -1e8, 1e8, "open-loop demand (the feedback adds to it)")
        state = model.state(f"{prefix}_actuator", "N", prefix, f"{doc}: active actuator force")
        model.demands[state.name] = demand
        limited = limit * ca.tanh(demand / limit)
        model.rate(state, rate_limit * ca.tanh(2 * math.pi * bandwidth * (limited - state.q)
                                               / rate_limit))
        # the state approaches the limit from below; a loose tolerance can overshoot it by a
        # per cent (measured at rtol 1e-3), which the applied force does not follow
        force = ca.fmin(ca.fmax(state.q, -limit), limit)
        model.output(f"{prefix}_actuator_force", force, "N",
                     f"{doc}: active actuator force (compression positive)")
        model.output(f"{prefix}_actuator_power", force * rate, "W",
                     f"{doc}: power the actuator takes from the unit's motion (negative: "
                     "it drives it)")
        model.output(f"{prefix}_actuator_command", 0.5 + 0.5 * force / limit, "-",
                     f"{doc}: the actuator's force over its limit, mapped to [0, 1]")
        model.output(f"{prefix}_actuator_demand", demand, "N", f"{doc}: the demand u")
        return force


def schema() -> Schema:
    """The `active` table of a law (unit_law.LAW)."""
    return Schema({
        "bandwidth_hz": (NUM, POS, False, "the actuator's bandwidth, Hz (default 5)"),
        "force_limit_n": (NUM, POS, False, "its force limit, N (default 10 000)"),
        "rate_limit_n_s": (NUM, POS, False, "its rate limit, N/s (default 1e6)"),
        "source": ("str", None, False, "where the numbers come from"),
    }, ranges={"bandwidth_hz": (0.01, 1000.0), "force_limit_n": (1.0, 1e8),
               "rate_limit_n_s": (1.0, 1e12)},
       title="active tables (a law's active actuator in parallel)", label="active table",
       name="active")


SENSOR = sensor_schema()


def _check_sensors(check, where, sensors):
    if not isinstance(sensors, dict):
        check.fail(where, "must be a table { SIGNAL = { delay_s, noise_rms, ... }, ... }")
    for signal, table in sensors.items():
        check.table(f"{where}.{signal}", table, SENSOR)


CONTROL = Schema({
    "gain": ("str", None, True, "the gain file (.npz, .mat or .toml: K, states, actuators), "
                                "relative to the vehicle file; `ridsim control design` writes "
                                "one"),
    "sensors": ("custom", Custom(_check_sensors, "table of sensor tables", "sensors",
                                 {"type": "object", "additionalProperties": json_schema(SENSOR)}),
                False, "what the feedback reads of its signals: { SIGNAL = { delay_s, "
                       "noise_rms, noise_hz, seed } } by the gain's state or output names "
                       "(components/sensors.py)"),
    "source": ("str", None, False, "where the gain comes from"),
}, title="control tables (a MODEL's state feedback)", label="control table", name="control")


def read_gain(path) -> dict:
    """{K: (actuators x states), states: [...], actuators: [...]} from a gain file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"control gain {path}: no such file")
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as stored:
                data = {k: stored[k] for k in stored.files}
            gain = {k: data[k] for k in ("K", "states", "actuators")}
        elif path.suffix == ".mat":
            import scipy.io
            data = scipy.io.loadmat(path)
            gain = {"K": data["K"], "states": [str(s).strip() for s in np.ravel(data["states"])],
                    "actuators": [str(s).strip() for s in np.ravel(data["actuators"])]}
        elif path.suffix == ".toml":
            import tomllib
            data = tomllib.loads(path.read_text())
            gain = {k: data[k] for k in ("K", "states", "actuators")}
        else:
            raise InputError(f"control gain {path}: the file must end in .npz, .mat or .toml")
    except KeyError as missing:
        raise InputError(f"control gain {path}: no {missing} in it (K, states, actuators)") \
            from None
    except InputError:
        raise
    except Exception as error:
        raise InputError(f"control gain {path}: cannot be read ({type(error).__name__}: "
                         f"{str(error).splitlines()[0] if str(error) else ''})") from None
    K = np.atleast_2d(np.asarray(gain["K"], dtype=float))
    states = [str(s) for s in gain["states"]]
    actuators = [str(a) for a in gain["actuators"]]
    if K.shape != (len(actuators), len(states)):
        raise InputError(f"control gain {path}: K is {K.shape[0]} x {K.shape[1]}, but it names "
                         f"{len(actuators)} actuators and {len(states)} states")
    if not np.all(np.isfinite(K)):
        raise InputError(f"control gain {path}: K has non-finite entries")
    gain = {"K": K, "states": states, "actuators": actuators, **terrain_reference(path, data)}
    if gain.get("S") is not None and gain["S"].shape != (len(states), len(gain["terrain"])):
        raise InputError(f"control gain {path}: S must be states x terrain contacts, "
                         f"{len(states)} x {len(gain['terrain'])}")
    return gain


def terrain_reference(path, data) -> dict:
    """The gain file's optional terrain reference: {S, terrain} or {}."""
    if ("S" in data) != ("terrain" in data):
        raise InputError(f"control gain {path}: a terrain reference needs both S and terrain")
    if "S" not in data:
        return {}
    S = np.atleast_2d(np.asarray(data["S"], dtype=float))
    if not np.all(np.isfinite(S)):
        raise InputError(f"control gain {path}: S has non-finite entries")
    return {"S": S, "terrain": [str(name).strip() for name in np.ravel(data["terrain"])]}


def state_feedback(model, gain: dict, references: list, where: str, course=None,
                   sensors=None):
    """u = -K (x - x_ref - S z) added to each actuator's demand (module docstring); x_ref's
    parameters join `references` (set from the static position, feedback off meanwhile); z,
    with the gain's terrain reference, is `course`'s elevation under its contacts; `sensors`:
    {signal: sensor table}, the delay and noise of what the feedback reads of it."""
    from ..core.parameters import unknown_name_message
    coordinates = {c.name: c for c in model.coordinates}
    symbols = {}
    for name in gain["states"]:
        if name in coordinates:
            symbols[name] = coordinates[name].q
        elif name.endswith("_d") and name[:-2] in coordinates \
                and not coordinates[name[:-2]].first_order:
            symbols[name] = coordinates[name[:-2]].qd
        elif name in model.outputs:            # output feedback: a named output as a sensor
            symbols[name] = model.outputs[name].expr
        else:
            raise InputError(f"{where}: the gain's state " + unknown_name_message(
                "state or output", name,
                [*coordinates, *(f"{c}_d" for c in coordinates), *model.outputs]))
    for name in gain["actuators"]:
        if name not in model.demands:
            raise InputError(f"{where}: the gain's actuator " + unknown_name_message(
                "actuator", name, list(model.demands)))
    for name in sensors or {}:
        if name not in symbols:
            raise InputError(f"{where}: sensors: " + unknown_name_message(
                "signal of the gain", name, list(symbols)))
    setup = model.parameter("control_setup", 0.0, "-", 0.0, 1.0,
                            "1 while setting up: the feedback off")
    def unit_of(name):
        if name in coordinates:
            return coordinates[name].unit
        return model.outputs[name].unit if name in model.outputs \
            else f"{coordinates[name[:-2]].unit}/s"

    deviation = []
    for name, symbol in symbols.items():
        unit = unit_of(name)
        reading = (sensed(model, f"control_{name}", symbol, unit, f"feedback: {name}",
                          **sensor_options(sensors[name]))
                   if sensors and name in sensors else symbol)
        if name in coordinates or name in model.outputs:
            reference = model.parameter(f"control_ref_{name}", 0.0, unit, -1e9, 1e9,
                                        f"feedback: {name} at the static equilibrium (set by "
                                        "the static solution)")
            source = name
            if name in coordinates:
                source = f"control_{name}"
                model.output(source, symbol, unit, f"feedback: {name}, the reference's source")
            references.append((f"control_ref_{name}", source, "control_setup", 0.0))
            deviation.append(reading - reference)
        else:                                  # a coordinate's rate: 0 at rest
            deviation.append(reading)
    deviation = ca.vertcat(*deviation)
    if gain.get("S") is not None:
        deviation = deviation - ca.mtimes(ca.DM(gain["S"]), _terrain_under(model, gain,
                                                                          course, where))
    feedback = -ca.mtimes(ca.DM(gain["K"]), deviation) * (1 - setup)
    for k, name in enumerate(gain["actuators"]):
        # the actuator's demand parameter stands in its rate and outputs: add the feedback
        demand = model.demands[name]
        total = demand + feedback[k]
        model.rates[name] = ca.substitute(model.rates[name], demand, total)
        for output in model.outputs.values():
            if ca.depends_on(output.expr, demand):
                output.expr = ca.substitute(output.expr, demand, total)


def _terrain_under(model, gain, course, where) -> ca.SX:
    """The course's elevation under each contact the gain's terrain reference names, each a
    call that the contact's elevation input also shifts (Model.echoes)."""
    from ..core import never_inlined
    from ..core.parameters import unknown_name_message
    from .terrain import terrain_key
    entries = {entry.name: entry for entry in model.inputs}
    course.install()
    x, offset, rate = ca.SX.sym("x"), ca.SX.sym("offset"), ca.SX.sym("offset_rate")
    name = f"terrain_reference_{terrain_key(course)}"
    look_up = _LOOK_UPS.get(name) or _LOOK_UPS.setdefault(name, never_inlined(
        name, [x, offset, rate], [course.height(x) + offset + 0 * rate]))
    heights = []
    for contact in gain["terrain"]:
        if contact not in entries:
            raise InputError(f"{where}: the gain's terrain reference " + unknown_name_message(
                "contact", contact, list(entries)))
        entry = entries[contact]
        centre = model.calls[entry.call].args[entry.arg]
        height, = model.call(look_up, centre[0], 0, 0)
        model.call_input(contact, entry.unit, 1, 2, 0, sign=1.0, echo=True)
        heights.append(height)
    return ca.vertcat(*heights)


_LOOK_UPS: dict = {}
