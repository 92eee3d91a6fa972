"""Ride- and shock-limiting speeds (thesis sec 1.2.3, 3.2; NRMM practice).

Ride-limiting speed: the speed at which the driver's average absorbed power reaches 6 W on a
rough course; shock-limiting speed: the speed at which the peak seat vertical acceleration
(25 Hz low-pass) over a discrete obstacle reaches 2.5 g; spine-limiting speed: the speed at
which ISO 2631-5's risk factor R of the crossing reaches SPINE_LIMIT_R for the default
exposure (ride/iso2631_5.py). The speed is a parameter, so every
evaluation reuses one compiled model.

The search (`speed_search`) first scans the speed range upwards at speeds at most SCAN_RATIO
apart until the metric reaches the limit, so that it takes the first crossing, not any one (a
shock metric need not rise monotonically with speed), then closes on it inside that bracket by
the Illinois variant of regula falsi on log(metric / limit). It is a generator of the speeds
it needs, deterministic in the values it is sent: `limiting_speed` runs it, `nrmm` runs many
side by side on a pool and replays finished ones from the runs its archive recorded. Every
evaluated speed is kept: the curve of the metric against speed is part of the answer.

Absorbed power is averaged over the stationary part of a ride run only (`RunPlan.window`):
from the moment the rear of the vehicle is on the course plus SETTLE_S, to the moment its front
leaves it (or STATIONARY_S later, on the long parametric courses of `nrmm`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import pipeline
from .errors import InputError
from .ride.absorbed_power import DEFAULT_FORM, response
from .ride.metrics import power_key

RIDE_LIMIT_W = 6.0
SHOCK_LIMIT_G = 2.5
# ISO 2631-5:2018's risk factor R for the default exposure (ride/iso2631_5.py: the record's
# conditions 8 h a day, 120 days a year for 20 years): 0.72 is its Table C.2's 10 % probability
# of a lumbar injury for a man (1.42: 50 %)
SPINE_LIMIT_R = 0.72
KINDS = {"ride": ("absorbed_power_w", RIDE_LIMIT_W), "shock": ("seat_peak_g", SHOCK_LIMIT_G),
         "spine": ("seat_r_factor", SPINE_LIMIT_R)}
HULL_METRICS = {"ride": "hull_absorbed_power_w", "shock": "hull_peak_g"}   # without a seat
RECORD_KINDS = ("shock", "spine")     # judged over the whole crossing, not a stationary window
TOP_SPEED_KMH = 180.0      # the hull's speed parameter's range (V <= 50 m/s), without max_speed_kmh
# After the vehicle's rear enters a rough course: the M113A1's slowest rigid-body modes (bounce
# 1.9 Hz at damping ratio 0.20, pitch 1.3 Hz at 0.27; `ridsim modes`) decay with time constants
# below 0.5 s, so the entry transient is under 2 % after 2 s.
SETTLE_S = 2.0
# The stationary window of a run on a long course: the mean square of a random response averaged
# over T with an effective bandwidth B has a relative standard error of about 1 / sqrt(B T); the
# absorbed-power-weighted seat response spans roughly 1-8 Hz (B ~ 4 Hz), so 25 s gives ~10 %,
# the size of the spread between course samples (docs/nrmm_m113a1.md).
STATIONARY_S = 25.0
SCAN_RATIO = 1.5           # neighbouring scan speeds at most this far apart
LOG_TOL = 0.005            # |log(metric / limit)| that ends a search: within 0.5 % of the limit
MAX_REFINEMENTS = 12


def criterion_limit(kind, limit=None) -> float:
    """The limit a search of `kind` judges: its criterion's (KINDS), or for the spine criterion
    `limit` where given (--r-limit); a limit given to another kind, or one that is not a
    positive R, is one line."""
    default = KINDS[kind][1]
    if limit is None:
        return default
    if kind != "spine":
        raise InputError(f"--r-limit is the spine criterion's limit; the {kind} limit is "
                         f"{default:g}")
    if not (math.isfinite(limit) and limit > 0):
        raise InputError(f"--r-limit must be a positive R, got {limit:g}")
    return float(limit)


@dataclass
class LimitingSpeed:
    kind: str
    metric: str
    limit: float
    speed_kmh: float | None        # None when the limit is not crossed inside the bracket
    note: str
    curve: list = field(default_factory=list)     # (speed km/h, metric value), in search order

    def as_dict(self):
        return {"kind": self.kind, "metric": self.metric, "limit": self.limit,
                "speed_kmh": self.speed_kmh, "note": self.note,
                "curve": [{"speed_kmh": v, self.metric: m} for v, m in self.curve]}


def scan_speeds(low, high, ratio=SCAN_RATIO) -> list[float]:
    """Geometric speeds from `low` to `high` (both included), neighbours at most `ratio` apart."""
    count = max(2, math.ceil(math.log(high / low) / math.log(ratio)) + 1)
    return [float(v) for v in np.geomspace(low, high, count)]


def speed_search(low, high, limit, tol_kmh=0.2, start=None, slope=None):
    """Generator of the search for the first speed in [low, high] km/h at which a metric reaches
    `limit`: it yields each speed to evaluate, is sent its metric value (None for a run that
    failed), and returns (speed or None, note).
    Deterministic in the values it is sent, so a search can be replayed from recorded runs.

    `start`: where the limit is expected (a neighbouring search's answer, `high` for one that
    stayed below): the search begins there and steps by HINT_RATIO towards the crossing, down
    while the metric is at or above the limit, up while below, so a limit near the hint takes
    a few runs instead of the scan from `low`. It finds the crossing next to the hint: where
    the metric crosses the limit more than once (a shock peak against speed need not rise
    monotonically), that is not always the first one the upward scan finds.

    `slope`: with `start`, d log(metric) / d log(speed) where the limit is expected (the
    spectral estimate's, spectral_start): the steps from the start are then Newton's on
    log(metric) against log(speed), the slope the secant's of the last two runs once there are
    two, aimed BEYOND past the limit so that the step brackets the crossing (_from_start)."""
    if start is not None:
        return (yield from _from_start(low, high, limit, tol_kmh, min(max(start, low), high),
                                       slope))
    speeds, values = scan_speeds(low, high), []
    for v in speeds:                     # upwards, one at a time: the runs past the crossing
        m = yield v                      # (the fastest and hardest) are not needed
        if m is None:
            return None, f"the run at {v:.2f} km/h failed"
        values.append(m)
        if m >= limit:
            break
    else:
        return None, f"stays below {limit:g} up to {high:g} km/h"
    if len(values) == 1:
        return None, f"exceeds {limit:g} already at {low:g} km/h"
    return (yield from _refine(speeds[len(values) - 2], values[-2], v, m, limit, tol_kmh))


def outcome(speed_kmh, note) -> str:
    """A search's outcome from its answer (speed_search's notes): "found", "above range" (the
    metric stayed below the limit up to the top), "below range" (it exceeded it at the
    bottom) or "failed"."""
    if speed_kmh is not None:
        return "found"
    if note.startswith("stays below"):
        return "above range"
    return "below range" if note.startswith("exceeds") else "failed"


HINT_RATIO = 1.2           # a hinted search's steps from its start towards the crossing
SPECTRAL_SPEEDS = 24       # the speeds a spectral start is estimated at, over the bracket
# A guided search's steps (_from_start with a slope): aimed 3 % past the limit in the metric (about 1 % in speed
# at the slope 2-3 of absorbed power against speed), so that a step whose slope is right
# brackets the crossing and the bracket is already near the tolerance; each step at most
# GUIDED_RATIO, the slope kept within GUIDED_SLOPES (a secant across the course's own
# irregularity can come out flat or negative: the previous slope is kept then).
BEYOND = 0.03
GUIDED_RATIO = 1.5
GUIDED_SLOPES = (0.5, 8.0)


def spectral_powers(linear, profile, bracket, absorbed_power=DEFAULT_FORM):
    """(speeds km/h, absorbed power W): the spectral estimate of the ride metric (ride/spectral.py:
    the StateSpace `linear` at static equilibrium through the profile's PSD; the driver's seat,
    or the hull c.g. without a seat) at the SPECTRAL_SPEEDS geometric speeds of the bracket."""
    from .ride.spectral import profile_psd, spectral_ride
    output = "seat_acc_y" if "seat_acc_y" in linear.outputs else "hull_acc_y"
    speeds = np.geomspace(*bracket, SPECTRAL_SPEEDS)
    psd = profile_psd(profile)
    return speeds, np.array([spectral_ride(linear, profile, v * pipeline.KMH, output, psd,
                                           absorbed_power)["absorbed_power_w"] for v in speeds])


def spectral_start(linear, profile, bracket, absorbed_power=DEFAULT_FORM) -> tuple[float, float]:
    """Where a ride limit on `profile` is expected, and the metric's slope there: the crossing
    (spectral_crossing) of the spectral estimate of the ride metric (spectral_powers). The
    estimate is linear (docs/spectral_vs_time.md: 0.7-2x the runs' absorbed power on LETE48),
    so it only says where a search begins and how it steps: the search itself runs the model."""
    return spectral_crossing(*spectral_powers(linear, profile, bracket, absorbed_power), bracket)


def spectral_crossing(speeds, power, bracket) -> tuple[float, float]:
    """(km/h, slope): the speed at which `power` (W, at the geometric `speeds` of the bracket)
    reaches RIDE_LIMIT_W, interpolated on log scales between the two speeds that enclose it,
    the bracket's end where it does not cross inside; and d log(power) / d log(speed) between
    those two speeds."""
    low, high = bracket
    above = np.flatnonzero(power >= RIDE_LIMIT_W)
    k = min(max(above[0] if above.size else speeds.size - 1, 1), speeds.size - 1)
    slope = math.log(power[k] / power[k - 1]) / math.log(speeds[k] / speeds[k - 1])
    if not above.size:
        return float(high), slope
    if above[0] == 0:
        return float(low), slope
    w = math.log(RIDE_LIMIT_W / power[k - 1]) / math.log(power[k] / power[k - 1])
    return float(speeds[k - 1] * (speeds[k] / speeds[k - 1]) ** w), slope


def _from_start(low, high, limit, tol_kmh, start, slope=None):
    """speed_search from `start` (see there): steps towards the crossing until two runs bracket
    it, then _refine. Without `slope` each step is x HINT_RATIO; with it, Newton's on
    log(metric) against log(speed), aimed BEYOND past the limit, the slope the secant's of the
    last two runs once there are two (and a run within LOG_TOL above the limit ends it)."""
    f = lambda value: math.log(max(value, 1e-300) / limit)
    v = start
    m = yield v
    if m is None:
        return None, f"the run at {v:.2f} km/h failed"
    if slope is not None:
        slope = min(max(slope, GUIDED_SLOPES[0]), GUIDED_SLOPES[1])
    while True:
        # at the limit or within LOG_TOL above it: found (just below it is not: the metric may
        # level off under the limit and never reach it, as on random:1in:2 from 57 to 64 km/h)
        if slope is not None and 0 <= f(m) <= LOG_TOL:
            return v, "found"
        if (m >= limit and v <= low) or (m < limit and v >= high):
            return None, (f"exceeds {limit:g} already at {low:g} km/h" if m >= limit
                          else f"stays below {limit:g} up to {high:g} km/h")
        if slope is None:
            ratio = 1 / HINT_RATIO if m >= limit else HINT_RATIO
        else:
            aim = -f(m) + (BEYOND if m < limit else -BEYOND)   # log(metric) to go, and past
            ratio = min(max(math.exp(aim / slope), 1 / GUIDED_RATIO), GUIDED_RATIO)
        u = min(max(v * ratio, low), high)
        n = yield u
        if n is None:
            return None, f"the run at {u:.2f} km/h failed"
        if (n >= limit) != (m >= limit):          # bracketed: below at the lower speed
            a, fa, b, fb = (u, n, v, m) if u < v else (v, m, u, n)
            return (yield from _refine(a, fa, b, fb, limit, tol_kmh))
        secant = (f(n) - f(m)) / math.log(u / v) if u != v else 0.0
        if slope is not None and GUIDED_SLOPES[0] <= secant <= GUIDED_SLOPES[1]:
            slope = secant
        v, m = u, n


def _refine(a, value_a, b, value_b, limit, tol_kmh):
    """Regula falsi (Illinois) on log(metric / limit) between a speed below the limit, a, and
    one at or above it, b."""
    f = lambda value: math.log(max(value, 1e-300) / limit)
    fa, fb = f(value_a), f(value_b)
    if fb <= LOG_TOL:
        return b, "found"
    side = 0
    for _ in range(MAX_REFINEMENTS):
        if b - a <= tol_kmh:
            break
        c = b - fb * (b - a) / (fb - fa)
        c = min(max(c, a + 0.01 * (b - a)), b - 0.01 * (b - a))
        value = yield c
        if value is None:
            return None, f"the run at {c:.2f} km/h failed"
        fc = f(value)
        if abs(fc) <= LOG_TOL:
            return c, "found"
        if fc > 0:                                 # the crossing lies in [a, c]
            b, fb = c, fc
            if side == 1:
                fa /= 2
            side = 1
        else:
            a, fa = c, fc
            if side == -1:
                fb /= 2
            side = -1
    return b - fb * (b - a) / (fb - fa), "found"


@dataclass
class RunPlan:
    """What one search's runs are: the metric, the limit, the bracket (clipped to the vehicle's
    speed range) and each run's duration and averaging window; from the vehicle file's spec and
    the course, without compiling."""
    kind: str
    metric: str
    limit: float
    bracket: tuple
    notes: list
    vehicle_length: float
    course_length: float
    t_end: float | None = None
    distance: float | None = None
    stationary_s: float | None = None

    @classmethod
    def make(cls, spec, profile, kind, bracket, t_end=None, distance_m=None, stationary_s=None,
             absorbed_power=DEFAULT_FORM, limit=None):
        """`absorbed_power`: the form a ride limit's absorbed power is taken by
        (ride.absorbed_power.FORMS); absorbed_power_w is the default form's. `limit`: the
        spine limit's R, where not SPINE_LIMIT_R (the other limits are the criteria's own)."""
        if kind not in KINDS:
            raise InputError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
        response(absorbed_power)                           # an unknown form: one line
        metric, limit = KINDS[kind][0], criterion_limit(kind, limit)
        notes = []
        seatless = spec["seat"]["type"] == "none"
        if seatless:
            if kind not in HULL_METRICS:
                raise InputError(f"the {kind} criterion ({metric}) is of the driver's seat, "
                                 "and this vehicle has none")
            metric = HULL_METRICS[kind]
            notes.append(f"no seat: {metric} at the hull c.g.")
        if kind == "ride" and absorbed_power != DEFAULT_FORM:
            metric = power_key(absorbed_power, hull=seatless)
        top = float(spec.get("max_speed_kmh", TOP_SPEED_KMH))
        if bracket[0] >= top:
            raise InputError(f"--bracket {bracket[0]:g} km/h is at or beyond the vehicle's speed "
                             f"range (up to {top:g} km/h)")
        if bracket[1] > top:
            notes.append(f"bracket clipped to the vehicle's speed range, {top:g} km/h")
            bracket = (bracket[0], top)
        length = spec["hull"]["front"] - spec["hull"]["rear"]
        plan = cls(kind, metric, limit, tuple(map(float, bracket)), notes, length,
                   profile.length, t_end, distance_m, stationary_s)
        crossing = profile.length + length
        if kind == "ride":
            for v_kmh in bracket:                     # the slowest and fastest runs fit
                plan.window(v_kmh)
        elif t_end is not None and t_end * bracket[0] * pipeline.KMH < crossing:
            notes.append(f"t_end {t_end:g} s covers {t_end * bracket[0] * pipeline.KMH:.1f} m "
                         f"of the {crossing:.1f} m crossing at {bracket[0]:g} km/h: the metric "
                         "is of that part only")
        elif distance_m is not None and distance_m < crossing:
            notes.append(f"runs cover {distance_m:.1f} m of the {crossing:.1f} m crossing")
        return plan

    def window(self, v_kmh) -> tuple[float, tuple | None]:
        """(t_end, averaging window or None) of the run at `v_kmh`. A shock run covers the
        crossing (course and vehicle length) and a second; a ride run ends where its
        stationary window does."""
        speed = v_kmh * pipeline.KMH
        if self.kind in RECORD_KINDS:
            distance = self.distance or self.course_length + self.vehicle_length
            return (self.t_end or distance / speed + 1.0), None
        start = self.vehicle_length / speed + SETTLE_S
        stop = (self.t_end if self.t_end is not None
                else start + self.stationary_s if self.stationary_s is not None
                else self.course_length / speed)
        if stop < start + 0.5:
            raise InputError(f"a ride run at {v_kmh:g} km/h has no stationary part: the "
                             f"vehicle is on the whole course from {start:.1f} s (its rear "
                             f"in, {SETTLE_S:g} s to settle), the run ends at {stop:.1f} s")
        if self.stationary_s is not None and stop * speed > self.course_length:
            raise InputError(f"the course ({self.course_length:.0f} m) is shorter than a "
                             f"stationary run at {v_kmh:g} km/h ({stop * speed:.0f} m)")
        return stop, (start, stop)


def limiting_speed(vehicle, course, kind="shock", bracket=(5.0, 60.0), t_end=None,
                   distance_m=None, tol_kmh=0.2, model=None, wheel=None, track=None, seed=None,
                   progress=None, stationary_s=None, absorbed_power=DEFAULT_FORM,
                   overrides=None, start_kmh="spectral", limit=None):
    """The first speed in `bracket` (km/h) at which the metric of `kind` reaches its limit.

    A shock run covers the whole crossing at the speed being tried (the course's length plus
    the vehicle's, plus a second to settle), or lasts `t_end` seconds, or covers `distance_m`,
    and the note says when that is less than the crossing; a ride run's absorbed power is of its
    stationary part (RunPlan.window). The bracket is clipped to the vehicle's speed range
    (max_speed_kmh). A vehicle without a seat is judged at the hull c.g. (hull_peak_g,
    hull_absorbed_power_w), and the note says so. `seed`: the sample of a synthetic random
    course. `progress(speed_kmh, value)` is told of every run. `absorbed_power`: the form of
    a ride limit's absorbed power (RunPlan.make). `overrides`: {parameter: value} (SI).
    `start_kmh`: where the search begins (speed_search's `start`): a speed; "spectral", a ride
    search at the spectral estimate of its limit, stepping by its slope (spectral_start), and
    a shock search from the bracket's bottom; None, the scan from the bottom. `limit`: a spine
    search's R (RunPlan.make)."""
    prepared = pipeline.prepare(vehicle, course, model=model, wheel=wheel, track=track,
                                speed_kmh=bracket[0], overrides=overrides, seed=seed)
    plan = RunPlan.make(prepared.vehicle.spec, prepared.course, kind, bracket, t_end,
                        distance_m, stationary_s, absorbed_power, limit)
    curve = []

    def evaluate(v_kmh):
        value = float(run_at(prepared, plan, v_kmh)[plan.metric])
        curve.append((float(v_kmh), value))
        if progress is not None:
            progress(float(v_kmh), value)
        return value

    slope = None
    if start_kmh == "spectral":
        start_kmh, slope = (spectral_start(pipeline.linearize(prepared), prepared.course,
                                           plan.bracket, absorbed_power)
                            if kind == "ride" else (None, None))
    speed, note = drive(speed_search(*plan.bracket, plan.limit, tol_kmh, start_kmh, slope),
                        evaluate)
    return LimitingSpeed(kind, plan.metric, plan.limit, speed, "; ".join([note, *plan.notes]),
                         curve)


def run_at(prepared, plan: RunPlan, v_kmh) -> dict:
    """The metrics of the run at `v_kmh` of `plan`. Every speed starts from the set-up
    `simulate` starts from: the equilibrium writes the parameters it finds (targets,
    references, switches) into case.p, so each run takes a copy."""
    case = replace(prepared, p=prepared.p.copy())
    case.p[prepared.model.parameters.names.index("V")] = v_kmh * pipeline.KMH
    t_end, window = plan.window(v_kmh)
    return pipeline.run(case, t_end, window=window, metrics_only=True)[3]


def drive(search, evaluate):
    """Run a speed_search generator to its end, evaluating each speed it asks for in turn."""
    try:
        speed = next(search)
        while True:
            speed = search.send(evaluate(speed))
    except StopIteration as done:
        return done.value


@dataclass
class LimitingSpeeds:
    """The limiting speed on several samples (seeds) of a synthetic random course."""

    by_seed: dict                  # seed -> LimitingSpeed

    @property
    def found(self) -> list[float]:
        return [r.speed_kmh for r in self.by_seed.values() if r.speed_kmh is not None]

    def as_dict(self):
        found = self.found
        summary = ({"mean_kmh": float(np.mean(found)), "std_kmh": float(np.std(found, ddof=1))
                    if len(found) > 1 else 0.0, "min_kmh": min(found), "max_kmh": max(found)}
                   if found else {})
        first = next(iter(self.by_seed.values()))
        return {"kind": first.kind, "metric": first.metric, "limit": first.limit,
                "speed_kmh": summary.get("mean_kmh"),          # the mean over the samples
                "seeds": list(self.by_seed), "found": len(found), **summary,
                "by_seed": {str(seed): r.as_dict() for seed, r in self.by_seed.items()}}


def limiting_speeds(vehicle, course, seeds, **options) -> LimitingSpeeds:
    """`limiting_speed` on each seed of a synthetic random course (every seed on the
    variant's one compiled model: the course is run-time data)."""
    return LimitingSpeeds({int(seed): limiting_speed(vehicle, course, seed=int(seed), **options)
                           for seed in seeds})
