"""The spectral ride estimate: the classical linear random-vibration route. A course's
displacement PSD through the linearised model's profile response gives the seat acceleration
PSD, and from it the metrics the time-domain route computes from a run (ride/metrics.py):

    Gd(n)   spatial displacement PSD of the profile (one-sided, Welch, m^2 per cycle/m)
    Gz(f) = Gd(f / V) / V                      the elevation PSD met at speed V
    Ga(f) = |T(2 pi f)|^2 Gz(f)                T: StateSpace.profile_response of the output
    rms (25 Hz low-pass)   = sqrt(int |LP|^4 Ga df),  LP the 4th-order Butterworth of the field
                             data run forward and backward as the time route runs it
                             on the 150 Hz output grid (ride.metrics.lowpass_power_gain)
    absorbed power         = int W_ap Ga df / ft^2   (ride/absorbed_power.py's power_weight,
                             eq 1.7's K by default)
    Wk-weighted rms        = sqrt(int |Wk|^2 Ga df)     (ISO 2631-1)

It assumes what a linear, stationary estimate assumes: small motions about the static
equilibrium (contacts that stay on the ground, no stops reached, the track's terrain look-ups
between the wheels left out) and a course long enough to be stationary. docs/spectral_vs_time.md
measures how far that holds on the bundled random courses.
"""
from __future__ import annotations

import numpy as np
import scipy.signal

from .absorbed_power import DEFAULT_FORM, FT, power_weight
from .iso2631 import weighting
from .metrics import G, lowpass_power_gain


IMAGES = 4        # the profile's spectrum is carried to IMAGES / spacing (see profile_psd)


def profile_psd(profile, segment_m=None):
    """(spatial frequency n in cycle/m, one-sided displacement PSD Gd in m^3) of the profile the
    model rolls on: straight lines between its points. Welch of the points (resampled onto
    their median spacing d; segments of a quarter of the course) is the PSD of the sample
    sequence, folded below 1/(2d); the piecewise-linear profile through them is that sequence
    convolved with a triangle of base 2d, so its PSD is the sequence's, repeated about every
    multiple of 1/d, times sinc^4(n d). Below 1/(2d) that factor alone matters: 0.39 at
    n d = 0.37, the middle of the absorbed-power band at 25 km/h on a 0.3048 m course; without
    it the estimate was 40 % high where the model is linear."""
    spacing = float(np.median(np.diff(profile.x)))
    x = np.arange(profile.x[0], profile.x[-1], spacing)
    y = np.interp(x, profile.x, profile.y)
    nperseg = max(32, int((segment_m or profile.length / 4) / spacing))
    folded, G_samples = scipy.signal.welch(y - y.mean(), fs=1 / spacing,
                                           nperseg=min(nperseg, y.size))
    step = folded[1] - folded[0]
    n = np.arange(1, int(IMAGES / spacing / step) + 1) * step
    image = np.abs(n - np.round(n * spacing) / spacing)              # folded into [0, 1/(2d)]
    return n, np.interp(image, folded, G_samples) * np.sinc(n * spacing) ** 4


ISO_BAND = (0.011, 2.83)    # cycle/m: the spatial band ISO 8608 defines its classes over


def iso_8608_psd(iso_class: str, points=400):
    """(n, Gd) of an ISO 8608 class mean, Gd0 (n / 0.1)^-2 over ISO_BAND (waviness 2)."""
    from ..components.terrain import ISO_8608_CLASSES, ISO_8608_N0
    from ..errors import InputError
    if iso_class not in ISO_8608_CLASSES:
        raise InputError(f"unknown ISO 8608 class {iso_class!r} (use one of "
                         f"{', '.join(ISO_8608_CLASSES)})")
    n = np.geomspace(*ISO_BAND, points)
    return n, ISO_8608_CLASSES[iso_class] * (n / ISO_8608_N0) ** -2


def spectral_ride(linear, profile, speed, output="seat_acc_y", psd=None,
                  form=DEFAULT_FORM) -> dict:
    """The spectral estimate of `output` (an acceleration, m/s^2) of StateSpace `linear` over
    `profile` at `speed` (m/s), or over a given displacement PSD `psd` = (n, Gd) (an ISO 8608
    class: iso_8608_psd): {rms_g, absorbed_power_w (by `form`), wk_rms_m_s2, f_hz, psd}."""
    n, Gd = profile_psd(profile) if psd is None else psd
    f = n * speed
    Gz = Gd / speed
    response = linear.select([output]).profile_response(2 * np.pi * f, speed)[0]
    Ga = np.abs(response) ** 2 * Gz
    integral = lambda weight: float(np.trapezoid(weight * Ga, f))
    return {"rms_g": np.sqrt(integral(lowpass_power_gain(f))) / G,
            "absorbed_power_w": integral(power_weight(f, form)) / FT ** 2,
            "wk_rms_m_s2": np.sqrt(integral(np.abs(weighting(f, "Wk")) ** 2)),
            "f_hz": f, "psd": Ga}
