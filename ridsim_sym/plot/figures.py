"""Figures in the style of the thesis's: acceleration traces against time."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..ride.metrics import G, lowpass  # noqa: E402


def ride_traces(result, path, title="", cutoff=25.0):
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


def component_traces(result, path, title=""):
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
    for ax, (_, names, label, scale) in zip(axes[:, 0], panels):
        for name in names:
            ax.plot(result.t, result[name] / scale, lw=1.0, label=name.replace("_acc", ""))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if len(names) > 1:
            ax.legend(fontsize=7, ncol=5, loc="upper right")
    return _save(fig, axes[-1, 0], path, title)


def _save(fig, bottom_axis, path, title):
    """Time axis label on the bottom panel, title, layout, file; the figure is closed."""
    bottom_axis.set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
