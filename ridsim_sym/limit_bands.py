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
import time

from .bands import FORMS, SEEDS, hypercube, points, sampled_estimates, summarise, widen
from .errors import InputError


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
                       "jobs": jobs, "options": options}, sort_keys=True, default=str)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return {"name": f"{kind}_{course}_{samples}_{seed}".replace(":", "_"), "digest": digest,
            "vehicle": str(vehicle), "course": course, "kind": kind, "jobs": jobs,
            "estimates": estimates, "problem": problem, "unit": unit, "options": options,
            "forms": forms, "model": model}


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
                "note": found.note, "runs": len(found.curve),
                "wall_s": time.perf_counter() - start}
    except Exception as error:                     # the band goes on without this search
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        return {"key": job["key"], "status": "failed", "speed_kmh": None,
                "note": f"{type(error).__name__}: {first}", "runs": 0,
                "wall_s": time.perf_counter() - start}


def run_limit_band(plan, out, executor, progress=None) -> dict:
    """Every search of `plan` not yet recorded in the archive `out`, then the band:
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
        for _, row in executor.map_unordered(search, pending):
            if not isinstance(row, dict):           # a worker that died (WorkerDied)
                continue
            rows[row["key"]] = row
            write_job_rows(out, plan["name"], plan["digest"], list(rows.values()))
            if progress:
                progress(len(rows), len(plan["jobs"]))
        return summarise_band(plan, rows, kept, time.perf_counter() - start)


def summarise_band(plan, rows, kept, wall_s) -> dict:
    speed = lambda key: (rows.get(key) or {}).get("speed_kmh")
    points_ = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("point-")]
    forms = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("form-")]
    seeds = [speed(job["key"]) for job in plan["jobs"] if job["key"].startswith("seed-")]
    row = widen(summarise(points_, plan["unit"], plan["problem"]),
                {"form": forms, "seed": seeds})
    found = sum(v is not None for v in points_)
    return {"vehicle": plan["vehicle"], "course": plan["course"], "kind": plan["kind"],
            "model": plan["model"], "speed_kmh": row["point"], "p5_kmh": row["p5"],
            "p95_kmh": row["p95"], "median_kmh": row["median"],
            "p5_parameters_kmh": row["p5_parameters"],
            "p95_parameters_kmh": row["p95_parameters"], "s_form": row["s_form"],
            "s_seed": row["s_seed"], "half_width": row["half_width"],
            "forms": {" ".join(str(x) for x in f if x): v
                      for f, v in zip(plan["forms"], forms)},
            "seeds": seeds, "ranking": row["ranking"], "samples_found": found,
            "searches": len(plan["jobs"]), "kept": kept,
            "ran": len(rows) - kept, "failed": sum(r["status"] != "ok" for r in rows.values()),
            "estimates": [e["name"] for e in plan["estimates"]], "wall_s": wall_s}
