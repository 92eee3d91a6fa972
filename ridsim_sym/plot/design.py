"""The figure of an optimisation (`ridsim optimize`): one objective, the objective of every
design in the order evaluated (a cross where a constraint is not met) with the best feasible
so far; two objectives, every feasible design evaluated and the front, the baseline marked."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def design_figure(problem, report: dict, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    objectives = [g.key for g in problem.objectives]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for m in report["models"]:
        label = f"MODEL {m['model']}" if m["model"] else "designs"
        rows = [r for r in m["history"] if r["status"] == "ok"]
        if len(objectives) == 1:
            n = np.arange(1, len(rows) + 1)
            values = np.array([r[objectives[0]] for r in rows], dtype=float)
            feasible = np.array([r["feasible"] for r in rows], dtype=bool)
            # the best feasible design so far (NaN until there is one)
            pick = np.nanmax if problem.objectives[0].sense == "max" else np.nanmin
            kept = np.where(feasible, values, np.nan)
            best = [pick(kept[:k + 1]) if feasible[:k + 1].any() else np.nan
                    for k in range(values.size)]
            line, = ax.plot(n[feasible], values[feasible], "o", ms=4, alpha=0.7,
                            label=f"{label}: feasible")
            ax.plot(n[~feasible], values[~feasible], "x", ms=5, alpha=0.7,
                    color=line.get_color(), label=f"{label}: a constraint not met")
            ax.plot(n, best, "-", color=line.get_color())
        else:
            rows = [r for r in rows if r["feasible"]]
            x = [r[objectives[0]] for r in rows]
            y = [r[objectives[1]] for r in rows]
            dots = ax.scatter(x, y, s=14, alpha=0.5, label=f"{label}: feasible, evaluated")
            front = m.get("front", [])
            ax.plot([f["values"][objectives[0]] for f in front],
                    [f["values"][objectives[1]] for f in front], "-o", ms=5,
                    color=dots.get_facecolor()[0][:3], label=f"{label}: front")
            base = m["baseline"]["values"]
            ax.plot(base[objectives[0]], base[objectives[1]], "k*", ms=12, label="baseline")
    if len(objectives) == 1:
        ax.set_xlabel("design evaluated")
        ax.set_ylabel(objectives[0])
    else:
        ax.set_xlabel(f"{objectives[0]} ({problem.objectives[0].sense})")
        ax.set_ylabel(f"{objectives[1]} ({problem.objectives[1].sense})")
    ax.set_title(f"ridsim optimize: {problem.name}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
