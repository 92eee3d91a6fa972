"""ISO 2631-1:1997 frequency weightings, weighted rms, running rms / MTVV and VDV.

W(s) = Hh Hl Ht Hs with s = j w (band limiting Hh, Hl; acceleration-velocity transition Ht;
upward step Hs), parameters of ISO 2631-1 Table 3 (data_and_targets.md §5). The weighting is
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
}


def weighting(f_hz, name="Wk"):
    """Complex frequency response W(j 2 pi f) of weighting `name` (Wk vertical, Wd horizontal)."""
    f1, f2, f3, f4, Q4, f5, Q5, f6, Q6 = WEIGHTINGS[name]
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w1, w2, w3, w4 = (2 * np.pi * f for f in (f1, f2, f3, f4))
    H = (s ** 2 / (s ** 2 + np.sqrt(2) * w1 * s + w1 ** 2)                     # high-pass Hh
         * w2 ** 2 / (s ** 2 + np.sqrt(2) * w2 * s + w2 ** 2)                  # low-pass Hl
         * (1 + s / w3) / (1 + s / (Q4 * w4) + s ** 2 / w4 ** 2))              # transition Ht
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
    return float(np.max(np.abs(signal)) / rms(signal))
