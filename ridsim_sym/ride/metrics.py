"""Ride metrics as the field data were reduced (thesis sec 3.5): 25 Hz low-pass, peak and rms;
ISO 2631-1 weighted rms, VDV, MTVV, crest factor and the vibration total value; absorbed power
in both forms (ride/absorbed_power.py). docs/ride_metrics.md lists each with its source."""
from __future__ import annotations

import numpy as np
import scipy.signal

from .absorbed_power import DEFAULT_FORM, FORMS, absorbed_power, response
from .iso2631 import crest_factor, mtvv, vdv, vibration_total_value, weighted
from .iso2631_5 import SHOCK_KEYS, shock_metrics

G = 9.81  # m/s^2 per g, as the thesis reports accelerations


def lowpass(signal, fs, cutoff=25.0, order=4):
    """Zero-phase Butterworth low-pass (filtfilt), as applied to the field traces before peak/rms.
    Forward and backward, its magnitude is |B(f)|^2, 0.5 at the cutoff (lowpass_power_gain gives
    the spectral route the same weight)."""
    signal = np.asarray(signal, dtype=float)
    if cutoff >= 0.5 * fs:
        return signal.copy()
    sos = scipy.signal.butter(order, cutoff, fs=fs, output="sos")
    padlen = min(3 * (2 * len(sos) + 1), signal.size - 1)
    return scipy.signal.sosfiltfilt(sos, signal, padlen=max(padlen, 0))


OUTPUT_RATE = 150.0   # Hz: the field data's sampling (sec 3.5) and the runs' output grid


def lowpass_power_gain(f_hz, cutoff=25.0, order=4, fs=OUTPUT_RATE):
    """What lowpass does to a mean square at f_hz on a record sampled at fs: |B|^4, B the
    digital Butterworth (bilinear, so its analog prototype's frequency is warped:
    |B|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi cutoff / fs))^(2 order))), 0 above fs / 2."""
    f = np.asarray(f_hz, dtype=float)
    if cutoff >= 0.5 * fs:
        return np.where(f <= fs / 2, 1.0, 0.0)
    below = f < fs / 2
    ratio = np.tan(np.pi * np.where(below, f, 0.0) / fs) / np.tan(np.pi * cutoff / fs)
    return np.where(below, 1.0 / (1.0 + ratio ** (2 * order)) ** 2, 0.0)


def peak(signal) -> float:
    return float(np.max(np.abs(signal)))


def rms(signal) -> float:
    return float(np.sqrt(np.mean(np.square(signal))))


def ride_metrics(result, cutoff=25.0, window=None, form=DEFAULT_FORM) -> dict:
    """The metric set of the CLI contract for a simulation result (see trace_metrics)."""
    return trace_metrics(result.t, result.outputs, cutoff, window, form)


def power_key(form: str, hull=False) -> str:
    """The metric key of the absorbed power by `form` ("absorbed_power_lee_pradko_w", ...)."""
    return f"{'hull_' if hull else ''}absorbed_power_{form.replace('-', '_')}_w"


TRACES = ("seat_acc_y", "seat_acc_x", "hull_acc_y", "pitch_acc")   # what trace_metrics reads
ACTUATOR_TRACES = ("_actuator_force", "_actuator_power", "_actuator_command")   # and of a unit


def metric_outputs(names) -> list[str]:
    """Of the output `names`, those trace_metrics reads: a run whose result serves only its
    metrics evaluates these alone (simulate's `outputs`)."""
    return [n for n in names if n in TRACES or n.endswith(ACTUATOR_TRACES)]


def trace_metrics(t, outputs, cutoff=25.0, window=None, form=DEFAULT_FORM) -> dict:
    """The metric set of the CLI contract from the output traces on the grid t: peak and rms
    after the 25 Hz low-pass (as the field data); ISO 2631 weighting and absorbed power act on
    the unfiltered seat acceleration (they weight frequencies themselves). With `window`
    (start, stop) in seconds every metric is of that part of the record (a ride run's
    stationary part): the filters run over the whole record first, so the part carries no
    filter start-up. Without a seat the seat metrics are None. The absorbed power is given by
    both forms (power_key) and, as absorbed_power_w / hull_absorbed_power_w, by `form`. The
    seat's fore-aft acceleration (Wd) and the vibration total value (k = 1.4 for x) where the
    seat has a fore-aft output; crest factor and MTVV of the Wk-weighted seat trace (ISO 2631-1
    sec 6.3: above a crest factor of 9 assess by MTVV and VDV, which are always given). ISO
    2631-5's multiple-shock dose, compressive stress and risk factor of the seat trace
    (iso2631_5.shock_metrics, for its default exposure)."""
    t = np.asarray(t, dtype=float)
    fs = 1.0 / (t[1] - t[0])
    part = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    cut = lambda signal: np.asarray(signal)[part]
    hull = cut(lowpass(outputs["hull_acc_y"], fs, cutoff))
    pitch = cut(lowpass(outputs["pitch_acc"], fs, cutoff))
    response(form)                                 # an unknown form: the one line naming them
    powers = lambda signal, hull: {power_key(f, hull): absorbed_power(signal, fs, part, f)
                                   for f in FORMS}
    hull_powers = powers(outputs["hull_acc_y"], True)
    metrics = {"pitch_rms_rad_s2": rms(pitch), "hull_peak_g": peak(hull) / G,
               "hull_absorbed_power_w": hull_powers[power_key(form, True)], **hull_powers,
               **actuator_metrics(t, outputs, part)}
    if "seat_acc_y" not in outputs:               # a vehicle without a seat (the M923's data)
        return {**dict.fromkeys(SEAT_KEYS), **metrics}
    raw = outputs["seat_acc_y"]
    seat = cut(lowpass(raw, fs, cutoff))
    seat_wk = cut(weighted(raw, fs, "Wk"))
    seat_powers = powers(raw, False)
    seat_metrics = {"seat_peak_g": peak(seat) / G, "seat_rms_g": rms(seat) / G,
                    "absorbed_power_w": seat_powers[power_key(form)], **seat_powers,
                    "seat_wk_rms_m_s2": rms(seat_wk), "seat_vdv_m_s175": vdv(seat_wk, fs),
                    "seat_mtvv_m_s2": mtvv(seat_wk, fs), "seat_crest_factor": crest_factor(seat_wk),
                    **shock_metrics(raw, fs, part)}
    if "seat_acc_x" in outputs:
        fore_aft = rms(cut(weighted(outputs["seat_acc_x"], fs, "Wd")))
        total = vibration_total_value({"x": fore_aft, "z": seat_metrics["seat_wk_rms_m_s2"]})
        seat_metrics |= {"seat_fore_aft_wd_rms_m_s2": fore_aft, "seat_vtv_m_s2": total}
    return {**seat_metrics, **metrics}


SATURATED = 0.01       # a command within 1 % of 0 or 1: the envelope's bound holds the force
# what actuator_metrics gives: a vehicle without actuators has none (0 where a job needs one)
ACTUATOR_KEYS = ("actuator_rms_force_n", "actuator_peak_force_n", "actuator_mean_power_w",
                 "actuator_drive_power_w", "actuator_energy_j", "actuator_saturated_s")


def actuator_metrics(t, outputs, part) -> dict:
    """Of a controlled vehicle's actuators (outputs `<unit>_actuator_force`, `_power`,
    `_command`: components/semi_active.py, active.py), over the record's part: the largest unit's rms and
    peak force, the units' summed mean power and energy taken from the motion (a damper's:
    positive; an actuator that drives the motion: negative), the mean power the units give
    where they drive it (an active unit's supply without regeneration), and the time a
    unit's command is at a bound of its envelope or limit (the mean over units). No keys for
    a passive vehicle."""
    units = [k[:-len("_actuator_force")] for k in outputs if k.endswith("_actuator_force")]
    if not units:
        return {}
    dt = t[1] - t[0]
    series = lambda unit, what: np.asarray(outputs[f"{unit}_actuator_{what}"])[part]
    power = sum(series(unit, "power") for unit in units)
    commands = np.array([series(unit, "command") for unit in units])
    saturated = np.mean((commands < SATURATED) | (commands > 1 - SATURATED), axis=0)
    return {"actuator_rms_force_n": max(rms(series(u, "force")) for u in units),
            "actuator_peak_force_n": max(peak(series(u, "force")) for u in units),
            "actuator_mean_power_w": float(np.mean(power)),
            # what a supply gives an active unit that drives the motion (no regeneration)
            "actuator_drive_power_w": float(np.mean(sum(np.maximum(-series(u, "power"), 0)
                                                        for u in units))),
            "actuator_energy_j": float(np.sum(power) * dt),
            "actuator_saturated_s": float(np.sum(saturated) * dt)}


SEAT_KEYS = ("seat_peak_g", "seat_rms_g", "absorbed_power_w",
             *(power_key(f) for f in FORMS), "seat_wk_rms_m_s2", "seat_vdv_m_s175",
             "seat_mtvv_m_s2", "seat_crest_factor", *SHOCK_KEYS)


def metric_derivatives(t, signals, derivatives, cutoff=25.0) -> dict:
    """Derivatives of the peak / rms metrics with respect to parameters, from the outputs'
    traces (`signals`, name -> N values) and their derivatives (name -> N x k), e.g. from
    solvers.output_sensitivities. The filters (low-pass, ISO weighting, absorbed-power
    response) are linear, so a trace's derivative passes through them as the trace does:
    rms' = mean(y y') / rms, peak' = sign(y_i) y'_i at the peak, P' = 2 mean(w w')."""
    fs = 1.0 / (t[1] - t[0])
    columns = lambda name, apply: np.array([apply(c) for c in derivatives[name].T]).T
    low = lambda x: lowpass(x, fs, cutoff)

    def rms_and_peak(name, scale):
        y, dy = low(signals[name]), columns(name, low)
        i = int(np.argmax(np.abs(y)))
        return (y @ dy / (y.size * rms(y)) / scale, np.sign(y[i]) * dy[i] / scale)

    out = {}
    if "pitch_acc" in signals:
        out["pitch_rms_rad_s2"] = rms_and_peak("pitch_acc", 1.0)[0]
    if "hull_acc_y" in signals:
        out["hull_peak_g"] = rms_and_peak("hull_acc_y", G)[1]
    if "seat_acc_y" in signals:
        out["seat_rms_g"], out["seat_peak_g"] = rms_and_peak("seat_acc_y", G)
        from .absorbed_power import FT
        from .iso2631 import frequency_filter
        power = lambda x: frequency_filter(x / FT, fs, response(DEFAULT_FORM))
        w, dw = power(signals["seat_acc_y"]), columns("seat_acc_y", power)
        out["absorbed_power_w"] = 2 * w @ dw / w.size
        wk = lambda x: weighted(x, fs, "Wk")
        y, dy = wk(signals["seat_acc_y"]), columns("seat_acc_y", wk)
        out["seat_wk_rms_m_s2"] = y @ dy / (y.size * rms(y))
    return out
