"""Figures of a study archive, in the manner of the thesis's Figs 5.32-5.49: for a transient
course the seat vertical and hull pitch acceleration traces of every case on one plot, for a
random course their spectra (the seat's with the 1 h FDP boundary); and the kept metrics of
every case side by side."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..errors import InputError
from ..io import read_run
from ..io.archive import safe_id
from ..ride.fdp import fdp_psd
from ..ride.metrics import G, lowpass
from ..ride.spectra import psd
from .figures import _save

TRANSIENT_S = 5.0     # runs up to this long are drawn as traces, longer ones as spectra


def study_figures(path, info, labels, folder, cutoff=25.0) -> list[Path]:
    """Figures of the study archive at `path` (its table `info`, io.read_study); `labels` names
    each case (case number -> text) in the legends."""
    folder = Path(folder)
    figures = []
    groups: dict = {}
    for row in info["rows"]:
        if row["status"] == "ok":
            groups.setdefault((row["course"], row["speed_kmh"]), []).append(row)
    for (course, speed), rows in sorted(groups.items()):
        # the names come from the archive, which is untrusted input: a file name made of them
        # stays inside `folder` (no separators, no "..", nothing absolute)
        stem = safe_id(f"{info['name']}_{course}_{speed:g}kmh")
        title = f"{info['name']}: {course} at {speed:g} km/h"
        runs = [(row, _run(path, row["case"])) for row in rows]
        runs = [(row, run) for row, run in runs if run is not None]
        if runs:
            transient = rows[0]["t_end"] <= TRANSIENT_S
            fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
            for row, run in runs:
                label = labels[row["case"]]
                t = run["t"]
                fs = 1.0 / (t[1] - t[0])
                for ax, name, scale in ((axes[0], "seat_acc_y", G), (axes[1], "pitch_acc", 1.0)):
                    if name not in run["outputs"]:
                        continue
                    signal = lowpass(run["outputs"][name], fs, cutoff)
                    if transient:
                        ax.plot(t, signal / scale, lw=1.0, label=label)
                    else:
                        f, Gxx = psd(signal, fs)
                        keep = (f > 0) & (f <= cutoff)
                        ax.loglog(f[keep], Gxx[keep], lw=1.0, label=label)
            if transient:
                axes[0].set_ylabel("seat vertical (g)")
                axes[1].set_ylabel("hull pitch (rad/s²)")
            else:
                f = np.geomspace(1.0, cutoff, 200)
                axes[0].loglog(f, fdp_psd(f), "k--", lw=1.0, label="ISO 2631 FDP, 1 h")
                axes[0].set_ylabel("seat vertical PSD ((m/s²)²/Hz)")
                axes[1].set_ylabel("hull pitch PSD ((rad/s²)²/Hz)")
            for ax in axes:
                ax.grid(alpha=0.3, which="both")
            axes[0].legend(fontsize=7)
            kind, xlabel = ("traces", "time (s)") if transient else ("psd", "frequency (Hz)")
            figures.append(_save(fig, axes[-1], folder / f"{stem}_{kind}.png", title, xlabel))
        figures.append(_metrics_figure(rows, info, labels, folder / f"{stem}_metrics.png",
                                       title))
    return figures


def _metrics_figure(rows, info, labels, path, title):
    metrics = [m for m in info["metrics"] if any(r["metrics"].get(m) is not None for r in rows)]
    fig, axes = plt.subplots(len(metrics), 1, figsize=(8, 1.8 * len(metrics) + 1.5),
                             squeeze=False)
    names = [labels[r["case"]] for r in rows]
    for ax, metric in zip(axes[:, 0], metrics):
        values = [np.nan if r["metrics"].get(metric) is None else r["metrics"][metric]
                  for r in rows]
        ax.bar(range(len(rows)), values, color="C0")
        ax.set_ylabel(metric, fontsize=8)
        ax.set_xticks(range(len(rows)), [] if ax is not axes[-1, 0] else names,
                      rotation=30, ha="right", fontsize=7)
        ax.grid(alpha=0.3, axis="y")
    return _save(fig, axes[-1, 0], path, title, "")


def _run(path, case):
    try:
        return read_run(path, f"case-{case:04d}")
    except InputError:           # a study kept without traces has no runs to draw
        return None
