"""ISO 2631-1:1997 frequency weightings, weighted rms, running rms / MTVV and VDV.

W(s) = Hh Hl Ht Hs with s = j w (band limiting Hh, Hl; acceleration-velocity transition Ht;
upward step Hs), parameters of ISO 2631-1 Tables 3 and A.1: the principal weightings Wk (vertical,
seat) and Wd (horizontal, seat), and the additional ones Wc (seat-back, x), We (rotational) and
Wj (vertical, head, recumbent); Wj has no transition term (f3 = f4 = infinity). The tests check
them against the standard's tabulated factors (a public transcription, cited there). The weighting is
applied in the frequency domain (FFT of the zero-padded record times W(j w), inverse FFT): exact
up to the Nyquist frequency, where a bilinear digital filter at 150 Hz sampling is poor above
~20 Hz. Check values (ISO 8041-1 Annex B): Wk(1 Hz) = 0.4825, Wk(6.31 Hz) = 1.054,
Wd(1 Hz) = 1.011 — asserted in the tests.
"""
from __future__ import annotations

import numpy as np

WEIGHTINGS = {
    #      f1    f2     f3    f4    Q4    f5    Q5    f6    Q6
    "Wk": (0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
    "Wd": (0.4, 100.0, 2.0, 2.0, 0.63, None, None, None, None),
    "Wc": (0.4, 100.0, 8.0, 8.0, 0.63, None, None, None, None),
    "We": (0.4, 100.0, 1.0, 1.0, 0.63, None, None, None, None),
    "Wj": (0.4, 100.0, None, None, None, 3.75, 0.91, 5.32, 0.91),
}
# Multiplying factors k of the vibration total value for a seated person, comfort (ISO 2631-1
# sec 8.2.2, 8.2.3): seat surface x and y 1.4 (Wd), z 1.0 (Wk)
VTV_K = {"x": 1.4, "y": 1.4, "z": 1.0}
# Above this crest factor the basic (rms) method may under-estimate the effect of shocks: ISO
# 2631-1 sec 6.3 asks for the running rms (MTVV) or the fourth-power VDV beside it
CREST_FACTOR_LIMIT = 9.0


def weighting(f_hz, name="Wk"):
    """Complex frequency response W(j 2 pi f) of weighting `name` (WEIGHTINGS)."""
    f1, f2, f3, f4, Q4, f5, Q5, f6, Q6 = WEIGHTINGS[name]
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    H = (s ** 2 / (s ** 2 + np.sqrt(2) * w1 * s + w1 ** 2)                     # high-pass Hh
         * w2 ** 2 / (s ** 2 + np.sqrt(2) * w2 * s + w2 ** 2))                 # low-pass Hl
    if f4 is not None:
        w3, w4 = 2 * np.pi * f3, 2 * np.pi * f4
        H = H * (1 + s / w3) / (1 + s / (Q4 * w4) + s ** 2 / w4 ** 2)           # transition Ht
    if f5 is not None:
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        H = H * (s ** 2 + s * w5 / Q5 + w5 ** 2) / (s ** 2 + s * w6 / Q6 + w6 ** 2)  # step Hs
    return H


def frequency_filter(signal, fs, response):
    """Apply a linear filter given by its frequency response (callable of f in Hz), zero-padding
    the record to twice its length so the circular FFT does not wrap the response around."""
    signal = np.asarray(signal, dtype=float)
    n = signal.size
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.rfft(signal, size)
    f = np.fft.rfftfreq(size, 1.0 / fs)
    return np.fft.irfft(spectrum * response(f), size)[:n]


def weighted(signal, fs, name="Wk"):
    return frequency_filter(signal, fs, lambda f: weighting(f, name))


def rms(signal):
    return float(np.sqrt(np.mean(np.square(signal))))


def running_rms(signal, fs, tau=1.0):
    """Linear-integration running rms (ISO 2631-1 eq 2): sqrt(1/tau * integral of a^2 over the
    preceding tau seconds); during the first tau the integral covers what exists."""
    window = max(1, int(round(tau * fs)))
    cumulative = np.concatenate([[0.0], np.cumsum(np.square(signal))])
    ends = np.arange(1, np.asarray(signal).size + 1)
    return np.sqrt((cumulative[ends] - cumulative[np.maximum(ends - window, 0)]) / window)


def mtvv(signal, fs, tau=1.0):
    """Maximum transient vibration value: the largest running rms (tau = 1 s)."""
    return float(np.max(running_rms(signal, fs, tau)))


def vdv(signal, fs):
    """Vibration dose value (integral of a_w^4 dt)^(1/4), m/s^1.75 (not divided by T)."""
    return float((np.sum(np.asarray(signal) ** 4) / fs) ** 0.25)


def crest_factor(signal):
    """max |a_w| / a_w,rms (ISO 2631-1 sec 6.2.1); 0 for a record that is all zeros."""
    level = rms(signal)
    return float(np.max(np.abs(signal)) / level) if level > 0 else 0.0


def vibration_total_value(weighted_rms: dict) -> float:
    """a_v = sqrt(sum k_i^2 a_wi^2) over the axes given ({"x": a_wx, "z": a_wz, ...}, m/s^2,
    each weighted for its axis: Wd for x and y, Wk for z), ISO 2631-1 eq 9 with VTV_K."""
    return float(np.sqrt(sum((VTV_K[axis] * value) ** 2 for axis, value in weighted_rms.items())))
