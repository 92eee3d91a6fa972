"""Figures in the style of the thesis's: acceleration traces against time, spectra against the
ISO 2631 FDP boundary (Figs 3.25-3.27), a ride metric against speed, frequency responses.

Every function takes `path` last among its data: given, the figure is written there, closed
and the path returned; None (the default), the open matplotlib Figure is returned (a notebook
shows it inline). Importing this never changes matplotlib's backend (the CLI picks Agg)."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..ride.fdp import fdp_band_rms, fdp_psd
from ..ride.metrics import G, lowpass
from ..ride.spectra import band_rms, psd, third_octave_centres


def run_title(spec: dict, course: str, speed_kmh: float) -> str:
    """What a run's figure is of: vehicle, MODEL, wheel and track models, course and speed."""
    from ..vehicles.vehicle import layout_label
    return f"{spec['name']} {layout_label(spec)} over {course} at {speed_kmh:g} km/h"


def ride_traces(result, path=None, title="", cutoff=25.0):
    """Seat vertical (g), hull c.g. vertical (g) and hull pitch (rad/s^2) accelerations."""
    fs = 1.0 / (result.t[1] - result.t[0])
    rows = [("seat_acc_y", G, "seat vertical (g)"), ("hull_acc_y", G, "hull c.g. vertical (g)"),
            ("pitch_acc", 1.0, "hull pitch (rad/s²)")]
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 7), sharex=True)
    for ax, (name, scale, label) in zip(axes, rows):
        ax.plot(result.t, result[name] / scale, color="0.75", lw=0.8, label="unfiltered")
        ax.plot(result.t, lowpass(result[name], fs, cutoff) / scale, color="C0", lw=1.2,
                label=f"{cutoff:g} Hz low-pass")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    return _save(fig, axes[-1], path, title)


def component_traces(result, path=None, title=""):
    """Road-arm angular accelerations (or road wheel vertical accelerations), and track tension
    and sag when a track is fitted."""
    arms = sorted(n for n in result.outputs if n.startswith("arm") and n.endswith("_acc"))
    panels = [("arms", arms, "road arm (rad/s²)", 1.0)] if arms else []
    if "track_tension" in result.outputs:
        panels.append(("tension", ["track_tension"], "track tension (kN)", 1e3))
        panels.append(("sag", ["track_sag"], "upper strand sag (m)", 1.0))
    if not panels:
        return None
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.4 * len(panels)), sharex=True,
                             squeeze=False)
    for ax, (kind, names, label, scale) in zip(axes[:, 0], panels):
        for name in names:
            ax.plot(result.t, result[name] / scale, lw=1.0, label=name.replace("_acc", ""))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if kind == "sag":
            # the strand is taut (sag 0, tension carried straight) or hangs with a sag: the
            # trace jumps between the two; shade the sagging stretches and say so
            sagging = np.asarray(result["track_sag"]) > 0
            ax.fill_between(result.t, 0, 1, where=sagging, transform=ax.get_xaxis_transform(),
                            color="C1", alpha=0.15, label="sagging")
            ax.text(0.01, 0.92, "unshaded: taut, sag 0", transform=ax.transAxes, fontsize=7,
                    va="top")
            ax.legend(fontsize=7, loc="upper right")
        if len(names) > 1:
            ax.legend(fontsize=7, ncol=5, loc="upper right")
    return _save(fig, axes[-1, 0], path, title)


def spectra(result, path=None, title="", exposure_h=1.0, cutoff=25.0):
    """Seat vertical acceleration PSD with the ISO 2631 FDP boundary for `exposure_h` hours
    (eq 1.10), and hull pitch acceleration PSD; both of the 25 Hz filtered traces."""
    fs = 1.0 / (result.t[1] - result.t[0])
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    panels = [("seat_acc_y", "seat vertical PSD ((m/s²)²/Hz)"),
              ("pitch_acc", "hull pitch PSD ((rad/s²)²/Hz)")]
    for ax, (name, label) in zip(axes, panels):
        if name not in result.outputs:
            ax.set_axis_off()
            continue
        f, Gxx = psd(lowpass(result[name], fs, cutoff), fs)
        keep = (f > 0) & (f <= cutoff)
        ax.loglog(f[keep], Gxx[keep], color="C0", lw=1.2, label="simulated")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
    if "seat_acc_y" in result.outputs:
        f = np.geomspace(1.0, cutoff, 200)
        axes[0].loglog(f, fdp_psd(f, exposure_h), color="C3", lw=1.2, ls="--",
                       label=f"ISO 2631 FDP, {exposure_h:g} h")
        axes[0].legend(fontsize=8)
    return _save(fig, axes[-1], path, title, "frequency (Hz)")


def band_spectrum(result, path=None, title="", exposure_h=1.0, cutoff=25.0, output="seat_acc_y"):
    """The seat's vertical acceleration as rms per 1/3-octave band (1-20 Hz; of the 25 Hz
    filtered trace), against the ISO 2631 FDP boundary for `exposure_h` hours, which is
    defined in that form: a band over the boundary is where the exposure limits the ride."""
    fs = 1.0 / (result.t[1] - result.t[0])
    f, Gxx = psd(lowpass(result[output], fs, cutoff), fs)
    centres = third_octave_centres(1.0, min(20.0, cutoff))
    rms = band_rms(f, Gxx, centres)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.bar(np.arange(centres.size), rms, color="C0", width=0.7, label="simulated, band rms")
    ax.plot(np.arange(centres.size), fdp_band_rms(centres, exposure_h), color="C3", ls="--",
            marker="_", markersize=14, lw=1.2, label=f"ISO 2631 FDP, {exposure_h:g} h")
    ax.set_xticks(np.arange(centres.size), [f"{c:.3g}" for c in centres], rotation=45)
    ax.set_yscale("log")
    ax.set_ylabel("rms acceleration per 1/3-octave band (m/s²)")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize=8)
    return _save(fig, ax, path, title, "1/3-octave band centre (Hz)")


def speed_sweep(searches, path=None, title=""):
    """Limiting-speed searches (speeds.LimitingSpeed, one per sample of a random course): the
    metric at every speed tried, the limit (6 W or 2.5 g) and the speed where each curve
    crosses it."""
    fig, ax = plt.subplots(figsize=(7, 4))
    first = searches[0]
    for k, found in enumerate(searches):
        speeds, values = (np.array(v) for v in zip(*sorted(found.curve)))
        label = first.metric if len(searches) == 1 else f"{first.metric}, sample {k}"
        ax.plot(speeds, values, "o-", color=f"C{k % 10}", label=label)
        if found.speed_kmh is not None:
            ax.axvline(found.speed_kmh, color=f"C{k % 10}", ls=":",
                       label=f"{found.kind}-limiting speed {found.speed_kmh:.1f} km/h")
    ax.axhline(first.limit, color="C3", ls="--", label=f"limit {first.limit:g}")
    ax.set_ylabel({"absorbed_power_w": "average absorbed power (W)",
                   "seat_peak_g": "peak seat vertical acceleration (g)"}.get(first.metric,
                                                                             first.metric))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, ax, path, title, "speed (km/h)")


def course_spectra(path=None):
    """Displacement PSD of each synthetic random course (Welch, one-sided, against the spatial
    frequency) over the ISO 8608 classes A-H (class means, waviness 2), with each course's rms
    roughness and spectral parameters."""
    import scipy.signal

    from ..components.terrain import (ISO_8608_CLASSES, ISO_8608_N0, RANDOM_COURSES,
                                      random_course, rms_roughness)
    fig, ax = plt.subplots(figsize=(7, 5))
    n = np.logspace(-2, 1, 100)
    for label, gd0 in ISO_8608_CLASSES.items():
        ax.loglog(n, gd0 * (n / ISO_8608_N0) ** -2, color="0.8", lw=0.8)
        ax.text(n[-1], gd0 * (n[-1] / ISO_8608_N0) ** -2, f" {label}", color="0.5", fontsize=7,
                va="center")
    for k, (name, spec) in enumerate(RANDOM_COURSES.items()):
        profile = random_course(name)
        spacing = float(profile.x[1] - profile.x[0])
        # segments of a quarter of the course: seven averaged, Hann-windowed, half overlapping
        frequency, G = scipy.signal.welch(profile.y, fs=1 / spacing,
                                          nperseg=max(32, profile.y.size // 4))
        ax.loglog(frequency[1:], G[1:], color=f"C{k}", lw=1.4,
                  label=f"{name}: rms {rms_roughness(profile.y):.3f} m, waviness "
                        f"{spec['waviness']:g}, corner {spec['corner_wavelength']:g} m, "
                        f"{spec['length']:g} m every {spacing:g} m, seed 0")
    ax.set_ylabel("displacement PSD Gd (m³)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower left")
    return _save(fig, ax, path, "Synthetic courses against the ISO 8608 classes (grey)",
                 "spatial frequency n (cycle/m)")


def frequency_response(f_hz, response, path=None, title="", label="output", unit="-"):
    """Magnitude (log-log) and phase of a response per unit terrain elevation against
    frequency (StateSpace.profile_response of one output)."""
    fig, (magnitude, phase) = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                                           gridspec_kw={"height_ratios": [2, 1]})
    magnitude.loglog(f_hz, np.abs(response), color="C0", lw=1.4, label=label)
    magnitude.set_ylabel(f"|{label}| per m of profile ({unit}/m)")
    magnitude.grid(alpha=0.3, which="both")
    magnitude.legend(fontsize=8)
    phase.semilogx(f_hz, np.degrees(np.unwrap(np.angle(response))), color="C1", lw=1.2)
    phase.set_ylabel("phase (deg)")
    phase.grid(alpha=0.3, which="both")
    return _save(fig, phase, path, title, "frequency (Hz)")


def estimated_psd(f_hz, psd_values, path=None, title="", label="seat_acc_y",
                  exposure_h=1.0):
    """An acceleration PSD from the spectral estimate (ride/spectral.py) against frequency,
    with the ISO 2631 FDP boundary for `exposure_h` (as `spectra` draws a run's)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    band = (f_hz >= 0.5) & (f_hz <= 80.0)
    ax.loglog(f_hz[band], psd_values[band], color="C0", lw=1.4,
              label=f"{label}, spectral estimate")
    f = np.geomspace(1.0, 80.0, 200)                 # where the FDP boundary is defined
    ax.loglog(f, fdp_psd(f, exposure_h), color="C3", ls="--",
              label=f"ISO 2631 FDP, {exposure_h:g} h")
    ax.set_ylabel("PSD ((m/s²)²/Hz)")
    # the piecewise-linear profile has no content at multiples of speed / spacing (sinc^4
    # zeros): six decades below the peak are enough to read the rest
    ax.set_ylim(bottom=psd_values[band].max() * 1e-6)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, ax, path, title, "frequency (Hz)")


def _save(fig, bottom_axis, path, title, xlabel="time (s)"):
    """Axis label on the bottom panel, title, layout; then the file (the figure closed, the path
    returned) or, without a path, the figure itself."""
    bottom_axis.set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
