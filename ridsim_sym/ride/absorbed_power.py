"""Absorbed power, vertical (Lee & Pradko; thesis eqs 1.6-1.7), in two forms.

``lee-pradko`` (the default): the thesis's own eqs 1.6-1.7. P = sum_i K(w_i) a_i^2, a_i the rms
acceleration (ft/s^2) in narrow band i, with

    K(w) = 1.356 k1 (F1 F4 - F2 F3) / (w (F3^2 + F4^2)) = -1.356 k1 Im[N(jw) / D(jw)] / w,
    N = F1 + j F2, D = F3 + j F4, k1 = 4.35373, w in rad/s, K in W/(ft/s^2)^2.

Applied as a zero-phase filter of magnitude sqrt(K(f)) and the mean square of its output, which
is the band sum of eq 1.6 in the limit of narrow bands (Parseval). The OCR of eq 1.7 is damaged
in three places, read here as follows (docs/ride_metrics.md argues it at length):

* The last terms of F2 and F4 are printed "+ 0.10543059" without their w. Both polynomials are
  otherwise odd in w (w^5, w^3; w^7, w^5, w^3), as the imaginary parts of N(jw) and D(jw) of a
  real rational transfer function must be; F1 and F3 are even and start at 1. So the last terms
  are 0.10543059 w: N(0) = D(0) = 1, and the identical coefficient in both is the common
  first-order term of N and D, as a driving-point impedance ratio with a common low-frequency
  time constant has.
* The w^3 coefficient of F2 is printed "0.93394367 x 10" with its exponent lost. 10^-4 is the
  one power of ten for which K is positive at 1 Hz and the peak lies in the 4-8 Hz band of the
  body's vertical resonance (10^-3: K < 0 at 4 Hz; 10^-5: K < 0 at 1 Hz).
* The w^7 coefficient of F4, "-0.21179193 x 10^?", exponent unreadable. 10^-11: K > 0 from 0.1
  to 100 Hz, a single peak of 0.204 W/(ft/s^2)^2 at 4.62 Hz and K tending to 1/w^2 at high frequency
  (D's w^7 term dominates N's w^6: the body behaves as a dashpot, absorbing a^2/w^2 at a given
  acceleration). 10^-10 turns K negative near 10 Hz (a body that gives energy back); 10^-12
  keeps it positive but the w^6 terms hold out longer: K falls 10.8x from 8 to 16 Hz, where
  a damped body's 1/w^2 gives 4x (10^-11: 3.9x). K(1, 2, 4, 8, 16 Hz) = 0.0091, 0.0456, 0.189, 0.063, 0.0163.

``filter``: the time-domain form of NRMM-style tools (Project Chrono's vertical absorbed-power
filter), P = mean(y^2), y the acceleration in ft/s^2 through
    H(s) = 14.5 s (s + 44) / ((s + 63)(s^2 + 24 s + 750)),
|H|^2 = 0.0078, 0.038, 0.196, 0.079, 0.0195 W/(ft/s^2)^2 at 1, 2, 4, 8, 16 Hz: a fit of the same
Lee & Pradko curve, 14-16 % below eq 1.7 at 1-2 Hz and 25 % above it at 8 Hz; its peak, 0.208 at
4.46 Hz, is within 2 % of eq 1.7's in height and 4 % in frequency.

Why eq 1.7 is the default: the thesis's field and predicted absorbed powers (Figs 3.12-3.14,
Table 3.7) are computed from acceleration spectra ("computed through an FFT analysis of
measured and simulated acceleration traces ... evaluated in terms of average absorbed power
[56]", sec 3.6), with eq 1.6's band sum and the coefficients of its reference [56]: the
frequency-domain form, not a time-domain filter.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from .iso2631 import frequency_filter

FT = 0.3048   # m per ft
K1 = 4.35373  # eq 1.7's constant (vertical)

FORMS = ("lee-pradko", "filter")
DEFAULT_FORM = "lee-pradko"


def lee_pradko_K(f_hz):
    """Eq 1.7's absorbed-power constant K(w) (W/(ft/s^2)^2) at f_hz, vertical, with the OCR
    read as the module doc argues; 0 at f = 0 (K tends to 0 there as w^2)."""
    w = 2 * np.pi * np.asarray(f_hz, dtype=float)
    F1 = -0.10245296e-9 * w ** 6 + 0.17583343e-5 * w ** 4 - 0.44600722e-2 * w ** 2 + 1.0
    F2 = 0.12881887e-7 * w ** 5 - 0.93394367e-4 * w ** 3 + 0.10543059 * w
    F3 = -0.45416156e-9 * w ** 6 + 0.37667129e-5 * w ** 4 - 0.56104406e-2 * w ** 2 + 1.0
    F4 = -0.21179193e-11 * w ** 7 + 0.5172811e-7 * w ** 5 - 0.17946748e-3 * w ** 3 + 0.10543059 * w
    with np.errstate(invalid="ignore", divide="ignore"):
        K = 1.356 * K1 * (F1 * F4 - F2 * F3) / (w * (F3 ** 2 + F4 ** 2))
    return np.where(w > 0, K, 0.0)


def filter_response(f_hz):
    """The NRMM-style filter H(j 2 pi f) (complex)."""
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return 14.5 * s * (s + 44) / ((s + 63) * (s ** 2 + 24 * s + 750))


def power_weight(f_hz, form=DEFAULT_FORM):
    """|response|^2 of the form at f_hz, W/(ft/s^2)^2 per (ft/s^2)^2 of mean square: what the
    time route's filter and the spectral route's integral both weight the acceleration by."""
    return np.abs(response(form)(f_hz)) ** 2


def response(form=DEFAULT_FORM):
    """The amplitude response (callable of f in Hz) whose output's mean square is the power."""
    if form == "filter":
        return filter_response
    if form == "lee-pradko":
        return lambda f: np.sqrt(np.maximum(lee_pradko_K(f), 0.0))
    raise InputError(f"unknown absorbed-power form {form!r} (use one of {', '.join(FORMS)})")


def absorbed_power(acceleration_m_s2, fs, part=slice(None), form=DEFAULT_FORM) -> float:
    """Average absorbed power in watts of a vertical acceleration record (m/s^2) by `form`;
    `part` (a slice or mask) averages over that part of the weighted record only."""
    y = frequency_filter(np.asarray(acceleration_m_s2) / FT, fs, response(form))
    return float(np.mean(y[part] ** 2))
