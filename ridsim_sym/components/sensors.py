"""What a controller measures of a signal: the signal delayed and with noise added (the
semi-active laws' velocity sensors, a feedback's named outputs: components/semi_active.py,
active.py).

Delay: first-order Pade, (1 - s T/2) / (1 + s T/2), one first-order state (core Model.state):
x' = 2 (u - x) / T, y = 2 x - u.

Noise: band-limited and deterministic, so that a run stays one smooth integration that gives
the same answer every time: a sum of NOISE_LINES sines at frequencies spread evenly over
(0, noise_hz] with random phases drawn from `seed` and the sensor's name (two sensors'
noises are independent), each of amplitude rms sqrt(2 / NOISE_LINES),
so that its rms over a long record is the `noise_rms` parameter (0 switches it off without a
rebuild) and its spectrum is flat to noise_hz (white within the sensor's band). The default
band, 50 Hz, is above what the ride metrics weigh (25 Hz low-pass) and below what the
integrator's steps must then follow cheaply.
"""
from __future__ import annotations

import zlib

import casadi as ca
import numpy as np

from ..schema import NONNEG, NUM, POS, Schema

NOISE_LINES = 64


def sensed(model, name, signal, unit, doc, delay_s=0.0, noise_rms=0.0, noise_hz=50.0, seed=0):
    """`signal` as its sensor `name` reads it (module docstring); with neither a delay nor a
    noise level, the signal itself (no parameter, no state)."""
    reading = ca.SX(signal)
    if delay_s > 0:
        delay = model.parameter(f"{name}_sensor_delay", delay_s, "s", 1e-5, 1.0,
                                f"{doc}: sensor delay (first-order Pade)")
        state = model.state(f"{name}_sensor", unit, name, f"{doc}: delayed reading state")
        model.rate(state, 2 * (reading - state.q) / delay)
        reading = 2 * state.q - reading
    if noise_rms > 0:
        level = model.parameter(f"{name}_sensor_noise", noise_rms, unit, 0.0, 1e9,
                                f"{doc}: sensor noise rms (band-limited to {noise_hz:g} Hz)")
        rng = np.random.default_rng([int(seed), zlib.crc32(name.encode())])   # a sensor's own
        frequencies = noise_hz * np.arange(1, NOISE_LINES + 1) / NOISE_LINES
        phases = rng.uniform(0.0, 2 * np.pi, NOISE_LINES)
        waves = ca.sin(ca.DM(2 * np.pi * frequencies) * model.time + ca.DM(phases))
        reading = reading + level * np.sqrt(2.0 / NOISE_LINES) * ca.sum1(waves)
    return reading


def schema(title="") -> Schema:
    """A sensor's table: delay and noise."""
    return Schema({
        "delay_s": (NUM, NONNEG, False, "sensor delay, s (first-order Pade; default 0)"),
        "noise_rms": (NUM, NONNEG, False, "sensor noise rms, in the signal's unit (default 0)"),
        "noise_hz": (NUM, POS, False, "the noise's band, Hz (default 50)"),
        "seed": (NUM, NONNEG, False, "the noise's sample (default 0)"),
    }, ranges={"delay_s": (0.0, 1.0), "noise_rms": (0.0, 1e9), "noise_hz": (0.1, 1e4),
               "seed": (0, 2 ** 31)},
       title=title or "sensor tables (a feedback's or a semi-active law's sensors)",
       label="sensor table", name="sensor")


def sensor_options(spec: dict) -> dict:
    """sensed()'s keyword arguments from a checked sensor table."""
    options = {k: float(spec[k]) for k in ("delay_s", "noise_rms", "noise_hz") if k in spec}
    if "seed" in spec:
        options["seed"] = int(spec["seed"])
    return options
