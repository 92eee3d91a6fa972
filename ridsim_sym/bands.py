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

Two more terms widen a ride metric's band, for the parameters are not all the model can get
wrong (docs/uncertainty.md):
- the model's form (FORMS): the thesis writes the same vehicle several credible ways (MODELs II
  and III, the wheel models it rates credible, track models 1-3, its eq 2.29 contact
  damping). Each form runs every condition at the file's values; the log deviations of the
  forms from the point prediction are read as draws of the model-form error, and their root
  mean square s_form is its standard deviation on the log scale;
- the course sample (SEEDS): a condition on a synthetic random course runs further samples at
  the file's values; the standard deviation of their logs about sample 0 is s_seed.
Each side of the parameter band then widens in quadrature on the log scale:
    ln(p95 / median) = sqrt(ln(p95_parameters / median)^2 + (Z_5_95 s)^2),  s^2 = s_form^2 + s_seed^2
and likewise below. Nothing in it is fitted to the disclosed data, so the coverage measured
there (`coverage`) is out of sample as it stands. A natural frequency's target is the thesis's
own MODEL III computation, not a measurement: its band is the parameters' alone.
"""
from __future__ import annotations

import fnmatch
import time
from pathlib import Path

import numpy as np

from .errors import InputError

METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")
# (MODEL, wheel model, track model) beside MODEL III with the file's adaptive spring and track 2:
# MODEL II (sec 4.3: 'good correlation with the measured ride data' at 20 and 29 km/h), the
# adaptive footprint and the rigid tread band (secs 4.3, 6.2 rate them with the adaptive spring
# as the credible wheel models), track models 1 and 3 (Table 4.9: each a defensible track), and
# MODEL III with the radial springs' damping as eq 2.29 writes it (the file's MODEL
# III-midpoint, where it has one: docs/speed_trends.md). A form the file does not have is left
# out.
FORMS = (("II", None, None), ("III", "adaptive-footprint", None), ("III", "tread-band", None),
         ("III", None, "1"), ("III", None, "3"), ("III-midpoint", None, None))
SEEDS = (1, 2, 3, 4)          # samples of a synthetic course beside sample 0
Z_5_95 = 1.6449               # the standard normal's 95th percentile: a 5-95 % band is +-Z sd


def salib():
    try:
        from SALib.analyze import rbd_fast
        from SALib.sample import latin
    except ImportError:
        raise InputError("--bands needs SALib: pip install 'ridsim_sym[bands]'") from None
    return latin, rbd_fast


def sampled_estimates(spec: dict, names) -> list[dict]:
    """The vehicle's estimates that `validate --bands` varies in a model with parameters
    `names`: those with a range whose pattern matches at least one of them, each over its own
    range or, in a calibrated vehicle, over the range the fit gave it."""
    chosen = []
    fitted = spec.get("calibration", {}).get("ranges", {})
    for estimate in spec.get("estimates", []):
        pattern = estimate.get("parameters")
        if "range" in estimate and any(fnmatch.fnmatchcase(n, pattern) for n in names):
            name = estimate["name"]
            chosen.append({"name": name, "pattern": pattern,
                           "range": tuple(fitted.get(name, estimate["range"])),
                           "reason": ("its 5-95 % range fitted by `ridsim calibrate`"
                                      if name in fitted else estimate.get("range_reason", ""))})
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
        # (a degenerate sample's 0/0 is SALib's NaN, not a warning on the user's stderr)
        with np.errstate(invalid="ignore", divide="ignore"):
            indices = rbd_fast.analyze(problem, unit[ok], samples[ok],
                                       M=min(10, int(ok.sum()) // 8), seed=seed)
        ranking = sorted(((name, float(s)) for name, s in zip(problem["names"], indices["S1"])
                          if np.isfinite(s)), key=lambda item: -item[1])
    return {"point": point, "median": float(median), "p5": float(low), "p95": float(high),
            "failed": int((~ok).sum()), "target": target,
            "inside": None if target is None else bool(low <= target <= high),
            "ranking": ranking}


def run_bands(conditions, samples, seed, executor, workers, folder, model="III",
              progress=None, frequency_sets=None, forms=(), seeds=(), other="aside") -> dict:
    """Bands over `conditions` [{vehicle, course, speed_kmh, t_end, label, targets: {metric:
    value}}]: one study per vehicle (archive `folder`/bands_<vehicle>.h5), then the summary.
    `frequency_sets` (validate.frequency_sets(): disclosed frequency tables, each a vehicle
    layout and its targets) bands those natural frequencies too, each over the estimates that
    reach its model; the coverage is counted over all rows, by table (a condition's `family`,
    "field" by default) and over the rows whose targets no estimate was fitted to (a
    condition's `calibrated`). `forms` ((MODEL, wheel, track), None for the file's) and `seeds`
    (further samples of a synthetic course) widen the ride metrics' bands (the module's
    docstring), each in studies of their own beside the bands'. A study archive there of
    other samples or inputs is moved aside (`other` "aside") or deleted ("delete")."""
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
        run_study(study, archive, executor, workers, progress, other=other)
        recorded = {r["case"]: r for r in read_study(archive)["rows"]}
        count = len(study.points)
        alternatives = _alternatives(name, own, model, forms, seeds, executor, workers, folder,
                                     progress, other)
        for k, condition in enumerate(own):
            cases = [recorded.get(k * count + i) for i in range(count)]
            for metric in METRICS:
                values = [_metric(c, metric) for c in cases]
                row = summarise(values, unit, problem, condition.get("targets", {}).get(metric),
                                seed)
                rows.append({"condition": condition["label"], "metric": metric,
                             "family": condition.get("family", "field"),
                             "calibrated": condition.get("calibrated", False),
                             **widen(row, {kind: [_metric(c, metric) for c in runs]
                                           for kind, runs in alternatives[k].items()})})
    for entry in frequency_sets or ():             # modes only: about a minute in all
        rows += frequency_bands(entry, samples, seed)
    families = dict.fromkeys(r["family"] for r in rows)      # "field": the runs
    return {"samples": samples, "seed": seed, "model": model,
            "estimates": {name: per_vehicle[name] for name in vehicles},
            "forms": [_form_label(*form) for form in forms], "seeds": list(seeds),
            "rows": rows, "coverage": coverage(rows),
            "coverage_by_table": {family: coverage([r for r in rows
                                                    if r["family"] == family])
                                  for family in families},
            "coverage_out_of_sample": coverage([r for r in rows if not r.get("calibrated")]),
            "wall_s": time.perf_counter() - start, "executor": executor.name}


def _metric(case, metric):
    return None if case is None or case["status"] != "ok" else case["metrics"][metric]


def _form_label(form_model, wheel, track):
    return f"MODEL {form_model}" + (f", {wheel} wheels" if wheel else "") + \
        (f", track {track}" if track else "")


def _alternatives(vehicle, conditions, model, forms, seeds, executor, workers, folder,
                  progress, other) -> list[dict]:
    """For each condition, {"form": [case rows, one per form], "seed": [one per further
    sample of its synthetic course, or none]}: the file's values, each form a study of its
    own (its layout compiled once), the course samples one more."""
    from .components.terrain import RANDOM_COURSES, seeded_course_name
    from .io.archive import read_study
    from .study import Study, run_study
    stem = Path(vehicle).stem
    runs = [{"course": c["course"], "speed_kmh": float(c["speed_kmh"]),
             "t_end": float(c["t_end"])} for c in conditions]
    found = [{"form": [], "seed": []} for _ in conditions]

    def recorded(study):
        archive = Path(folder) / f"{study.name}.h5"
        run_study(study, archive, executor, workers, progress, other=other)
        return {r["case"]: r for r in read_study(archive)["rows"]}

    from .vehicles import vehicle_path
    from .vehicles.files import load
    own_models = load(vehicle_path(vehicle))["models"]
    for form_model, wheel, track in forms:
        if form_model not in own_models:              # a form this vehicle has not: no draw
            for k in range(len(conditions)):
                found[k]["form"].append(None)
            continue
        label = _form_label(form_model, wheel, track)
        study = Study(f"forms_{stem}_{form_model}_{wheel or 'file'}_{track or 'file'}",
                      f"model form {label} of {vehicle} at the file's values", vehicle, runs,
                      [form_model], {}, "list", wheel, track, metrics=METRICS, traces=False,
                      points=[{}])
        rows = recorded(study)
        for k in range(len(conditions)):
            found[k]["form"].append(rows.get(k))
    synthetic = [(k, c) for k, c in enumerate(conditions) if c["course"] in RANDOM_COURSES]
    if seeds and synthetic:
        sampled = [(k, dict(runs[k], course=seeded_course_name(c["course"], s)))
                   for k, c in synthetic for s in seeds]
        study = Study(f"seeds_{stem}", f"further samples of the synthetic courses of {vehicle} "
                      "at the file's values", vehicle, [run for _, run in sampled], [model], {},
                      "list", metrics=METRICS, traces=False, points=[{}])
        rows = recorded(study)
        for case, (k, _) in enumerate(sampled):
            found[k]["seed"].append(rows.get(case))
    return found


def log_sd(values, about) -> float:
    """The root mean square of ln(value / about) over the values that ran (0 for none): the
    spread of alternatives about `about` on the log scale."""
    logs = [np.log(v / about) for v in values if v is not None and v > 0 and about > 0]
    return float(np.sqrt(np.mean(np.square(logs)))) if logs else 0.0


def widen(row, alternatives) -> dict:
    """The parameter band of `row` (summarise) widened by the model-form and course-sample
    spreads (the module's docstring): p5/p95 become the total band, the parameters' own kept
    as p5_parameters/p95_parameters, with s_form, s_seed and the half-width over the median."""
    median, point = row["median"], row["point"]
    spread = {f"s_{kind}": log_sd(values, point) if point is not None else 0.0
              for kind, values in alternatives.items()}
    s = float(np.sqrt(sum(v ** 2 for v in spread.values())))
    out = dict(row, p5_parameters=row["p5"], p95_parameters=row["p95"],
               **{"s_form": 0.0, "s_seed": 0.0, **spread})
    if np.isfinite(median) and median > 0 and row["p5"] > 0:
        if s > 0:                 # (without a spread the parameters' band, to the last digit)
            below = np.hypot(np.log(median / row["p5"]), Z_5_95 * s)
            above = np.hypot(np.log(row["p95"] / median), Z_5_95 * s)
            out["p5"], out["p95"] = float(median * np.exp(-below)), float(median * np.exp(above))
        out["half_width"] = float((out["p95"] - out["p5"]) / (2 * median))
    else:
        out["half_width"] = None
    target = row["target"]
    out["inside"] = None if target is None else bool(out["p5"] <= target <= out["p95"])
    out["forms"] = [_metric_value(v) for v in alternatives.get("form", [])]
    return out


def _metric_value(value):
    return None if value is None else float(value)


def coverage(rows) -> dict:
    """How often the disclosed targets lie inside their 5-95 % bands (a 90 % band should hold
    about 9 in 10), and the mean half-width, over the rows that have a target."""
    judged = [r for r in rows if r.get("inside") is not None]
    widths = [r["half_width"] for r in rows if r.get("half_width") is not None]
    return {"rows_with_target": len(judged), "inside": sum(r["inside"] for r in judged),
            "fraction": (sum(r["inside"] for r in judged) / len(judged)) if judged else None,
            "nominal": 0.90, "mean_half_width": float(np.mean(widths)) if widths else None}


def frequency_bands(entry, samples, seed) -> list[dict]:
    """One disclosed frequency table's natural frequencies (secant, the targets' order; sorted
    where `entry["sort"]`, the wheeled vehicles') at every point of a hypercube over the
    estimates that set that model's parameters, banded. `entry`: validate.frequency_sets()'s
    {table, vehicle, model, wheel, track, targets, names, sort, calibrated}. Without an
    estimate that reaches the model the band is the point itself (half-width 0)."""
    from . import pipeline
    from .study import overrides
    from .validate import frequencies
    from .vehicles import vehicle_path
    from .vehicles.files import load
    layout = {k: entry.get(k) for k in ("model", "wheel", "track")}
    base = pipeline.prepare(entry["vehicle"], "flat", compile_c=False, **layout)
    names = base.model.parameters.names
    estimates = sampled_estimates(load(vehicle_path(entry["vehicle"])), names)
    order = (lambda f: sorted(f)) if entry.get("sort") else (lambda f: f)
    if estimates:
        problem, unit = hypercube([e["name"] for e in estimates], samples, seed)
        nominal, kinds = dict(zip(names, base.p)), {e["pattern"]: "scale" for e in estimates}
        table = [order(frequencies(pipeline.prepare(
            entry["vehicle"], "flat", compile_c=False,
            overrides=overrides(point, kinds, names, nominal), **layout)))
            for point in points(estimates, problem, unit)]
    else:
        table, problem, unit = [order(frequencies(base))] * 2, None, None
    label = (f"{entry['vehicle']} MODEL {base.vehicle.spec['model']}"
             + (f", {entry['wheel']} wheels" if entry.get("wheel") else "")
             + (f", track {entry['track']}" if entry.get("track") else ""))
    rows = []
    for k, (mode, target) in enumerate(zip(entry["names"], entry["targets"])):
        values = [row[k] for row in table]
        row = (summarise(values, unit, problem, target, seed) if estimates else
               {"point": values[0], "median": values[0], "p5": values[0], "p95": values[0],
                "failed": 0, "target": target, "inside": bool(values[0] == target),
                "ranking": []})
        rows.append({"condition": f"{label} {mode} frequency ({entry['table']})",
                     "metric": "f_hz", "family": entry["table"],
                     "calibrated": entry.get("calibrated", False), **widen(row, {})})
    return rows


def markdown(report) -> str:
    forms = report.get("forms", [])
    lines = ["", f"## Prediction bands: {report['samples']} samples over the estimates "
                 f"(Latin hypercube, seed {report['seed']}), MODEL {report['model']}", "",
             "Estimates sampled (factor ranges on the file's values):", ""]
    for vehicle, estimates in report["estimates"].items():
        lines.append(f"- {vehicle}: " + "; ".join(f"{e['name']} x{e['range'][0]:g}-"
                                                   f"{e['range'][1]:g}" for e in estimates))
    if forms or report.get("seeds"):
        lines += ["", "A ride metric's band also holds the model's form (" + "; ".join(forms)
                  + f") and, on a synthetic course, its samples {report.get('seeds')}: "
                  "s_form and s_seed, their spreads on the log scale, widen each side of the "
                  f"parameters' band in quadrature (+-{Z_5_95} s; docs/uncertainty.md)."]
    lines += ["", "| condition | metric | point | median | parameters' 5-95 % | s_form | s_seed | "
              "5-95 % band | half-width | target | inside | most influential (RBD-FAST S1) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    number = lambda v: "failed" if v is None or not np.isfinite(v) else f"{v:.4g}"
    for r in report["rows"]:
        ranking = ", ".join(f"{n} {s:.2f}" for n, s in r["ranking"][:3]) or "-"
        target = "-" if r["target"] is None else f"{r['target']:.4g}"
        inside = "-" if r["inside"] is None else ("yes" if r["inside"] else "**no**")
        width = "-" if r.get("half_width") is None else f"+-{100 * r['half_width']:.0f} %"
        lines.append(f"| {r['condition']} | {r['metric']} | {number(r['point'])} | "
                     f"{number(r['median'])} | {number(r.get('p5_parameters', r['p5']))}-"
                     f"{number(r.get('p95_parameters', r['p95']))} | {r.get('s_form', 0):.3f} | "
                     f"{r.get('s_seed', 0):.3f} | {number(r['p5'])}-{number(r['p95'])} | {width} "
                     f"| {target} | {inside} | {ranking}"
                     + (f"; {r['failed']} runs failed" if r["failed"] else "") + " |")
    cover = report.get("coverage")
    if cover and cover["rows_with_target"]:
        lines.append(f"\nDisclosed targets inside their 5-95 % band: {cover['inside']} of "
                     f"{cover['rows_with_target']} ({100 * cover['fraction']:.0f} %; a 90 % band "
                     f"should hold about 90 %); mean half-width +-"
                     f"{100 * cover['mean_half_width']:.0f} % of the median.")
    by_table = report.get("coverage_by_table", {})
    if len(by_table) > 1:
        calibrated = {r["family"] for r in report["rows"] if r.get("calibrated")}
        lines += ["", "| disclosed data | rows | inside | mean half-width | fitted to it |",
                  "|---|---|---|---|---|"]
        for family, c in by_table.items():
            if c["rows_with_target"]:
                lines.append(f"| {family} | {c['rows_with_target']} | {c['inside']} "
                             f"({100 * c['fraction']:.0f} %) | +-"
                             f"{100 * (c['mean_half_width'] or 0):.1f} % | "
                             f"{'yes (in sample)' if family in calibrated else 'no'} |")
        out = report.get("coverage_out_of_sample") or {}
        if out.get("rows_with_target"):
            lines.append(f"\nOut of sample (targets no estimate was fitted to): {out['inside']} "
                         f"of {out['rows_with_target']} ({100 * out['fraction']:.0f} %).")
    lines.append(f"\n({len(report['rows'])} rows, {report['wall_s']:.0f} s on "
                 f"{report['executor']})")
    return "\n".join(lines) + "\n"
