"""Whole-body vibration with multiple shocks: ISO 2631-5:2018, vertical (Clause 5, Annex C).

The 2018 edition replaced the 2004 edition's recurrent-network spine model with a seat-to-spine
transfer function; it is vertical only (its clause 4 a neglects x and y for the spine's
compression). The chain:

    A_z(t) = F^-1[H(w) F[a_z(t)]]                       spinal response (Formulae 1, 2)
    D_z = 1.07 (sum_i A_z,i^6)^(1/6)                    acceleration dose over the positive
                                                        response peaks (Formula 3)
    D_zd = D_z (t_d / t_m)^(1/6)                        daily dose (Formula 4)
    S_d = m_z D_zd                                      daily compressive stress (Formula C.1)
    R = [sum_{i=0}^{n-1} (S_d N^(1/6) / (S_u,i - S_stat))^6]^(1/6),
        S_u,i = 6.75 - S_age (b + i) MPa, S_stat = m_z g    (Formulae C.3, C.4)
    P = 1 - exp(-(R / alpha)^beta)                      probability of lumbar injury (C.5)

S_d is what the 2004 edition called S_ed (its static-equivalent compressive stress); the keys
keep that name (`seat_sed_mpa`). Constants as the standard gives them, transcribed by a public
implementation (jmrplens/phonometry, vibration/human/multiple_shock.py), and checked in
tests/test_ride.py against the standard's own Annex C worked example and Annex D's digital
filter (Table D.1), which realises Formula 1 at 256 Hz. The years are summed from the age b at
which the exposure starts (i = 0 ... n-1): so the worked example's R = 1.22 comes out; from
b + 1 it would be 1.233.

The model's seat acceleration is the motion's alone (no gravity component), the conditioned,
zero-mean input the standard asks for, so it is used as it is. The run's grid is 150 Hz: the
transfer function's poles reach 420 rad/s (67 Hz), below its 75 Hz Nyquist frequency.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Formula 1: one complex zero and six complex poles, (w rad/s, damping ratio)
TRANSFER_ZERO = (34.0, 0.35)
TRANSFER_POLES = ((31.0, 0.21), (230.0, 0.88), (260.0, 0.80), (320.0, 0.40), (380.0, 0.75),
                  (420.0, 0.65))
DOSE_FACTOR = 1.07                    # Formula 3
G = 9.81                              # Annex C's static stress
MZ = {"male": 0.029, "female": 0.025}                 # MPa per m/s^2 (Formula C.2: 82 / 64 kg)
STRENGTH_INTERCEPT = 6.75                             # MPa (Formula C.4)
STRENGTH_AGE_SLOPE = {"male": 0.052, "female": 0.039}  # MPa a year
WEIBULL = {"male": (1.613, 2.799), "female": (0.959, 3.709)}   # (alpha, beta), Table C.1
# the response decays within about a second (the slowest pole: 31 rad/s at 0.21, time constant
# 0.15 s): the record is padded so that the transform's wrap-around does not fold its end
# onto its start
PAD_S = 2.0
SHOCK_KEYS = ("seat_dz_m_s2", "seat_sed_mpa", "seat_r_factor")     # what shock_metrics gives


@dataclass(frozen=True)
class Exposure:
    """Who is exposed, and for how long: the record's conditions for `daily_h` hours a day,
    `days_per_year` days a year, `years` years from age `start_age`. The default is a working
    day (ISO 2631-1's 8 h reference day) over the career of Annex C's worked example (120 days a
    year for 20 years from age 20), an 82 kg man."""
    daily_h: float = 8.0
    days_per_year: float = 120.0
    years: int = 20
    start_age: float = 20.0
    sex: str = "male"


DEFAULT_EXPOSURE = Exposure()


def seat_to_spine_transfer(f_hz) -> np.ndarray:
    """H at the frequencies f (Hz), Formula 1: unity at 0 Hz."""
    jw = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w, zeta = TRANSFER_ZERO
    h = 1 + 2 * zeta * jw / w + (jw / w) ** 2
    for w, zeta in TRANSFER_POLES:
        h = h / (1 + 2 * zeta * jw / w + (jw / w) ** 2)
    return h


def spinal_response(a_z, fs) -> np.ndarray:
    """A_z(t) of the seat's vertical acceleration a_z (m/s^2, sampled at fs Hz), Formula 2."""
    a_z = np.asarray(a_z, dtype=float)
    n = a_z.size + int(np.ceil(PAD_S * fs))
    spectrum = np.fft.rfft(a_z, n)
    return np.fft.irfft(spectrum * seat_to_spine_transfer(np.fft.rfftfreq(n, 1 / fs)),
                        n)[:a_z.size]


def positive_peaks(response) -> np.ndarray:
    """The maxima of the response between consecutive zero crossings, where it is positive."""
    positive = np.concatenate([[False], np.asarray(response) > 0, [False]])
    starts = np.flatnonzero(~positive[:-1] & positive[1:])
    ends = np.flatnonzero(positive[:-1] & ~positive[1:])
    return np.array([np.max(response[s:e]) for s, e in zip(starts, ends)])


def dose(peaks) -> float:
    """D_z = 1.07 (sum A_z,i^6)^(1/6), m/s^2 (Formula 3)."""
    peaks = np.asarray(peaks, dtype=float)
    return float(DOSE_FACTOR * np.sum(peaks ** 6) ** (1 / 6)) if peaks.size else 0.0


def daily_dose(dose_m_s2, measured_s, daily_s) -> float:
    """D_zd = D_z (t_d / t_m)^(1/6) (Formula 4)."""
    return dose_m_s2 * (daily_s / measured_s) ** (1 / 6)


def compressive_stress(daily_dose_m_s2, sex="male") -> float:
    """S_d = m_z D_zd, MPa (Formula C.1)."""
    return MZ[sex] * daily_dose_m_s2


def risk_factor(stress_mpa, exposure: Exposure = DEFAULT_EXPOSURE) -> float:
    """R of the daily compressive stress S_d over the exposure's years (Formulae C.3, C.4)."""
    ages = exposure.start_age + np.arange(exposure.years)
    margin = (STRENGTH_INTERCEPT - STRENGTH_AGE_SLOPE[exposure.sex] * ages
              - MZ[exposure.sex] * G)
    if np.any(margin <= 0):
        raise ValueError("the spine's strength is used up within the exposure's years "
                         "(outside Annex C's model)")
    return float(np.sum((stress_mpa * exposure.days_per_year ** (1 / 6) / margin) ** 6)
                 ** (1 / 6))


def injury_probability(risk, sex="male") -> float:
    """P = 1 - exp(-(R / alpha)^beta) (Formula C.5, Table C.1)."""
    alpha, beta = WEIBULL[sex]
    return float(1 - np.exp(-(max(risk, 0.0) / alpha) ** beta))


def shock_metrics(a_z, fs, part=slice(None), exposure: Exposure = DEFAULT_EXPOSURE) -> dict:
    """{seat_dz_m_s2, seat_sed_mpa, seat_r_factor} of the seat trace a_z over its `part` (the
    response is taken over the whole record first, as the other filters are): the record's
    dose, and the compressive stress and R of its conditions for the `exposure`."""
    response = spinal_response(a_z, fs)[part]
    if response.size == 0:                  # an empty window: no exposure measured
        return dict.fromkeys(SHOCK_KEYS, 0.0)
    measured_s = response.size / fs
    d_z = dose(positive_peaks(response))
    stress = compressive_stress(daily_dose(d_z, measured_s, exposure.daily_h * 3600.0),
                                exposure.sex)
    return {"seat_dz_m_s2": d_z, "seat_sed_mpa": float(stress),
            "seat_r_factor": risk_factor(stress, exposure)}
