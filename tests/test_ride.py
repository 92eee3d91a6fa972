"""Ride metrics against the standards' check values and closed forms for sinusoids."""
import numpy as np
import pytest

from ridsim_sym.ride.absorbed_power import FT, absorbed_power, absorbed_power_response
from ridsim_sym.ride.iso2631 import crest_factor, mtvv, rms, running_rms, vdv, weighted, weighting
from ridsim_sym.ride.metrics import lowpass, peak

FS = 150.0


@pytest.mark.parametrize("name, f, gain", [("Wk", 1.0, 0.4825), ("Wk", 6.31, 1.054),
                                           ("Wd", 1.0, 1.011)])
def test_weighting_gains_at_the_iso_8041_check_values(name, f, gain):
    assert abs(weighting(f, name)) == pytest.approx(gain, abs=6e-4)


def sine(f, amplitude, seconds=20.0):
    t = np.arange(0, seconds, 1 / FS)
    return t, amplitude * np.sin(2 * np.pi * f * t)


def test_weighted_rms_of_a_sine_is_gain_times_amplitude_over_sqrt2():
    _, a = sine(6.31, 2.0)
    w = weighted(a, FS, "Wk")
    steady = w[int(2 * FS):-int(2 * FS)]                      # away from the record's ends
    assert rms(steady) == pytest.approx(1.054 * 2.0 / np.sqrt(2), rel=2e-3)


def test_vdv_mtvv_and_crest_factor_of_a_pure_sine():
    _, a = sine(4.0, 1.5, seconds=16.0)
    # integral of (A sin)^4 over T = 3 A^4 T / 8
    assert vdv(a, FS) == pytest.approx((3 * 1.5 ** 4 * 16.0 / 8) ** 0.25, rel=1e-6)
    assert mtvv(a, FS) == pytest.approx(1.5 / np.sqrt(2), rel=5e-3)
    assert crest_factor(a) == pytest.approx(np.sqrt(2), rel=1e-3)
    np.testing.assert_allclose(running_rms(a, FS)[200:], 1.5 / np.sqrt(2), rtol=5e-3)


@pytest.mark.parametrize("f, k", [(1.0, 0.0078), (2.0, 0.038), (4.0, 0.196), (8.0, 0.079)])
def test_absorbed_power_of_sinusoids(f, k):
    assert abs(absorbed_power_response(f)) ** 2 == pytest.approx(k, rel=0.03)
    amplitude = 3.0 * FT                                      # 3 ft/s^2
    _, a = sine(f, amplitude, seconds=40.0)
    expected = abs(absorbed_power_response(f)) ** 2 * 3.0 ** 2 / 2
    assert absorbed_power(a, FS) == pytest.approx(expected, rel=0.02)


def test_parseval_between_time_and_psd_rms():
    rng = np.random.default_rng(2631)
    a = lowpass(rng.normal(size=6000), FS, 20.0)
    import scipy.signal
    f, psd = scipy.signal.welch(a, fs=FS, nperseg=1024)
    assert np.sqrt(np.trapezoid(psd, f)) == pytest.approx(rms(a), rel=0.03)


def test_lowpass_keeps_a_5_hz_sine_and_removes_a_40_hz_one():
    t, slow = sine(5.0, 1.0, 10.0)
    fast = np.sin(2 * np.pi * 40.0 * t)
    filtered = lowpass(slow + fast, FS, 25.0)
    assert peak(filtered[300:-300] - slow[300:-300]) < 0.02


def test_psd_integrates_to_the_mean_square_parseval():
    from ridsim_sym.ride import psd
    rng = np.random.default_rng(3)
    fs = 150.0
    x = rng.normal(size=int(60 * fs))
    f, G = psd(x, fs)
    assert np.trapezoid(G, f) == pytest.approx(np.mean(x ** 2), rel=0.02)


def test_third_octave_band_rms_of_a_sine_is_its_rms_in_its_band():
    """A 4 Hz sine of amplitude 1.5: rms 1.5 / sqrt 2 in the 4 Hz band (3.55-4.47 Hz), nothing
    far away; the bands' total equals the signal's mean square."""
    from ridsim_sym.ride import band_rms, psd, third_octave_centres
    fs, amplitude = 150.0, 1.5
    t = np.arange(0, 64.0, 1 / fs)
    x = amplitude * np.sin(2 * np.pi * 4.0 * t)
    f, G = psd(x, fs, segment_s=16.0)
    centres = third_octave_centres(0.5, 40.0)
    bands = band_rms(f, G, centres)
    k = int(np.argmin(np.abs(centres - 4.0)))
    assert centres[k] == pytest.approx(3.981, rel=1e-3)
    assert bands[k] == pytest.approx(amplitude / np.sqrt(2), rel=0.02)
    assert np.all(bands[np.abs(centres - 4.0) > 2.0] < 0.01 * bands[k])
    assert np.sqrt(np.sum(bands ** 2)) == pytest.approx(amplitude / np.sqrt(2), rel=0.02)
