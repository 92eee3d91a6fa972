"""Figures in the style of the thesis's: acceleration traces against time, spectra against the
ISO 2631 FDP boundary (Figs 3.25-3.27), a ride metric against speed, frequency responses.

Every function takes `path` last among its data: given, the figure is written there, closed
and the path returned; None (the default), the open matplotlib Figure is returned (a notebook
shows it inline). Importing this never changes matplotlib's backend (the CLI picks Agg)."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..io.files import written
from ..ride.fdp import fdp_band_rms, fdp_psd
from ..ride.metrics import G, lowpass
from ..ride.spectra import band_rms, psd, third_octave_centres


def run_title(spec: dict, course: str, speed_kmh: float) -> str:
    """What a run's figure is of: vehicle, MODEL, wheel and track models, course and speed."""
    from ..vehicles.vehicle import layout_label
    return f"{spec['name']} {layout_label(spec)} over {course} at {speed_kmh:g} km/h"


def ride_traces(result, path=None, title="", cutoff=25.0, fig=None):
    """Seat vertical (g), hull c.g. vertical (g) and hull pitch (rad/s^2) accelerations."""
    fs = 1.0 / (result.t[1] - result.t[0])
    rows = [("seat_acc_y", G, "seat vertical (g)"), ("hull_acc_y", G, "hull c.g. vertical (g)"),
            ("pitch_acc", 1.0, "hull pitch (rad/s²)")]
    fig, axes, own = _panels(fig, None, len(rows), 1, (8, 7), sharex=True)
    for ax, (name, scale, label) in zip(axes, rows):
        ax.plot(result.t, result[name] / scale, color="0.75", lw=0.8, label="unfiltered")
        ax.plot(result.t, lowpass(result[name], fs, cutoff) / scale, color="C0", lw=1.2,
                label=f"{cutoff:g} Hz low-pass")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    return _save(fig, axes[-1], path, title, own=own)


def component_traces(result, path=None, title="", fig=None):
    """Road-arm angular accelerations (or road wheel vertical accelerations), and track tension
    and sag when a track is fitted."""
    arms = sorted(n for n in result.outputs if n.startswith("arm") and n.endswith("_acc"))
    panels = [("arms", arms, "road arm (rad/s²)", 1.0)] if arms else []
    if "track_tension" in result.outputs:
        panels.append(("tension", ["track_tension"], "track tension (kN)", 1e3))
        panels.append(("sag", ["track_sag"], "upper strand sag (m)", 1.0))
    if not panels:
        return None
    fig, axes, own = _panels(fig, None, len(panels), 1, (8, 2.4 * len(panels)), sharex=True,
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
    return _save(fig, axes[-1, 0], path, title, own=own)


def spectra(result, path=None, title="", exposure_h=1.0, cutoff=25.0, fig=None):
    """Seat vertical acceleration PSD with the ISO 2631 FDP boundary for `exposure_h` hours
    (eq 1.10), and hull pitch acceleration PSD; both of the 25 Hz filtered traces."""
    fs = 1.0 / (result.t[1] - result.t[0])
    fig, axes, own = _panels(fig, None, 2, 1, (8, 7), sharex=True)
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
    return _save(fig, axes[-1], path, title, "frequency (Hz)", own)


def band_spectrum(result, path=None, title="", exposure_h=1.0, cutoff=25.0, output="seat_acc_y",
                  fig=None, ax=None):
    """The seat's vertical acceleration as rms per 1/3-octave band (1-20 Hz; of the 25 Hz
    filtered trace), against the ISO 2631 FDP boundary for `exposure_h` hours, which is
    defined in that form: a band over the boundary is where the exposure limits the ride."""
    fs = 1.0 / (result.t[1] - result.t[0])
    f, Gxx = psd(lowpass(result[output], fs, cutoff), fs)
    centres = third_octave_centres(1.0, min(20.0, cutoff))
    rms = band_rms(f, Gxx, centres)
    fig, ax, own = _panels(fig, ax, 1, 1, (8, 4.5))
    ax.bar(np.arange(centres.size), rms, color="C0", width=0.7, label="simulated, band rms")
    ax.plot(np.arange(centres.size), fdp_band_rms(centres, exposure_h), color="C3", ls="--",
            marker="_", markersize=14, lw=1.2, label=f"ISO 2631 FDP, {exposure_h:g} h")
    ax.set_xticks(np.arange(centres.size), [f"{c:.3g}" for c in centres], rotation=45)
    ax.set_yscale("log")
    ax.set_ylabel("rms acceleration per 1/3-octave band (m/s²)")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize=8)
    return _save(fig, ax, path, title, "1/3-octave band centre (Hz)", own)


def speed_sweep(searches, path=None, title="", fig=None, ax=None):
    """Limiting-speed searches (speeds.LimitingSpeed, one per sample of a random course): the
    metric at every speed tried, the limit (6 W or 2.5 g) and the speed where each curve
    crosses it."""
    fig, ax, own = _panels(fig, ax, 1, 1, (7, 4))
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
    return _save(fig, ax, path, title, "speed (km/h)", own)


def nrmm_curves(report, path=None, title="", fig=None):
    """NRMM's two curves (nrmm.curves): the ride-limiting speed (6 W) against the rms
    roughness, the mean over the course samples with their range as a band and each sample as
    a dot; the shock-limiting speed (2.5 g) against the half-round height; with `nrmm --bands`
    each limit's 5-95 % interval hatched. A limit beyond the vehicle's speed range is drawn at
    the range's end as an open triangle."""
    low, top = report["bracket_kmh"]
    fig, (ride_ax, shock_ax), own = _panels(fig, None, 1, 2, (10, 4))
    ride = report["ride"]
    if ride:
        rms = np.array([r["rms_in"] for r in ride])
        none = lambda v: np.nan if v is None else v
        mean = np.array([none(r["speed_kmh"]) for r in ride])
        ride_ax.fill_between(rms, [none(r["min_kmh"]) for r in ride],
                             [none(r["max_kmh"]) for r in ride], color="C0", alpha=0.2,
                             label="range over samples")
        ride_ax.plot(rms, mean, "o-", color="C0", label="mean over samples")
        _interval(ride_ax, rms, ride, "C0")
        for r in ride:
            seeds = [v for v in r["by_seed"] if v is not None]
            ride_ax.plot([r["rms_in"]] * len(seeds), seeds, ".", color="C0", ms=4)
        _beyond(ride_ax, [(r["rms_in"], o) for r in ride for o in r["outcomes"]], low, top)
        ride_ax.set_xlabel("rms roughness (in), Table 3.1's definition")
        ride_ax.set_title(f"ride-limiting speed, 6 W at the {ride[0]['measured_at']}",
                          fontsize=10)
        # NRMM detrends: its rms of the same courses, on a second axis
        ratio = np.mean([r["rms_nrmm_in"] / r["rms_in"] for r in ride])
        twin = ride_ax.secondary_xaxis("top", functions=(lambda x: x * ratio,
                                                         lambda x: x / ratio))
        twin.set_xlabel(f"NRMM rms (in), wavelengths over 3 m removed (x{ratio:.2f})",
                        fontsize=8)
    shock = report["shock"]
    if shock:
        heights = [r["height_in"] for r in shock]
        shock_ax.plot(heights, [np.nan if r["speed_kmh"] is None else r["speed_kmh"]
                                for r in shock], "s-", color="C1", label="limiting speed")
        _interval(shock_ax, heights, shock, "C1")
        _beyond(shock_ax, [(r["height_in"], r["outcome"]) for r in shock], low, top)
        judged = ("spine-limiting speed, ISO 2631-5's R" if shock[0]["metric"] ==
                  "seat_r_factor" else "shock-limiting speed, 2.5 g")
        shock_ax.set_title(f"{judged} at the {shock[0]['measured_at']}",
                           fontsize=10)
    for ax in (ride_ax, shock_ax):
        ax.set_ylabel("speed (km/h)")
        ax.set_ylim(0, top * 1.08)
        ax.axhline(top, color="0.6", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    return _save(fig, shock_ax, path, title or "NRMM ride and shock curves",
                 "half-round obstacle height (in)", own)


def _interval(ax, x, rows, color):
    """A curve's 5-95 % intervals (`nrmm --bands`), hatched, where the rows have them."""
    if not any(r.get("p5_kmh") is not None for r in rows):
        return
    value = lambda r, key: np.nan if r.get(key) is None else r[key]
    ax.fill_between(x, [value(r, "p5_kmh") for r in rows], [value(r, "p95_kmh") for r in rows],
                    facecolor="none", edgecolor=color, hatch="///", lw=0.0,
                    label="5-95 % interval (estimates, forms, samples)")


def band_chart(bands, path=None, title="", fig=None):
    """Prediction bands (bands.run_bands): per metric, every condition's 5-95 % band over the
    estimates (bar), its median (dot), the point prediction (cross) and the disclosed target
    (star) where there is one; the natural frequencies as ratios to their targets."""
    metrics = list(dict.fromkeys(r["metric"] for r in bands["rows"]))
    fig, axes, own = _panels(fig, None, len(metrics), 1, (11, 2.6 * len(metrics) + 1.5),
                             squeeze=False)
    units = {"seat_peak_g": "seat peak (g)", "seat_rms_g": "seat rms (g)",
             "pitch_rms_rad_s2": "pitch rms (rad/s²)", "f_hz": "frequency / target"}
    for ax, metric in zip(axes[:, 0], metrics):
        rows = [r for r in bands["rows"] if r["metric"] == metric]
        scale = np.array([r["target"] if metric == "f_hz" else 1.0 for r in rows])
        value = lambda key, rows=rows, scale=scale: np.array(
            [np.nan if r[key] is None else r[key] for r in rows], dtype=float) / scale
        x = np.arange(len(rows))
        ax.vlines(x, value("p5"), value("p95"), color="C0", lw=5, alpha=0.4,
                  label="5-95 % band")
        ax.plot(x, value("median"), "o", color="C0", ms=4, label="median")
        ax.plot(x, value("point"), "x", color="k", ms=5, label="point prediction")
        targets = [(k, r["target"] / s) for k, (r, s) in enumerate(zip(rows, scale))
                   if r["target"] is not None]
        if targets:
            ax.plot(*zip(*targets), "*", color="C3", ms=10, label="target")
        ax.set_xticks(x, [r["condition"].replace(" MODEL III", "").replace(" frequency", "")
                          for r in rows], rotation=60, ha="right", fontsize=7)
        ax.set_ylabel(units.get(metric, metric), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4)
    return _save(fig, axes[-1, 0], path, title or f"Prediction bands over the estimates "
                 f"({bands['samples']} samples)", "", own)


def _beyond(ax, points, low, top):
    """Open triangles at the speed range's ends where a limit lies outside it."""
    above = [x for x, outcome in points if outcome == "above range"]
    below = [x for x, outcome in points if outcome == "below range"]
    if above:
        ax.plot(above, [top] * len(above), "^", mfc="none", color="C3",
                label=f"not limited below {top:g} km/h")
    if below:
        ax.plot(below, [low] * len(below), "v", mfc="none", color="C3",
                label=f"limited below {low:g} km/h")


def course_spectra(path=None, fig=None, ax=None):
    """Displacement PSD of each synthetic random course (Welch, one-sided, against the spatial
    frequency) over the ISO 8608 classes A-H (class means, waviness 2), with each course's rms
    roughness and spectral parameters."""
    import scipy.signal

    from ..components.terrain import (ISO_8608_CLASSES, ISO_8608_N0, RANDOM_COURSES,
                                      random_course, rms_roughness)
    fig, ax, own = _panels(fig, ax, 1, 1, (7, 5))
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
                 "spatial frequency n (cycle/m)", own)


def frequency_response(f_hz, response, path=None, title="", label="output", unit="-",
                       fig=None):
    """Magnitude (log-log) and phase of a response per unit terrain elevation against
    frequency (StateSpace.profile_response of one output)."""
    fig, (magnitude, phase), own = _panels(fig, None, 2, 1, (7, 6), sharex=True,
                                           gridspec_kw={"height_ratios": [2, 1]})
    magnitude.loglog(f_hz, np.abs(response), color="C0", lw=1.4, label=label)
    magnitude.set_ylabel(f"|{label}| per m of profile ({unit}/m)")
    magnitude.grid(alpha=0.3, which="both")
    magnitude.legend(fontsize=8)
    phase.semilogx(f_hz, np.degrees(np.unwrap(np.angle(response))), color="C1", lw=1.2)
    phase.set_ylabel("phase (deg)")
    phase.grid(alpha=0.3, which="both")
    return _save(fig, phase, path, title, "frequency (Hz)", own)


def estimated_psd(f_hz, psd_values, path=None, title="", label="seat_acc_y",
                  exposure_h=1.0, fig=None, ax=None):
    """An acceleration PSD from the spectral estimate (ride/spectral.py) against frequency,
    with the ISO 2631 FDP boundary for `exposure_h` (as `spectra` draws a run's)."""
    fig, ax, own = _panels(fig, ax, 1, 1, (7, 4.5))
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
    return _save(fig, ax, path, title, "frequency (Hz)", own)


def _panels(fig, ax, rows, columns, figsize, **options):
    """(figure, axes, own) to draw on: the caller's `ax` (one-panel figures take one), panels
    made in the caller's `fig` (an empty Figure or SubFigure), or a new figure of `figsize`
    (own: laid out, and closed once saved)."""
    if ax is not None:
        return ax.figure, ax, False
    own = fig is None
    fig = plt.figure(figsize=figsize) if own else fig
    return fig, fig.subplots(rows, columns, **options), own


def _save(fig, bottom_axis, path, title, xlabel="time (s)", own=True):
    """Axis label on the bottom panel, title, and, on a figure of its own, the layout; then the
    file (the figure closed if it is ours, the path returned) or, without a path, the
    figure."""
    bottom_axis.set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    if own:
        fig.tight_layout()
    if path is None:
        return fig
    try:
        with written(path) as scratch:           # whole or not at all (a full disk)
            (fig if own else fig.figure).savefig(scratch, dpi=120,
                                                 format=Path(path).suffix.lstrip(".") or None)
    finally:
        if own:
            plt.close(fig)
    return path


def force_path_chart(t, names, parts, shares, path=None, title="", top=8, fig=None):
    """The force path (solvers/force_path.py) of a run at the seat: the low-passed parts of the
    seat's vertical acceleration from rest (g) of the `top` contributions by their share of the
    peak, with their sum, against time; beside it each one's share of the peak and of the rms.
    `parts` (n_t, n_c), `shares` {name: (peak share, rms share)}."""
    order = sorted(range(len(names)), key=lambda c: -abs(shares[names[c]][0]))[:top]
    fig, axes, own = _panels(fig, None, 1, 2, (12, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    traces, bars = axes
    traces.plot(t, parts.sum(axis=1) / G, color="k", lw=1.6, label="seat (sum)")
    for c in order:
        traces.plot(t, parts[:, c] / G, lw=1.0, label=names[c])
    traces.set_xlabel("time (s)")
    traces.set_ylabel("part of the seat's vertical acceleration (g)")
    traces.grid(alpha=0.3)
    traces.legend(fontsize=7, loc="upper right")
    y = np.arange(len(order))
    bars.barh(y - 0.2, [shares[names[c]][0] for c in order], 0.4, label="share of the peak")
    bars.barh(y + 0.2, [shares[names[c]][1] for c in order], 0.4, label="share of the rms")
    bars.set_yticks(y, [names[c] for c in order], fontsize=7)
    bars.invert_yaxis()
    bars.axvline(0, color="k", lw=0.6)
    bars.grid(alpha=0.3, axis="x")
    bars.legend(fontsize=7)
    return _save(fig, traces, path, title, own=own)
