"""Prediction bands (`ridsim validate --bands`): how far the answers move over the estimates.

Every [[estimates]] entry of a vehicle file that names the parameters it sets and a `range`
(factors on its value, with the reason for the width) is sampled: a Latin hypercube of
`samples` points over those ranges (SALib's sampler; the unit cube is shared by name, so a
configuration scales its own estimate of the same name by its own range). Each configuration
runs its conditions at every point through the sweep engine (study.run_study: a local pool or
Dask, one resumable archive per configuration), point 0 being the file's values: the point
prediction. For every condition and metric the report gives the point prediction, the median
and the 5-95 % band over the samples, whether a disclosed target lies inside it, and the
estimates ranked by their first-order influence (SALib's RBD-FAST on the same hypercube).
The calibration set's natural frequencies (config B MODEL III) are banded the same way,
in-process (a static solution each).
"""
from __future__ import annotations

import fnmatch
import time
from pathlib import Path

import numpy as np

from .errors import InputError

METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")


def salib():
    try:
        from SALib.analyze import rbd_fast
        from SALib.sample import latin
    except ImportError:
        raise InputError("--bands needs SALib: pip install 'ridsim_sym[bands]'") from None
    return latin, rbd_fast


def sampled_estimates(spec: dict, names) -> list[dict]:
    """The vehicle's estimates that `validate --bands` varies in a model with parameters
    `names`: those with a range whose pattern matches at least one of them."""
    chosen = []
    for estimate in spec.get("estimates", []):
        pattern = estimate.get("parameters")
        if "range" in estimate and any(fnmatch.fnmatchcase(n, pattern) for n in names):
            chosen.append({"name": estimate["name"], "pattern": pattern,
                           "range": tuple(estimate["range"]),
                           "reason": estimate.get("range_reason", "")})
    return chosen


def hypercube(names, samples, seed):
    """`samples` points of the unit cube over `names` (SALib's Latin hypercube)."""
    latin, _ = salib()
    problem = {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}
    return problem, latin.sample(problem, samples, seed=seed)


def points(estimates, problem, unit) -> list[dict]:
    """Study points: the file's values (every pattern at scale 1) first, then one per sample
    row, each estimate scaled within its own range."""
    column = {name: k for k, name in enumerate(problem["names"])}
    nominal = {e["pattern"]: 1.0 for e in estimates}
    rows = [dict(nominal)]
    for u in unit:
        rows.append({e["pattern"]: float(e["range"][0] + u[column[e["name"]]]
                                         * (e["range"][1] - e["range"][0])) for e in estimates})
    return rows


def summarise(values, unit, problem, target=None, seed=0) -> dict:
    """Point prediction (values[0]), median and 5-95 % band of the samples (values[1:]; None
    for a failed run), whether `target` lies inside, and the first-order influence of each
    estimate (RBD-FAST), largest first."""
    _, rbd_fast = salib()
    point, samples = values[0], np.array([np.nan if v is None else v for v in values[1:]])
    ok = np.isfinite(samples)
    low, median, high = (np.percentile(samples[ok], q) for q in (5, 50, 95)) if ok.any() \
        else (np.nan,) * 3
    ranking = []
    if ok.sum() >= 8 and np.ptp(samples[ok]) > 0:
        # RBD-FAST's harmonics: 10 by default, fewer for a small sample (it degenerates when
        # they approach N / 2: every index 1)
        indices = rbd_fast.analyze(problem, unit[ok], samples[ok], M=min(10, int(ok.sum()) // 8),
                                   seed=seed)
        ranking = sorted(((name, float(s)) for name, s in zip(problem["names"], indices["S1"])),
                         key=lambda item: -item[1])
    return {"point": point, "median": float(median), "p5": float(low), "p95": float(high),
            "failed": int((~ok).sum()), "target": target,
            "inside": None if target is None else bool(low <= target <= high),
            "ranking": ranking}


def run_bands(conditions, samples, seed, executor, workers, folder, model="III",
              progress=None, frequencies_of=None) -> dict:
    """Bands over `conditions` [{vehicle, course, speed_kmh, t_end, label, targets: {metric:
    value}}]: one study per vehicle (archive `folder`/bands_<vehicle>.h5), then the summary.
    `frequencies_of` (one of the conditions' vehicles, and its frequency targets) bands its
    natural frequencies too."""
    from .components import course as load_course
    from .io.archive import read_study
    from .study import Study, run_study
    from .vehicles import vehicle as build, vehicle_path
    from .vehicles.files import load
    start = time.perf_counter()
    folder = Path(folder)
    vehicles = list(dict.fromkeys(c["vehicle"] for c in conditions))
    per_vehicle = {}
    for name in vehicles:
        parameters = build(name, load_course("flat"), model=model).model.parameters.names
        per_vehicle[name] = sampled_estimates(load(vehicle_path(name)), parameters)
    names = list(dict.fromkeys(e["name"] for v in per_vehicle.values() for e in v))
    if not names:
        raise InputError("no estimate of these vehicles names parameters and a range: "
                         "nothing to sample")
    problem, unit = hypercube(names, samples, seed)
    rows = []
    for name in vehicles:
        estimates = per_vehicle[name]
        own = [c for c in conditions if c["vehicle"] == name]
        runs = [{"course": c["course"], "speed_kmh": float(c["speed_kmh"]),
                 "t_end": float(c["t_end"])} for c in own]
        study = Study(f"bands_{Path(name).stem}", f"prediction bands of {name}: {samples} "
                      f"samples (seed {seed}) over {', '.join(e['name'] for e in estimates)}",
                      name, runs, [model], {e["pattern"]: "scale" for e in estimates}, "list",
                      metrics=METRICS, traces=False,
                      points=points(estimates, problem, unit))
        archive = folder / f"{study.name}.h5"
        run_study(study, archive, executor, workers, progress, replace_other=True)
        recorded = {r["case"]: r for r in read_study(archive)["rows"]}
        count = len(study.points)
        for k, condition in enumerate(own):
            cases = [recorded.get(k * count + i) for i in range(count)]
            for metric in METRICS:
                values = [None if c is None or c["status"] != "ok" else c["metrics"][metric]
                          for c in cases]
                rows.append({"condition": condition["label"], "metric": metric,
                             **summarise(values, unit, problem,
                                         condition.get("targets", {}).get(metric), seed)})
    if frequencies_of:
        vehicle, targets = frequencies_of
        rows += frequency_bands(vehicle, targets, per_vehicle[vehicle], problem, unit, model,
                                seed)
    return {"samples": samples, "seed": seed, "model": model,
            "estimates": {name: per_vehicle[name] for name in vehicles},
            "rows": rows, "wall_s": time.perf_counter() - start, "executor": executor.name}


def frequency_bands(vehicle, targets, estimates, problem, unit, model, seed) -> list[dict]:
    """The natural frequencies (secant, the targets' order) at every point, banded."""
    from . import pipeline
    from .validate import MODE_NAMES, frequencies
    from .study import overrides
    base = pipeline.prepare(vehicle, "flat", model=model, compile_c=False)
    names = base.model.parameters.names
    nominal, kinds = dict(zip(names, base.p)), {e["pattern"]: "scale" for e in estimates}
    table = []
    for point in points(estimates, problem, unit):
        case = pipeline.prepare(vehicle, "flat", model=model, compile_c=False,
                                overrides=overrides(point, kinds, names, nominal))
        table.append(frequencies(case))
    return [{"condition": f"{vehicle} MODEL {model} {mode} frequency", "metric": "f_hz",
             **summarise([row[k] for row in table], unit, problem, target, seed)}
            for k, (mode, target) in enumerate(zip(MODE_NAMES, targets))]


def markdown(report) -> str:
    lines = ["", f"## Prediction bands: {report['samples']} samples over the estimates "
                 f"(Latin hypercube, seed {report['seed']}), MODEL {report['model']}", "",
             "Estimates sampled (factor ranges on the file's values):", ""]
    for vehicle, estimates in report["estimates"].items():
        lines.append(f"- {vehicle}: " + "; ".join(f"{e['name']} x{e['range'][0]:g}-"
                                                   f"{e['range'][1]:g}" for e in estimates))
    lines += ["", "| condition | metric | point | median | 5-95 % band | target | inside | "
              "most influential (RBD-FAST S1) |", "|---|---|---|---|---|---|---|---|"]
    for r in report["rows"]:
        ranking = ", ".join(f"{n} {s:.2f}" for n, s in r["ranking"][:3]) or "-"
        target = "-" if r["target"] is None else f"{r['target']:.4g}"
        inside = "-" if r["inside"] is None else ("yes" if r["inside"] else "**no**")
        number = lambda v: "failed" if v is None or not np.isfinite(v) else f"{v:.4g}"
        lines.append(f"| {r['condition']} | {r['metric']} | {number(r['point'])} | "
                     f"{number(r['median'])} | {number(r['p5'])}-{number(r['p95'])} | {target} "
                     f"| {inside} | {ranking}" + (f"; {r['failed']} runs failed" if r["failed"]
                                                  else "") + " |")
    lines.append(f"\n({len(report['rows'])} rows, {report['wall_s']:.0f} s on "
                 f"{report['executor']})")
    return "\n".join(lines) + "\n"
