"""Intervals on the decisions: a limiting speed with its 5-95 % interval (`ridsim limits
--bands`), built as validate's prediction bands are (bands.py, docs/uncertainty.md).

The limit is searched at the file's values, at every point of a Latin hypercube over the
vehicle's sampled estimates, on each model form (bands.FORMS, at the file's values) and, on a
synthetic random course, on further samples of it (bands.SEEDS). The hypercube's speeds give
the parameters' band; the forms' and the samples' log deviations from the point widen it in
quadrature on the log scale (bands.widen). Every search is one job on the executor (a local
pool or Dask); each finished search is recorded in the archive (/jobs/<name>) with the digest
of the whole plan, so a killed job resumes with the searches it had not finished, and a
changed plan starts afresh.
"""
from __future__ import annotations

import hashlib
import json
import math
import time

from .bands import FORMS, SEEDS, hypercube, points, sampled_estimates, summarise, widen
from .errors import InputError
from .speeds import TOP_SPEED_KMH, outcome


# The recorded rows' format: 2 keeps where a search without a limit left the range (bound_kmh,
# censored at it); rows of format 1 lack it, and a plan of format 2 does not reuse them.
ROWS_FORMAT = 2


def plan_searches(vehicle, course, kind, samples, seed, model=None, forms=FORMS,
                  seeds=SEEDS, options=None) -> dict:
    """The searches of a limit's band: {name, digest, jobs: [{key, point, model, wheel,
    track, seed}], estimates, problem, unit}."""
    from .components import course as load_course
    from .components.terrain import RANDOM_COURSES
    from .vehicles import vehicle as build, vehicle_path
    from .vehicles.files import load
    spec = load(vehicle_path(vehicle))
    model = model or spec["default_model"]
    names = build(vehicle, load_course("flat"), model=model).model.parameters.names
    estimates = sampled_estimates(spec, names)
    if not estimates:
        raise InputError(f"{vehicle}: no estimate names parameters and a range: nothing to "
                         "sample for a band")
    problem, unit = hypercube([e["name"] for e in estimates], samples, seed)
    base = {"model": model, "wheel": None, "track": None, "seed": None}
    jobs = [dict(base, key=f"point-{k:03d}", point=p)
            for k, p in enumerate(points(estimates, problem, unit))]
    forms = [f for f in forms if f[0] in spec["models"]]     # the forms this vehicle has
    jobs += [dict(base, key=f"form-{m}-{w or 'file'}-{t or 'file'}", point={}, model=m, wheel=w,
                  track=t) for m, w, t in forms]
    if course in RANDOM_COURSES:
        jobs += [dict(base, key=f"seed-{s}", point={}, seed=s) for s in seeds]
    options = dict(options or {})
    text = json.dumps({"vehicle": str(vehicle), "file": spec,
                       "course": course, "kind": kind, "samples": samples, "seed": seed,
                       "jobs": jobs, "options": options, "rows": ROWS_FORMAT},
                      sort_keys=True, default=str)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    low, high = options.get("bracket", (5.0, 60.0))
    top = float(spec.get("max_speed_kmh", TOP_SPEED_KMH))
    return {"name": f"{kind}_{course}_{samples}_{seed}".replace(":", "_"), "digest": digest,
            "vehicle": str(vehicle), "course": course, "kind": kind, "jobs": jobs,
            "estimates": estimates, "problem": problem, "unit": unit, "options": options,
            "forms": forms, "model": model, "range_kmh": (float(low), min(float(high), top))}


def search(job) -> dict:
    """One limit search (a worker's job): the estimates' point as parameter values, then
    speeds.limiting_speed; a failure is recorded, not raised."""
    from .components import course as load_course
    from .speeds import limiting_speed
    from .study import overrides
    from .vehicles import vehicle as build
    start = time.perf_counter()
    try:
        parameters = build(job["vehicle"], load_course("flat"), model=job["model"],
                           wheel=job["wheel"], track=job["track"]).model.parameters
        names = parameters.names
        values = overrides(job["point"], {p: "scale" for p in job["point"]}, names,
                           dict(zip(names, parameters.values())))
        found = limiting_speed(job["vehicle"], job["course"], kind=job["kind"],
                               model=job["model"], wheel=job["wheel"], track=job["track"],
                               seed=job["seed"], overrides=values or None, **job["options"])
        return {"key": job["key"], "status": "ok", "speed_kmh": found.speed_kmh,
                "note": found.note, "runs": len(found.curve), "bound_kmh": _bound(found),
                "wall_s": time.perf_counter() - start}
    except Exception as error:                     # the band goes on without this search
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        return {"key": job["key"], "status": "failed", "speed_kmh": None,
                "note": f"{type(error).__name__}: {first}", "runs": 0,
                "wall_s": time.perf_counter() - start}


def run_limit_band(plan, out, executor, progress=None, seeds=None) -> dict:
    """Every search of `plan` not yet recorded in the archive `out`, then the band: the search
    at the file's values first, then the others from its answer (speed_search's `start`; an
    nrmm band's plan brings its own start), so that a sample near it takes a few runs. Returns
    {speed_kmh (the file's values), p5_kmh, p95_kmh, p5/p95 of the parameters alone, s_form,
    s_seed, the forms' speeds, searches, kept, ran, failed}. The job holds the archive from
    start to end (io.archive.job_lock)."""
    from .io.archive import job_lock, read_job_rows, write_job_rows
    with job_lock(out, f"the limit band {plan['name']}"):
        recorded = read_job_rows(out, plan["name"])
        rows = {r["key"]: r for r in recorded[1]} if recorded and recorded[0] == plan[
            "digest"] else {}
        kept = len(rows)
        pending = [dict(job, vehicle=plan["vehicle"], course=plan["course"], kind=plan["kind"],
                        options=plan["options"])
                   for job in plan["jobs"] if job["key"] not in rows]
        start = time.perf_counter()
        hinted = "start_kmh" in plan["options"]
        first = [] if hinted else [job for job in pending if job["key"] == POINT_KEY]
        for batch in (first, [job for job in pending if job not in first]):
            if batch and not hinted and batch is not first:
                hint = _hint(rows.get(POINT_KEY))
                batch = [dict(job, options=dict(job["options"], start_kmh=hint))
                         for job in batch]
            for _, row in executor.map_unordered(search, batch):
                if not isinstance(row, dict):       # a worker that died (WorkerDied)
                    continue
                rows[row["key"]] = row
                write_job_rows(out, plan["name"], plan["digest"], list(rows.values()))
                if progress:
                    progress(len(rows), len(plan["jobs"]))
        return summarise_band(plan, rows, kept, time.perf_counter() - start, seeds)


POINT_KEY = "point-000"       # the search at the file's values: the others start from its answer


def _bound(found):
    """The end of the speed range a search left by without a limit (its last speed when the
    metric stayed below, its first when it already exceeded); None when it found one."""
    if not found.curve:
        return None
    return {"above range": found.curve[-1][0], "below range": found.curve[0][0]}.get(
        outcome(found.speed_kmh, found.note))


def _hint(point):
    """Where the other searches start: the point search's limit, or the end of the range it
    left by; None (the scan from the bottom) when it failed."""
    if point is None or point["status"] != "ok":
        return None
    return point["speed_kmh"] if point["speed_kmh"] is not None else point.get("bound_kmh")


def summarise_band(plan, rows, kept, wall_s, seeds=None) -> dict:
    """The interval of a limit from its searches' speeds; `seeds`: the limits of further
    samples of the course searched elsewhere (an nrmm job's own seeds), beside the plan's.

    A search that found no limit in the range is censored, not dropped: it counts at the
    range's end it left by (a sample never limited below the top speed is at least that
    fast), so the interval of a limit near the range's end is not that of the samples that
    happened to cross it. The interval is clipped to the range, and `p5_at_range_end` /
    `p95_at_range_end` say where it reaches an end: beyond it the model says nothing."""
    def speed(key):
        row = rows.get(key) or {}
        return row.get("speed_kmh") if row.get("speed_kmh") is not None else \
            row.get("bound_kmh")
    points_ = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("point-")]
    forms = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("form-")]
    seeds = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("seed-")] + \
        list(seeds or [])
    row = widen(summarise(points_, plan["unit"], plan["problem"]),
                {"form": forms, "seed": seeds})
    low, high = plan.get("range_kmh", (-math.inf, math.inf))
    clip = lambda v: v if v is None or not math.isfinite(v) else min(max(v, low), high)
    ends = {"p5_at_range_end": bool(row["p5"] <= low), "p95_at_range_end": bool(row["p95"] >= high)}
    point = (rows.get(POINT_KEY) or {}).get("speed_kmh")
    found = sum((rows.get(job["key"]) or {}).get("speed_kmh") is not None
                for job in plan["jobs"] if job["key"].startswith("point-"))
    return {"vehicle": plan["vehicle"], "course": plan["course"], "kind": plan["kind"],
            "model": plan["model"], "speed_kmh": point, "p5_kmh": clip(row["p5"]),
            "p95_kmh": clip(row["p95"]), "median_kmh": clip(row["median"]), **ends,
            "p5_parameters_kmh": row["p5_parameters"],
            "p95_parameters_kmh": row["p95_parameters"], "s_form": row["s_form"],
            "s_seed": row["s_seed"], "half_width": row["half_width"],
            "forms": {" ".join(str(x) for x in f if x): v
                      for f, v in zip(plan["forms"], forms)},
            "seeds": seeds, "ranking": row["ranking"], "samples_found": found,
            "searches": len(plan["jobs"]), "kept": kept,
            "ran": len(rows) - kept, "failed": sum(r["status"] != "ok" for r in rows.values()),
            "estimates": [e["name"] for e in plan["estimates"]], "wall_s": wall_s}


# -- the NRMM curves with intervals (`ridsim nrmm --bands`) -----------------------------------

def plan_curve_bands(nrmm_plan, report, samples, seed) -> list[tuple[str, float, dict]]:
    """(kind, value in inches, the band's searches) for every point of an nrmm job's curves
    (`report`, run_nrmm's): a ride roughness on its first course sample (the job's other
    samples give the course's spread), a shock height on its half-round. Every search starts
    where the curve's own search on that course ended (speed_search's `start`: its speed, or
    the range's end it left by), so a sample near it takes a few runs, not the scan."""
    from .speeds import STATIONARY_S
    low, top = nrmm_plan.bracket
    found = {}
    for row in report["ride"]:
        found[("ride", row["rms_in"])] = (row["by_seed"][0], row["outcomes"][0])
    for row in report["shock"]:
        found[("shock", row["height_in"])] = (row["speed_kmh"], row["outcome"])
    out = []
    for search in nrmm_plan.searches:
        if search.kind == "ride" and search.seed != 0:
            continue
        speed, outcome = found[(search.kind, search.value_in)]
        start = speed if speed is not None else {"above range": top, "below range": low}.get(
            outcome)
        options = {"bracket": tuple(nrmm_plan.bracket), "t_end": None,
                   "stationary_s": STATIONARY_S if search.kind == "ride" else None,
                   "absorbed_power": nrmm_plan.absorbed_power, "start_kmh": start}
        plan = plan_searches(nrmm_plan.vehicle, search.course, search.kind, samples, seed,
                             nrmm_plan.model, seeds=(), options=options)
        plan["name"] = f"nrmm_band_{search.kind}_{search.value_in:g}in_{samples}_{seed}"
        out.append((search.kind, search.value_in, plan))
    return out


def run_curve_bands(nrmm_plan, report, out, executor, samples, seed, progress=None) -> dict:
    """Every curve point's interval (run_limit_band, each recorded in the archive and resumable
    as `limits --bands` is), added to the nrmm report's rows as p5_kmh / p95_kmh (with the
    parameters' own interval, s_form and s_seed); report["bands"] says what ran."""
    plans = plan_curve_bands(nrmm_plan, report, samples, seed)
    total, done, start = sum(len(p["jobs"]) for _, _, p in plans), 0, time.perf_counter()
    summary = {"samples": samples, "seed": seed, "searches": total, "kept": 0, "ran": 0,
               "failed": 0, "points": len(plans)}
    for kind, value, plan in plans:
        told = None if progress is None else (lambda n, _t, d=done: progress(d + n, total))
        if kind == "ride":
            row = next(r for r in report["ride"] if r["rms_in"] == value)
            ends = {"above range": plan["range_kmh"][1], "below range": plan["range_kmh"][0]}
            seeds_ = [v if v is not None else ends.get(outcome)        # censored, as above
                      for v, outcome in zip(row["by_seed"][1:], row["outcomes"][1:])]
            band = run_limit_band(plan, out, executor, told, seeds=seeds_)
        else:
            row = next(r for r in report["shock"] if r["height_in"] == value)
            band = run_limit_band(plan, out, executor, told)
        done += len(plan["jobs"])
        for key in ("kept", "ran", "failed"):
            summary[key] += band[key]
        row.update({key: band[key] for key in (
            "p5_kmh", "p95_kmh", "median_kmh", "p5_parameters_kmh", "p95_parameters_kmh",
            "s_form", "s_seed", "samples_found", "p5_at_range_end", "p95_at_range_end")},
            band_point_kmh=band["speed_kmh"])
        summary.setdefault("estimates", band["estimates"])
        summary.setdefault("forms", list(band["forms"]))
    summary["wall_s"] = time.perf_counter() - start
    report["bands"] = summary
    return report
