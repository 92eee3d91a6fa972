"""Ride- and shock-limiting speeds (thesis sec 1.2.3, 3.2; NRMM practice).

Ride-limiting speed: the speed at which the driver's average absorbed power reaches 6 W on a
rough course; shock-limiting speed: the speed at which the peak seat vertical acceleration
(25 Hz low-pass) over a discrete obstacle reaches 2.5 g. Found by a bracketed search over speed
(Brent's method on metric(v) - limit) with every evaluated speed kept: the curve of the metric
against speed is part of the answer. The speed is a parameter, so every evaluation reuses one
compiled model.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq

from . import pipeline
from .errors import InputError

RIDE_LIMIT_W = 6.0
SHOCK_LIMIT_G = 2.5
KINDS = {"ride": ("absorbed_power_w", RIDE_LIMIT_W), "shock": ("seat_peak_g", SHOCK_LIMIT_G)}
HULL_METRICS = {"ride": "hull_absorbed_power_w", "shock": "hull_peak_g"}   # without a seat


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


def limiting_speed(vehicle, course, kind="shock", bracket=(5.0, 60.0), t_end=None,
                   distance_m=None, tol_kmh=0.2, model=None, wheel=None, track=None, seed=None,
                   progress=None):
    """The speed in `bracket` (km/h) at which the metric of `kind` reaches its limit.

    Each run covers the whole crossing at the speed being tried: the course's length plus the
    vehicle's (hull front to rear), plus a second to settle; or lasts `t_end` seconds, or covers
    `distance_m`, and the note says when that is less than the crossing. The bracket is clipped
    to the vehicle's speed range (the speed parameter's). A vehicle without a seat is judged at
    the hull c.g. (hull_peak_g, hull_absorbed_power_w), and the note says so. `seed`: the
    sample of a synthetic random course. `progress(speed_kmh, value)` is told of every run."""
    metric, limit = KINDS[kind]
    prepared = pipeline.prepare(vehicle, course, model=model, wheel=wheel, track=track,
                                speed_kmh=bracket[0], seed=seed)
    notes = []
    if "seat_acc_y" not in prepared.model.output_names:
        metric = HULL_METRICS[kind]
        notes.append(f"no seat: {metric} at the hull c.g.")
    top = prepared.model.parameters["V"].upper / pipeline.KMH
    if bracket[0] >= top:
        raise InputError(f"--bracket {bracket[0]:g} km/h is at or beyond the vehicle's speed "
                         f"range (up to {top:g} km/h)")
    if bracket[1] > top:
        notes.append(f"bracket clipped to the vehicle's speed range, {top:g} km/h")
        bracket = (bracket[0], top)
    speed_index = prepared.model.parameters.names.index("V")
    hull = prepared.vehicle.spec["hull"]
    crossing = prepared.course.length + hull["front"] - hull["rear"]
    distance = distance_m or crossing
    if t_end is not None and t_end * bracket[0] * pipeline.KMH < crossing:
        notes.append(f"t_end {t_end:g} s covers {t_end * bracket[0] * pipeline.KMH:.1f} m of "
                     f"the {crossing:.1f} m crossing at {bracket[0]:g} km/h: the metric is of "
                     "that part only")
    elif distance < crossing:
        notes.append(f"runs cover {distance:.1f} m of the {crossing:.1f} m crossing")
    curve, seen = [], {}

    def miss(v_kmh):
        if v_kmh not in seen:                    # brentq asks for the bracket's ends again
            # every speed starts from the set-up `simulate` starts from: the equilibrium
            # writes the parameters it finds (targets, references, switches) into case.p
            case = replace(prepared, p=prepared.p.copy())
            case.p[speed_index] = v_kmh * pipeline.KMH
            window = t_end or distance / (v_kmh * pipeline.KMH) + 1.0
            seen[v_kmh] = pipeline.run(case, window)[3][metric]
            curve.append((float(v_kmh), float(seen[v_kmh])))
            if progress is not None:
                progress(float(v_kmh), float(seen[v_kmh]))
        return seen[v_kmh] - limit

    def answer(speed, note):
        return LimitingSpeed(kind, metric, limit, speed, "; ".join([note, *notes]), curve)

    low, high = miss(bracket[0]), miss(bracket[1])
    if low > 0:
        return answer(None, f"{metric} exceeds {limit:g} already at {bracket[0]:g} km/h")
    if high < 0:
        return answer(None, f"{metric} stays below {limit:g} up to {bracket[1]:g} km/h")
    return answer(float(brentq(miss, *bracket, xtol=tol_kmh)), "found")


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
