"""Microbenchmark of the contact and track components on the M113A1 (not a test: figures only).

For each wheel model and track model: compile time (cold, into a fresh cache), size of the
compiled library, cost of one right-hand side and of one Jacobian of the explicit ODE (what the
default integrator evaluates), and the 6" obstacle run (14.3 km/h, 2.5 s, default integrator),
side by side with the thesis's MicroVAX run times (data_and_targets.md sec 6: 224-541 s;
MODEL II, adaptive spring + track model 2: 293 s).
All in one process, so the ratios compare like with like.

    .venv/bin/python benchmarks/contact_and_track.py [--json] [--quick]
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

MICROVAX_OBSTACLE_S = {"range": (224.0, 541.0), "adaptive-spring+2": 293.0}


def measure(wheel, track, t_end=2.5):
    from ridsim_sym import pipeline
    case = pipeline.prepare("m113a1-B", "half-round-6in", wheel=wheel, track=track,
                            speed_kmh=14.3)
    info = case.model.build_info
    settled = pipeline.equilibrium(case)
    from ridsim_sym.bench import evaluation_costs
    residual_s, jacobian_s = evaluation_costs(case, np.concatenate([settled.q,
                                                                    np.zeros(case.model.n)]))
    start = time.perf_counter()
    result, *_ = pipeline.run(case, t_end)
    wall = time.perf_counter() - start
    library = Path(info.get("library", ""))
    # symbolic graph: the assembled DAE's own instructions, plus those of the shared
    # never-inlined contact and track Functions it calls (each generated once)
    from ridsim_sym.components.track import loop_function
    from ridsim_sym.components.wheels import contact_function
    nodes = {"ode": case.model.equations.ode_function().n_instructions(),
             "contact": contact_function(wheel, case.course).n_instructions()}
    if track not in ("none",):
        nodes["track_loop"] = loop_function(case.course, 5, bridging=track in ("2", "3")
                                            ).n_instructions()
    return {"wheel": wheel, "track": track, "compile_s": info.get("compile_s", 0.0),
            "library_kB": library.stat().st_size / 1e3 if library.is_file() else None,
            "residual_us": residual_s * 1e6, "jacobian_us": jacobian_s * 1e6,
            "graph_nodes": nodes, "obstacle_wall_s": wall, "nfevals": result.stats["nfevals"],
            "status": result.status}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--quick", action="store_true", help="point contact only")
    args = parser.parse_args()
    os.environ.setdefault("RIDSIM_CACHE", tempfile.mkdtemp(prefix="ridsim_bench_"))
    from ridsim_sym.components.wheels import MODELS
    wheels = ["point"] if args.quick else list(MODELS)
    cases = [("point", t) for t in ("none", "1", "2", "3", "4")]
    cases += [(w, "2") for w in wheels if w != "point"]
    rows = [measure(w, t) for w, t in cases]
    if args.json:
        print(json.dumps({"cases": rows, "microvax_obstacle_s": MICROVAX_OBSTACLE_S}, indent=1))
        return
    print(f"{'wheel':<20}{'track':>6}{'compile s':>11}{'lib kB':>9}{'nodes ode/contact/track':>25}"
          f"{'rhs us':>13}{'jacobian us':>13}{'6in run s':>11}{'rhs':>7}{'vs 293 s':>10}")
    for r in rows:
        g = r["graph_nodes"]
        sizes = f"{g['ode']}/{g['contact']}/{g.get('track_loop', 0)}"
        print(f"{r['wheel']:<20}{r['track']:>6}{r['compile_s']:>11.1f}{r['library_kB'] or 0:>9.0f}"
              f"{sizes:>25}"
              f"{r['residual_us']:>13.1f}{r['jacobian_us']:>13.1f}{r['obstacle_wall_s']:>11.2f}"
              f"{r['nfevals']:>7}{293.0 / r['obstacle_wall_s']:>9.0f}x")


if __name__ == "__main__":
    main()
