"""Semi-active damper: a unit's damper whose force a control law sets within the passive
damper's envelope (the thesis's sec 7.3 asks for "active and semi-active controls ... in
conjunction with the suspension model"; its sec 1.1 cites the field's variable-damping units).

Envelope. With P(v) the unit's own passive damping force at the unit's rate v (its `c` and
`damper` table: Fig 3.17 on the M113A1), the valve fully open gives F_min(v) = min_scale P(v)
and fully closed F_max(v) = max_scale P(v); or the file gives F_min and F_max as force tables
(`min`, `max`, from a unit's data). A valve opening s in [0, 1] gives

    f = F_min(v) + s (F_max(v) - F_min(v)),

so the force lies between the two curves at every rate whatever the law asks: a semi-active
damper only dissipates (f v >= 0 where the curves do).

Valve. s follows the law's command u in [0, 1] with a first-order lag, s' = (u - s) / lag_s
(a kernel first-order state, core Model.state); lag_s = 0 takes the command at once.

Laws (Karnopp's), all on the vertical velocities of the unit's two ends, v_b of its upper end
(the hull's; a seat unit's seat) and v_w of its lower end (the wheel's, the arm's; a seat
unit's base), and its compression rate v (jounce positive; f > 0 pushes the upper end up and
the lower end down):
  skyhook     the force a damper to the sky would put on the hull, f* = -c_sky v_b;
  groundhook  the force a damper to the ground would put on the wheel, f* = c_ground v_w;
  hybrid      f* = alpha (-c_sky v_b) + (1 - alpha) c_ground v_w;
  fixed       u = command (a constant opening: the passive bounds, and anything between).
  mode "continuous": u = sat((f* - F_min) / (F_max - F_min)), the opening that gives f* where
  the envelope holds it, the nearest bound where it does not (f* of the wrong sign for the
  rate, which no damper gives, is F_min); mode "on-off": u = 1 where f* v > 0 (f* is a force
  a damper can give), else 0.
Smoothing (the run is one integration with exact Jacobians, so no law switches): sat is
softplus(r) - softplus(r - 1) with softplus(x) = w log(1 + e^(x/w)), w = `width`, which lies
in (0, 1) and is the clip within w of its corners; the on-off switch is
(1 + tanh(f* v / switch_width)) / 2; the division by F_max - F_min is regularised by
DIVISION_FLOOR_N. Sensors: an optional delay and noise on v_b and v_w (components/sensors.py:
a first-order Pade delay, a band-limited deterministic noise).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..errors import InputError
from ..schema import NONNEG, NUM, POS, Schema
from .forces import Table
from .sensors import sensed

LAWS = ("skyhook", "groundhook", "hybrid", "fixed")
MODES = ("continuous", "on-off")
DIVISION_FLOOR_N = 1.0        # N: regularises u's division where the envelope closes (v = 0)


@dataclass
class SemiActive:
    """A semi-active damper's law and envelope (module docstring)."""

    control: str
    mode: str = "continuous"
    c_sky: float = 0.0
    c_ground: float = 0.0
    alpha: float = 0.5
    command: float = 0.5
    min_scale: float = 0.2
    max_scale: float = 2.0
    minimum: Table | None = None
    maximum: Table | None = None
    lag_s: float = 0.01
    delay_s: float = 0.0
    noise_rms: float = 0.0
    noise_hz: float = 50.0
    seed: int = 0
    width: float = 0.02
    switch_width: float = 1.0

    def force(self, model, prefix, doc, rate, passive, ends):
        """The controlled force at the unit's compression rate `rate`; `passive`: its passive
        damping force there (the envelope's scale), `ends`: (hull end, wheel end) points.
        Declares the valve and delay states, the parameters `<prefix>_sa_*` and the outputs
        `<prefix>_actuator_*` (ride.metrics' actuator metrics)."""
        def p(name, value, unit, low, high, text):
            return model.parameter(f"{prefix}_sa_{name}", value, unit, low, high, f"{doc}: {text}")
        if self.minimum is None:
            low_scale = p("min_scale", self.min_scale, "-", 0.0, 100.0,
                          "semi-active envelope: valve open, times the passive damper")
            high_scale = p("max_scale", self.max_scale, "-", 0.0, 100.0,
                           "semi-active envelope: valve closed, times the passive damper")
            F_min, F_max = low_scale * passive, high_scale * passive
        else:
            F_min, F_max = self.minimum(rate), self.maximum(rate)
        # the sensors the law reads (a fixed opening reads none)
        needs = {"skyhook": ("hull",), "groundhook": ("wheel",), "hybrid": ("hull", "wheel"),
                 "fixed": ()}[self.control]
        if needs and ends is None:
            raise InputError(f"semi_active control {self.control!r} needs the unit's hull and "
                             "wheel ends (a rectilinear unit or a station's vertical unit)")
        readings = {name: sensed(model, f"{prefix}_{name}", model.velocity(point)[1], "m/s",
                                 f"{doc}: the {name} end's vertical velocity", self.delay_s,
                                 self.noise_rms, self.noise_hz, self.seed)
                    for name, point in zip(("hull", "wheel"), ends or ()) if name in needs}
        command = self._command(model, p, rate, F_min, F_max, readings.get("hull"),
                                readings.get("wheel"))
        if self.lag_s > 0:
            lag = p("lag", self.lag_s, "s", 1e-4, 10.0, "semi-active valve time constant")
            valve = model.state(f"{prefix}_valve", "-", prefix, f"{doc}: semi-active valve "
                                "opening (0 open: F_min, 1 closed: F_max)")
            model.rate(valve, (command - valve.q) / lag)
            opening = valve.q
        else:
            opening = command
        held = ca.fmin(ca.fmax(opening, 0), 1)        # the envelope whatever the integrator did
        force = F_min + held * (F_max - F_min)
        model.output(f"{prefix}_actuator_force", force, "N",
                     f"{doc}: semi-active damper force (compression positive)")
        model.output(f"{prefix}_actuator_power", force * rate, "W",
                     f"{doc}: power the semi-active damper dissipates")
        model.output(f"{prefix}_actuator_command", command, "-",
                     f"{doc}: the control law's valve command")
        model.output(f"{prefix}_actuator_envelope_min", F_min, "N", f"{doc}: F_min at the rate")
        model.output(f"{prefix}_actuator_envelope_max", F_max, "N", f"{doc}: F_max at the rate")
        return force

    def _command(self, model, p, rate, F_min, F_max, v_b, v_w):
        if self.control == "fixed":
            return p("command", self.command, "-", 0.0, 1.0, "semi-active fixed valve opening")
        desired = ca.SX(0)
        if self.control in ("skyhook", "hybrid"):
            c_sky = p("c_sky", self.c_sky, "N s/m", 0.0, 1e7, "skyhook damping rate")
            desired = -c_sky * v_b
        if self.control in ("groundhook", "hybrid"):
            c_ground = p("c_ground", self.c_ground, "N s/m", 0.0, 1e7, "groundhook damping rate")
            groundhook = c_ground * v_w
            if self.control == "hybrid":
                alpha = p("alpha", self.alpha, "-", 0.0, 1.0, "hybrid: skyhook's share")
                desired = alpha * desired + (1 - alpha) * groundhook
            else:
                desired = groundhook
        if self.mode == "on-off":
            switch = p("switch_width", self.switch_width, "W", 1e-6, 1e6,
                       "on-off law: smoothing width of the switch on f* v")
            return 0.5 * (1 + ca.tanh(desired * rate / switch))
        width = p("width", self.width, "-", 1e-6, 0.5,
                  "continuous law: smoothing width of the command's clip to [0, 1]")
        span = F_max - F_min
        ratio = (desired - F_min) * span / (span ** 2 + DIVISION_FLOOR_N ** 2)
        return softplus(ratio, width) - softplus(ratio - 1, width)


def softplus(x, width):
    """width log(1 + e^(x/width)), written so that neither branch overflows."""
    return ca.fmax(x, 0) + width * ca.log(1 + ca.exp(-ca.fabs(x) / width))


def _check(check, where, spec):
    control = spec["control"]
    needs = {"skyhook": ("c_sky",), "groundhook": ("c_ground",), "hybrid": ("c_sky", "c_ground"),
             "fixed": ("command",)}[control]
    for key in needs:
        if key not in spec:
            check.fail(f"{where}.{key}", f"missing (control {control!r} needs it)")
    if ("min" in spec) != ("max" in spec):
        check.fail(where, "give both min and max force tables, or neither (then min_scale and "
                          "max_scale of the unit's damper)")
    if "min" in spec and ("min_scale" in spec or "max_scale" in spec):
        check.fail(where, "min/max tables and min_scale/max_scale both given: one envelope")
    if spec.get("min_scale", 0.2) > spec.get("max_scale", 2.0):
        check.fail(f"{where}.min_scale", "must not exceed max_scale (the valve open gives the "
                                         "lower force)")
    if control == "fixed" and spec.get("mode", "continuous") != "continuous":
        check.fail(f"{where}.mode", "a fixed opening has no mode")


def schema(curve) -> Schema:
    """The `semi_active` table of a law (unit_law.LAW), `curve` a force table's kind."""
    return Schema({
        "control": ("str", LAWS, True, "control law: skyhook, groundhook, hybrid or fixed"),
        "mode": ("str", MODES, False, "continuous (default) or on-off"),
        "c_sky": (NUM, NONNEG, False, "skyhook damping rate, N s/m"),
        "c_ground": (NUM, NONNEG, False, "groundhook damping rate, N s/m"),
        "alpha": (NUM, NONNEG, False, "hybrid: skyhook's share, 0-1 (default 0.5)"),
        "command": (NUM, NONNEG, False, "fixed: the valve opening, 0 (F_min) to 1 (F_max)"),
        "min_scale": (NUM, NONNEG, False, "F_min = min_scale x the unit's passive damper "
                                          "(default 0.2)"),
        "max_scale": (NUM, POS, False, "F_max = max_scale x the unit's passive damper "
                                       "(default 2.0)"),
        "min": ("custom", curve, False, "F_min force table over the rate, instead of min_scale"),
        "max": ("custom", curve, False, "F_max force table over the rate, instead of max_scale"),
        "lag_s": (NUM, NONNEG, False, "valve time constant, s (default 0.01; 0: none)"),
        "delay_s": (NUM, NONNEG, False, "the velocity sensors' delay, s (default 0)"),
        "noise_rms": (NUM, NONNEG, False, "the velocity sensors' noise rms, m/s (default 0; "
                                          "components/sensors.py)"),
        "noise_hz": (NUM, POS, False, "the noise's band, Hz (default 50)"),
        "seed": (NUM, NONNEG, False, "the noise's sample (default 0)"),
        "width": (NUM, POS, False, "continuous law's clip smoothing, command units "
                                   "(default 0.02)"),
        "switch_width": (NUM, POS, False, "on-off law's switch smoothing on f* v, W "
                                          "(default 1)"),
        "source": ("str", None, False, "where the numbers come from"),
    }, ranges={"c_sky": (0.0, 1e7), "c_ground": (0.0, 1e7), "alpha": (0.0, 1.0),
               "command": (0.0, 1.0), "min_scale": (0.0, 100.0), "max_scale": (0.0, 100.0),
               "lag_s": (0.0, 10.0), "delay_s": (0.0, 1.0), "noise_rms": (0.0, 100.0),
               "noise_hz": (0.1, 1e4), "seed": (0, 2 ** 31), "width": (1e-6, 0.5),
               "switch_width": (1e-6, 1e6)},
       check=_check, title="semi_active tables (a law's semi-active damper)",
       label="semi_active table", name="semi_active")


def semi_active(spec: dict, table) -> SemiActive:
    """SemiActive from a checked `semi_active` table; `table(name, curve)` builds a force
    table."""
    numbers = {k: v for k, v in spec.items() if k not in ("min", "max", "source")}
    curves = ({"minimum": table("semi_active_min", spec["min"]),
               "maximum": table("semi_active_max", spec["max"])} if "min" in spec else {})
    return SemiActive(**numbers, **curves)
