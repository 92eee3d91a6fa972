"""Ride metrics against the standards' check values and closed forms for sinusoids."""
import numpy as np
import pytest

from ridsim_sym.ride.absorbed_power import (FT, absorbed_power, filter_response, lee_pradko_K,
                                            power_weight)
from ridsim_sym.ride.iso2631 import (crest_factor, mtvv, rms, running_rms, vdv,
                                     vibration_total_value, weighted, weighting)
from ridsim_sym.ride.metrics import lowpass, lowpass_power_gain, peak, trace_metrics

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


def eq_1_7_by_complex_arithmetic(f):
    """Eq 1.7 as data_and_targets.md writes it, K = -1.356 k1 Im[N(jw)/D(jw)] / w, built from
    the polynomials' coefficients as complex numbers (not the module's real-part algebra)."""
    # F1, F3 even and F2, F4 odd in w: N(jw) = F1 + j F2 and D(jw) = F3 + j F4
    w = 2 * np.pi * f
    F1 = np.polynomial.Polynomial([1.0, 0, -0.44600722e-2, 0, 0.17583343e-5, 0, -0.10245296e-9])
    F2 = np.polynomial.Polynomial([0, 0.10543059, 0, -0.93394367e-4, 0, 0.12881887e-7])
    F3 = np.polynomial.Polynomial([1.0, 0, -0.56104406e-2, 0, 0.37667129e-5, 0, -0.45416156e-9])
    F4 = np.polynomial.Polynomial([0, 0.10543059, 0, -0.17946748e-3, 0, 0.5172811e-7, 0,
                                   -0.21179193e-11])
    ratio = complex(F1(w), F2(w)) / complex(F3(w), F4(w))
    return -1.356 * 4.35373 * ratio.imag / w


@pytest.mark.parametrize("f, k", [(1.0, 0.0091), (2.0, 0.0456), (4.0, 0.189), (8.0, 0.0632),
                                  (16.0, 0.0163)])
def test_eq_1_7_K_at_the_check_frequencies(f, k):
    """Eq 1.7's K against an independent evaluation (complex arithmetic on the polynomials) and
    the values data_and_targets.md quotes for the reading argued in ride/absorbed_power.py."""
    assert lee_pradko_K(f) == pytest.approx(eq_1_7_by_complex_arithmetic(f), rel=1e-12)
    assert lee_pradko_K(f) == pytest.approx(k, rel=0.01)


def test_eq_1_7_reading_is_positive_with_one_peak_near_the_filters():
    """The reading's structure: K > 0 over 0.1-100 Hz, one maximum of about 0.204 W/(ft/s^2)^2
    near 4.6 Hz (the NRMM filter's, fitted to the same curve, 0.208 at 4.46 Hz), and the roll-off
    of a damped body, K f^2 rising towards a limit (K ~ 1/w^2)."""
    f = np.geomspace(0.1, 100.0, 4000)
    K = lee_pradko_K(f)
    assert np.all(K > 0)
    top = int(np.argmax(K))
    assert K[top] == pytest.approx(0.204, abs=0.002) and f[top] == pytest.approx(4.62, abs=0.05)
    assert np.sum(np.diff(np.sign(np.diff(K))) != 0) == 1           # a single extremum
    h = power_weight(f, "filter")
    assert h.max() == pytest.approx(K.max(), rel=0.03)
    tail = K[f > 40] * f[f > 40] ** 2
    assert np.all(np.diff(tail) > 0) and tail[-1] / tail[0] < 1.2


@pytest.mark.parametrize("form", ["lee-pradko", "filter"])
@pytest.mark.parametrize("f", [1.0, 2.0, 4.0, 8.0, 16.0])
def test_absorbed_power_of_sinusoids_is_the_weight_times_the_mean_square(form, f):
    """A sine of 3 ft/s^2 amplitude absorbs weight(f) x 4.5 (ft/s^2)^2, by either form."""
    _, a = sine(f, 3.0 * FT, seconds=40.0)
    assert absorbed_power(a, FS, form=form) == pytest.approx(power_weight(f, form) * 4.5,
                                                             rel=0.02)


@pytest.mark.parametrize("f, k", [(1.0, 0.0078), (2.0, 0.038), (4.0, 0.196), (8.0, 0.079),
                                  (16.0, 0.0195)])
def test_filter_form_matches_the_nrmm_filter(f, k):
    assert abs(filter_response(f)) ** 2 == pytest.approx(k, rel=0.03)
    assert power_weight(f, "filter") == pytest.approx(abs(filter_response(f)) ** 2, rel=1e-12)


def test_the_two_forms_differ_as_the_curves_do():
    """At 1-2 Hz the filter is 14-16 % under eq 1.7, at 8 Hz 25 % over it (data_and_targets.md)."""
    ratio = lambda f: power_weight(f, "filter") / power_weight(f, "lee-pradko")
    assert 0.83 < ratio(1.0) < 0.86 and 0.83 < ratio(2.0) < 0.86
    assert ratio(8.0) == pytest.approx(1.25, abs=0.01)


def test_an_unknown_absorbed_power_form_is_refused():
    from ridsim_sym.errors import InputError
    with pytest.raises(InputError, match="lee-pradko"):
        absorbed_power(np.zeros(10), FS, form="pradko")


def test_time_and_spectral_low_pass_agree_on_a_broadband_signal():
    """One low-pass: the mean square the time route keeps (lowpass, forward and backward) is
    what the spectral route's weight (lowpass_power_gain) keeps, here on white noise at 150 Hz
    whose power lies largely above 25 Hz (the spectral route used the one-pass analog
    1 / (1 + (f/25)^8), 2x the time route's weight at 25 Hz)."""
    rng = np.random.default_rng(25)
    x = rng.normal(size=int(600 * FS))
    kept = np.mean(lowpass(x, FS) ** 2)
    f = np.linspace(0, FS / 2, 20001)
    expected = np.mean(x ** 2) * np.trapezoid(lowpass_power_gain(f), f) / (FS / 2)
    assert kept == pytest.approx(expected, rel=0.01)
    assert lowpass_power_gain(25.0) == pytest.approx(0.25)


# ISO 2631-1 Table A.1's factors (x 1000) of the additional weightings, 0.1-80 Hz by third
# octaves, as transcribed in the public ISO2631Analyzer code (a Python ride-vibration tool's
# frequency_weightings table); its Wj at 4 Hz reads 528 where the standard's transfer function
# gives 627.6 (+1.5 dB: a transcription slip, 628 in the standard), replaced here.
THIRD_OCTAVES = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5,
                 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80]
TABLE_A1 = {
    "Wc": [62.4, 97.2, 158, 243, 364, 527, 708, 843, 929, 972, 991, 1000, 1007, 1012, 1017, 1022,
           1024, 1013, 974, 891, 776, 647, 512, 409, 325, 256, 199, 156, 118, 84.4],
    "We": [62.5, 97.5, 159, 245, 368, 536, 723, 862, 939, 941, 880, 772, 632, 512, 409, 323, 253,
           202, 160, 125, 100, 80.1, 62.5, 50.0, 39.9, 31.6, 24.7, 19.4, 14.8, 10.5],
    "Wj": [31.0, 48.3, 78.5, 120, 181, 262, 351, 417, 458, 478, 484, 485, 483, 482, 489, 524, 628,
           793, 946, 1017, 1030, 1026, 1018, 1012, 1007, 1001, 991, 972, 931, 843],
}


@pytest.mark.parametrize("name", sorted(TABLE_A1))
def test_additional_weightings_agree_with_the_standards_table_within_0_1_db(name):
    gain = np.abs(weighting(np.array(THIRD_OCTAVES), name)) * 1000
    np.testing.assert_array_less(np.abs(20 * np.log10(gain / np.array(TABLE_A1[name]))), 0.1)


def test_vibration_total_value_weights_fore_aft_by_1_4():
    assert vibration_total_value({"x": 1.0, "z": 2.0}) == pytest.approx(np.sqrt(1.96 + 4.0))
    assert vibration_total_value({"z": 0.7}) == pytest.approx(0.7)


def test_trace_metrics_carry_both_forms_the_fore_aft_seat_and_the_vtv():
    """A 2 Hz vertical and a 1 Hz fore-aft sine at the seat: every key the issue names, the
    default form in absorbed_power_w, the fore-aft rms weighted Wd, a_v = sqrt((1.4 a_x)^2 +
    a_z^2) and a crest factor of sqrt 2."""
    t = np.arange(0, 30.0, 1 / FS)
    z, x = 2.0 * np.sin(2 * np.pi * 2.0 * t), 1.0 * np.sin(2 * np.pi * 1.0 * t)
    outputs = {"seat_acc_y": z, "seat_acc_x": x, "hull_acc_y": z, "pitch_acc": x}
    m = trace_metrics(t, outputs, window=(5.0, 25.0))
    assert m["absorbed_power_w"] == m["absorbed_power_lee_pradko_w"]
    assert m["absorbed_power_filter_w"] / m["absorbed_power_w"] == pytest.approx(
        power_weight(2.0, "filter") / power_weight(2.0, "lee-pradko"), rel=0.01)
    assert m["seat_fore_aft_wd_rms_m_s2"] == pytest.approx(abs(weighting(1.0, "Wd")) / np.sqrt(2),
                                                           rel=0.01)
    assert m["seat_vtv_m_s2"] == pytest.approx(np.hypot(1.4 * m["seat_fore_aft_wd_rms_m_s2"],
                                                        m["seat_wk_rms_m_s2"]), rel=1e-12)
    assert m["seat_crest_factor"] == pytest.approx(np.sqrt(2), rel=0.01)
    assert m["seat_mtvv_m_s2"] == pytest.approx(m["seat_wk_rms_m_s2"], rel=0.01)
    by_filter = trace_metrics(t, outputs, window=(5.0, 25.0), form="filter")
    assert by_filter["absorbed_power_w"] == m["absorbed_power_filter_w"]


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


def test_fdp_boundary_shape_vertical_and_horizontal():
    """Vertical: minimum over 4-8 Hz, twice it at 1 Hz ((4/f)^1/2), ten times at 80 Hz (f/8);
    horizontal: minimum over 1-2 Hz, 40 times at 80 Hz (f/2); nothing outside 1-80 Hz."""
    from ridsim_sym.ride.fdp import boundary_minimum, fdp_band_rms
    a = boundary_minimum(1.0)
    assert a == pytest.approx(1.18)
    f = np.array([1.0, 4.0, 6.3, 8.0, 80.0, 0.5, 100.0])
    np.testing.assert_allclose(fdp_band_rms(f)[:5], a * np.array([2.0, 1.0, 1.0, 1.0, 10.0]))
    assert np.all(np.isnan(fdp_band_rms(f)[5:]))
    h = boundary_minimum(1.0, "horizontal")
    np.testing.assert_allclose(fdp_band_rms([1.0, 2.0, 80.0], axis="horizontal"),
                               h * np.array([1.0, 1.0, 40.0]))


def test_fdp_boundary_falls_with_exposure_time_and_interpolates_log_log():
    from ridsim_sym.ride.fdp import FDP_VERTICAL, boundary_minimum
    hours = sorted(FDP_VERTICAL)
    values = [boundary_minimum(h) for h in hours]
    assert values == pytest.approx([FDP_VERTICAL[h] for h in hours], rel=1e-12)
    assert np.all(np.diff(values) < 0)
    between = boundary_minimum(np.sqrt(8.0 * 16.0))          # geometric mean of 8 h and 16 h
    assert between == pytest.approx(np.sqrt(0.315 * 0.212), rel=1e-12)
    with pytest.raises(ValueError, match="outside"):
        boundary_minimum(48.0)


def test_fdp_psd_has_slopes_2m_minus_1_and_integrates_back_to_the_band_rms():
    """Eq 1.10: segments of slope m become PSD slopes 2m - 1 (-2, -1, +1 for m = -1/2, 0, 1);
    integrating the PSD boundary over each 1/3-octave band gives the band boundary back
    (the 0.23 f band width of eq 1.9 is the base-10 band's 0.2308 f), to 3 % in the bands
    that straddle a corner of the boundary (7.94 Hz: flat below 8 Hz, rising above)."""
    from ridsim_sym.ride.fdp import fdp_band_rms, fdp_psd
    from ridsim_sym.ride.spectra import band_rms, third_octave_centres
    for lo, hi, slope in ((1.2, 3.5, -2.0), (4.2, 7.5, -1.0), (9.0, 70.0, 1.0)):
        assert np.log(fdp_psd(hi) / fdp_psd(lo)) / np.log(hi / lo) == pytest.approx(slope)
    f = np.geomspace(1.0, 80.0, 4000)
    centres = third_octave_centres(1.6, 50.0)
    np.testing.assert_allclose(band_rms(f, fdp_psd(f), centres), fdp_band_rms(centres),
                               rtol=0.03)


def test_a_sine_on_the_1_h_fdp_boundary_fills_its_band_to_the_boundary():
    from ridsim_sym.ride.fdp import fdp_band_rms
    from ridsim_sym.ride.spectra import band_rms, psd
    fs, f0 = 150.0, 6.3
    t = np.arange(0, 64.0, 1 / fs)
    a = fdp_band_rms(f0)
    f, Gxx = psd(np.sqrt(2) * a * np.sin(2 * np.pi * f0 * t), fs)
    assert band_rms(f, Gxx, [f0])[0] == pytest.approx(a, rel=0.02)


def test_importing_the_plots_leaves_the_backend_and_a_figure_comes_back_without_a_path():
    """A notebook user's matplotlib backend is theirs; without a path a figure function
    returns the open Figure to show inline."""
    import subprocess
    import sys
    script = ("import matplotlib; matplotlib.use('svg'); import ridsim_sym.plot, "
              "ridsim_sym.cli; print(matplotlib.get_backend())")
    child = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert child.stdout.strip() == "svg", child.stderr
    import matplotlib.figure
    from ridsim_sym.plot import frequency_response
    f = np.linspace(0.5, 30, 50)
    figure = frequency_response(f, 1 / (1 + 1j * f), title="a first-order lag")
    assert isinstance(figure, matplotlib.figure.Figure) and len(figure.axes) == 2


def test_a_run_plots_itself_titled_with_its_models_and_the_sag_panel_says_taut_or_sagging():
    import matplotlib.figure
    from ridsim_sym import pipeline
    from ridsim_sym.plot import component_traces
    from ridsim_sym.plot.figures import run_title
    case = pipeline.prepare("m113a1-B", "half-round-6in", speed_kmh=14.3)
    result = pipeline.run(case, 0.5)[0]
    title = run_title(case.vehicle.spec, case.course.name, 14.3)
    assert title == ("m113a1-B MODEL III (adaptive-spring wheels, track 2) over half-round-6in "
                     "at 14.3 km/h")
    figure = result.plot(title=title)
    assert isinstance(figure, matplotlib.figure.Figure) and len(figure.axes) == 3
    assert figure.texts[0].get_text() == title
    sag = component_traces(result).axes[-1]
    assert sag.get_ylabel() == "upper strand sag (m)"
    assert "sagging" in [t.get_text() for t in sag.get_legend().get_texts()]


def test_the_band_chart_is_band_rms_against_the_fdp_boundary_in_its_own_form():
    """A 5 Hz sine of rms a puts a (to 2 %) in the 5 Hz bar and nearly nothing beyond its
    neighbours; the boundary drawn is fdp_band_rms at the band centres."""
    from ridsim_sym.plot import band_spectrum
    from ridsim_sym.ride.fdp import fdp_band_rms
    fs, a = 150.0, 0.3
    t = np.arange(0, 60, 1 / fs)

    class Run(dict):                    # what band_spectrum reads of a Result
        pass

    run = Run(seat_acc_y=np.sqrt(2) * a * np.sin(2 * np.pi * 5.0 * t))
    run.t, run.outputs = t, dict(run)
    ax = band_spectrum(run).axes[0]
    heights = np.array([bar.get_height() for bar in ax.patches])
    labels = [tick.get_text() for tick in ax.get_xticklabels()]
    five = labels.index("5.01")
    assert heights[five] == pytest.approx(a, rel=0.02)
    assert np.delete(heights, [five - 1, five, five + 1]).max() < 0.05 * a
    centres = np.array([float(x) for x in labels])
    np.testing.assert_allclose(ax.lines[0].get_ydata(), fdp_band_rms(centres), rtol=0.01)


def test_every_figure_draws_into_the_callers_figure_or_axes(tmp_path):
    """Multi-panel figures lay their panels out in a given (Sub)Figure, one-panel figures
    draw on a given Axes; the caller's figure is left open and laid out by the caller, and
    a path saves the whole of it."""
    import matplotlib.pyplot as plt
    from ridsim_sym import pipeline
    from ridsim_sym.plot import (band_spectrum, component_traces, frequency_response,
                                 ride_traces, spectra)
    case = pipeline.prepare("m113a1-B", "half-round-6in", speed_kmh=14.3)
    result = pipeline.run(case, 1.0)[0]
    figure = plt.figure(figsize=(16, 12))
    grid = figure.subfigures(2, 3)
    for drawn, sub, panels in ((ride_traces(result, fig=grid[0, 0]), grid[0, 0], 3),
                               (component_traces(result, fig=grid[0, 1]), grid[0, 1], 3),
                               (spectra(result, fig=grid[0, 2]), grid[0, 2], 2),
                               (frequency_response(np.linspace(1, 10, 9), np.ones(9),
                                                   fig=grid[1, 0]), grid[1, 0], 2)):
        assert drawn is sub and len(sub.axes) == panels
    ax = grid[1, 1].subplots()
    assert band_spectrum(result, ax=ax) is grid[1, 1] and len(ax.patches) > 10
    assert len(figure.axes) == 11                       # nothing drawn outside the grid
    path = tmp_path / "all.png"
    assert band_spectrum(result, path, ax=grid[1, 2].subplots()) == path
    assert plt.fignum_exists(figure.number) and path.stat().st_size > 50_000
    plt.close(figure)


def test_the_seats_fore_aft_acceleration_is_the_pitch_seen_at_the_seat():
    """seat_acc_x of a rigid seat at (a0, b0) on a hull at constant forward speed:
    d2/dt2 (a0 cos th - b0 sin th) = -a0 (th'' sin th + th'^2 cos th) - b0 (th'' cos th -
    th'^2 sin th), at a pitched, pitching state (the model's output against the closed form)."""
    from ridsim_sym import pipeline
    case = pipeline.prepare("examples/two-axle.toml", "flat", compile_c=False)
    names = case.model.coordinate_names
    q, qd, qdd = (np.zeros(len(names)) for _ in range(3))
    k = names.index("theta_h")
    q[k], qd[k], qdd[k] = 0.05, 0.3, -2.0
    values = case.model.functions["outputs"](0.0, q, qd, qdd, case.p)
    out = float(values[case.model.output_names.index("seat_acc_x")])
    seat = case.vehicle.spec["seat"]
    a0, b0 = seat["a"], seat["b"]
    th, w, dw = 0.05, 0.3, -2.0
    expected = -a0 * (dw * np.sin(th) + w ** 2 * np.cos(th)) - b0 * (dw * np.cos(th)
                                                                    - w ** 2 * np.sin(th))
    assert out == pytest.approx(expected, rel=1e-10)


# -- ISO 2631-5:2018, multiple shocks (ride/iso2631_5.py) -----------------------------------------

# Annex D, Table D.1: the digital filter (fs = 256 Hz) that realises Formula 1, as transcribed by
# a public implementation's tests (jmrplens/phonometry); an independent check of the transfer
# function's constants
ANNEX_D_B = [-0.000005710, 0.000020010, 0.001373900, 0.014541920, 0.025152310, -0.014242050,
             -0.044262840, -0.008888510, 0.017715720, 0.010216420, 0.002030740, 0.000055980]
ANNEX_D_A = [1.0, -3.323217600, 4.256126150, -1.980417270, -1.488735470, 3.329511290,
             -2.949072140, 1.653403410, -0.635677800, 0.167519420, -0.028076980, 0.002348730]


def test_iso2631_5_seat_to_spine_transfer_is_annex_ds_filter():
    """Formula 1 (one zero, six poles) against the standard's own digital realisation of it
    (Annex D, 256 Hz): within 0.002 from 0.5 to 80 Hz (the standard accepts 0.04), unity at
    0 Hz, and the spine's resonance near 5 Hz (|H| 1.54)."""
    from scipy.signal import freqz
    from ridsim_sym.ride.iso2631_5 import seat_to_spine_transfer
    f = np.array([0.5, 1, 2, 4, 5, 8, 10, 20, 40, 60, 80])
    _, annex_d = freqz(ANNEX_D_B, ANNEX_D_A, worN=2 * np.pi * f / 256)
    ours = np.abs(seat_to_spine_transfer(f))
    assert np.max(np.abs(ours - np.abs(annex_d))) < 0.002
    assert abs(seat_to_spine_transfer(0.0)) == pytest.approx(1.0, abs=1e-15)
    assert ours[4] == pytest.approx(1.54, abs=0.01)


def test_iso2631_5_annex_c_worked_example():
    """Annex C: five 40 m/s^2 response peaks a day, from age 20 for 20 years at 120 days a
    year: D_zd = 55.97 m/s^2, R = 1.22 and P = 0.37 for the 82 kg man; NOTE 5, the 64 kg
    woman: S_d = 1.40 MPa and R = 0.962 (the standard prints 0.97; the public implementation
    that transcribed the example finds 0.9621 as well). R sums the years from the starting
    age (from a year later it would be 1.233)."""
    from ridsim_sym.ride import iso2631_5 as v
    d = v.dose([40.0] * 5)
    assert d == pytest.approx(55.97, abs=0.005)
    man = v.Exposure(days_per_year=120, years=20, start_age=20, sex="male")
    r_man = v.risk_factor(v.compressive_stress(d, "male"), man)
    assert r_man == pytest.approx(1.22, abs=0.005)
    assert v.injury_probability(r_man, "male") == pytest.approx(0.37, abs=0.01)
    woman = v.Exposure(days_per_year=120, years=20, start_age=20, sex="female")
    assert v.compressive_stress(d, "female") == pytest.approx(1.40, abs=0.005)
    assert v.risk_factor(v.compressive_stress(d, "female"), woman) == pytest.approx(0.962,
                                                                                   abs=0.001)
    with pytest.raises(ValueError, match="strength"):
        v.risk_factor(1.0, v.Exposure(years=200))


def test_iso2631_5_dose_of_a_sine_is_its_peaks_through_the_transfer():
    """A 1 Hz sine of 1 m/s^2 for 10 s: ten positive response peaks of |H(1 Hz)| each, so
    D_z = 1.07 x 10^(1/6) |H(1 Hz)| (within 0.5 %: the first peak carries the start); the
    daily dose of 8 h scales it by (28 800 / 10)^(1/6)."""
    from ridsim_sym.ride import iso2631_5 as v
    fs = 150.0
    t = np.arange(0, 10, 1 / fs)
    peaks = v.positive_peaks(v.spinal_response(np.sin(2 * np.pi * t), fs))
    assert peaks.size == 10
    h = abs(v.seat_to_spine_transfer(1.0))
    assert v.dose(peaks) == pytest.approx(1.07 * 10 ** (1 / 6) * h, rel=0.005)
    metrics = v.shock_metrics(np.sin(2 * np.pi * t), fs)
    assert metrics["seat_dz_m_s2"] == pytest.approx(v.dose(peaks))
    assert metrics["seat_sed_mpa"] == pytest.approx(0.029 * v.dose(peaks) * 2880 ** (1 / 6))
    assert v.positive_peaks(-np.abs(np.sin(2 * np.pi * t))).size == 0     # no positive peak
    assert v.shock_metrics(np.zeros(t.size), fs) == dict.fromkeys(v.SHOCK_KEYS, 0.0)  # at rest
    assert v.shock_metrics(np.sin(t), fs, np.zeros(t.size, bool)) == dict.fromkeys(
        v.SHOCK_KEYS, 0.0)                                                  # an empty window
