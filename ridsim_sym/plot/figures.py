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
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
