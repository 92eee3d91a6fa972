"""Spectra of ride signals: one-sided acceleration PSD (Welch) and 1/3-octave band rms.

PSD: scipy.signal.welch, Hann window, density scaling, so that the integral of the PSD over
frequency is the mean square (Parseval; tested). Band rms: the square root of the PSD integrated
over each base-10 1/3-octave band (IEC 61260: centres 10^(n/10), edges 10^(+-1/20) around them),
the form the thesis's band-by-band absorbed power and ISO 2631 comparisons use.
"""
from __future__ import annotations

import numpy as np
import scipy.signal


def psd(signal, fs, segment_s=4.0):
    """(f, Gxx): one-sided PSD, (unit)^2/Hz; segments of `segment_s` (whole record if shorter),
    half overlap, the mean removed from each segment."""
    signal = np.asarray(signal, dtype=float)
    nperseg = int(min(signal.size, max(8, round(segment_s * fs))))
    return scipy.signal.welch(signal, fs=fs, window="hann", nperseg=nperseg,
                              noverlap=nperseg // 2, detrend="constant", scaling="density")


def third_octave_centres(f_low=0.5, f_high=80.0):
    """Base-10 1/3-octave centre frequencies 10^(n/10) between f_low and f_high (Hz)."""
    n = np.arange(np.ceil(10 * np.log10(f_low)), np.floor(10 * np.log10(f_high)) + 1)
    return 10.0 ** (n / 10)


def band_rms(f, Gxx, centres):
    """Rms in each 1/3-octave band: sqrt of the PSD integrated (trapezoid, on a grid refined by
    linear interpolation so that narrow low bands get points) between the band edges."""
    rows = []
    for fc in centres:
        lo, hi = fc * 10 ** -0.05, fc * 10 ** 0.05
        grid = np.linspace(lo, hi, 64)
        rows.append(np.sqrt(max(np.trapezoid(np.interp(grid, f, Gxx), grid), 0.0)))
    return np.array(rows)
