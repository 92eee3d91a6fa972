"""Parametric studies: a study file names a vehicle, the runs (course, speed, duration) and the
parameters to vary; `run_study` expands it into cases, runs them on an executor (local process
pool or Dask) and writes one HDF5 study archive, resuming where an earlier run stopped.

Study file (TOML):
    name, description, vehicle          the vehicle by name or file
    model, wheel, track                 optional: the vehicle's defaults otherwise
    metrics = [...]                     the metrics kept (default: all of the CLI contract)
    traces = true | false               keep each case's run (t, q, outputs) in the archive
    [[runs]] course, speed_kmh (a number or a list), t_end
    [vary]
    method = "grid" | "list" | "lhs"    grid: every combination; list: the i-th value of every
                                        parameter together; lhs: Latin hypercube of `samples`
    models = [...]                      optional: MODEL variants, crossed with the rest
    samples, seed                       for lhs
    [vary.parameters]
    "pattern" = [values]                a parameter name or a glob (torsion?_k: every station's)
    "pattern" = { scale = [factors] }   relative to each matched parameter's nominal value
    "pattern" = { range = [lo, hi] } or { scale_range = [lo, hi] }     for lhs

Cases are numbered in a fixed order (model, run, speed, parameter point). The archive's
/study group holds the case table (parameters, status, error, metrics, wall time); with
traces, /runs/case-NNNN holds each case's run. Only the parent process writes, after every
batch, atomically (io.archive): a killed study leaves the archive as of its last batch, and a
restart runs only the cases not recorded there.
"""
from __future__ import annotations

import fnmatch
import hashlib
import itertools
import json
import logging
import math
import re
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .core.parameters import unknown_name_message
from .errors import InputError
from .inputs import read_toml
from .ride.metrics import ACTUATOR_KEYS

DEFAULT_METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2", "hull_peak_g",
                   "absorbed_power_w", "seat_wk_rms_m_s2", "seat_vdv_m_s175")
# a study file's `metrics` may also name the actuators' (0 for a vehicle without any)
METRICS = (*DEFAULT_METRICS, *ACTUATOR_KEYS)
BUNDLED = Path(__file__).parent / "studies"
KEYS = {"name", "description", "vehicle", "model", "wheel", "track", "metrics", "traces",
        "runs", "vary"}
MAX_CASES = 10_000           # a study beyond this is more likely a typo than a plan (--max-cases)
MAX_SPEED_KMH = 180.0        # the hull's speed parameter's range (V <= 50 m/s)
MAX_T_END_S = 3600.0
SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
BATCHES_PER_WORKER = 3      # small batches: a kill loses little, the last batches balance
MAX_BATCH = 4               # cases; the archive is written after every batch


@dataclass
class Study:
    name: str
    description: str
    vehicle: str
    runs: list                   # [{course, speed_kmh, t_end}] expanded over speeds
    models: list                 # [None] or MODEL names
    parameters: dict             # pattern -> "values" (absolute) or "scale" (x nominal)
    method: str
    wheel: str | None = None
    track: str | None = None
    metrics: tuple = DEFAULT_METRICS
    traces: bool = True
    points: list = field(default_factory=list)    # [{pattern: value}], one per parameter point
    source: str = ""
    _digest: str | None = field(default=None, init=False, repr=False, compare=False)

    def cases(self) -> list[dict]:
        """Every case: {case, model, course, speed_kmh, t_end, point}; numbered in order."""
        rows = []
        for model, run, point in itertools.product(self.models, self.runs, self.points):
            rows.append({"case": len(rows), "model": model, **run, "point": point})
        return rows

    def vehicle_record(self) -> tuple[str, dict]:
        """The vehicle file's text and the spec it resolves to (extends merged): what a study
        archive keeps so that it is complete without the file."""
        from .vehicles import vehicle_path
        from .vehicles.files import load
        path = vehicle_path(self.vehicle)
        return Path(path).read_text(), load(path)

    def digest(self) -> str:
        """What makes two study runs the same study (resuming checks it). Taken once, when
        the job starts: the archive is rewritten after every batch, and a vehicle file edited
        while the study runs does not change what its runs were made of."""
        if self._digest is None:
            from .components import course
            profiles = [course(name) for name in sorted({run["course"] for run in self.runs})]
            body = {"vehicle": self.vehicle, "wheel": self.wheel, "track": self.track,
                    "metrics": list(self.metrics), "traces": self.traces,
                    "cases": self.cases(), "kinds": self.parameters,
                    "inputs": inputs_fingerprint(self.vehicle, profiles)}
            self._digest = job_digest(body)
        return self._digest


def job_digest(body: dict) -> str:
    """A job's digest: the hash of what defines it (a study's or an nrmm job's plan)."""
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()[:16]


def inputs_fingerprint(vehicle_name: str, profiles) -> dict:
    """What a job's runs were made of, for a resume to check beside the job's own plan: the
    vehicle file's resolved spec (without the path it was read from: a bundled vehicle is the
    same wherever the package is installed) and each course's points (Profile.identifier), so
    that an edited vehicle file, a course recalibrated or a CSV changed between a run and its
    resumption is another job, not a mixture of the two."""
    from .vehicles import vehicle_path
    from .vehicles.files import load
    spec = {k: v for k, v in load(vehicle_path(vehicle_name)).items() if k != "file"}
    return {"vehicle_spec": spec, "courses": {p.name: p.identifier for p in profiles}}


def load_study(name_or_path, max_cases: int = MAX_CASES) -> Study:
    """A study file by path, or a bundled study by name (ridsim_sym/studies/NAME.toml); a study
    of more than `max_cases` cases is refused."""
    path = Path(name_or_path)
    if not path.exists() and (BUNDLED / f"{name_or_path}.toml").exists():
        path = BUNDLED / f"{name_or_path}.toml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in BUNDLED.glob("*.toml")))
        raise InputError(f"cannot read study file {path}: no such file (bundled studies: "
                         f"{known})")
    data = read_toml(path, "study file")

    def fail(key, reason):
        raise InputError(f"{path}: {key}: {reason}")

    for key in data:
        if key not in KEYS:
            fail(key, f"unknown key (use {', '.join(sorted(KEYS))})")
    for key in ("name", "vehicle", "runs"):
        if key not in data:
            fail(key, "missing")
    for key in ("name", "description", "vehicle", "model", "wheel", "track"):
        if key in data and not isinstance(data[key], str):
            fail(key, f"must be a string, got {data[key]!r}")
    if not SAFE_NAME.fullmatch(data["name"]):
        fail("name", f"{data['name']!r}: use letters, digits, '-', '_' and '.' (it names the "
                     "archive under results/)")
    if not isinstance(data.get("traces", True), bool):
        fail("traces", f"must be true or false, got {data['traces']!r}")
    runs = []
    if not isinstance(data["runs"], list) or not data["runs"]:
        fail("runs", "must be an array of tables [[runs]] with course, speed_kmh, t_end")
    for i, run in enumerate(data["runs"], start=1):
        where = f"runs[{i}]"
        if not isinstance(run, dict) or set(run) - {"course", "speed_kmh", "t_end"} \
                or not {"course", "speed_kmh", "t_end"} <= set(run):
            fail(where, "needs exactly course, speed_kmh and t_end")
        speeds = run["speed_kmh"] if isinstance(run["speed_kmh"], list) else [run["speed_kmh"]]
        if not speeds:
            fail(f"{where}.speed_kmh", "needs a speed or a non-empty list of speeds")
        for speed in speeds:
            _number(fail, f"{where}.speed_kmh", speed, positive=False, high=MAX_SPEED_KMH)
        _number(fail, f"{where}.t_end", run["t_end"], high=MAX_T_END_S)
        if not isinstance(run["course"], str):
            fail(f"{where}.course", f"must be a course name or file, got {run['course']!r}")
        runs += [{"course": run["course"], "speed_kmh": float(v),
                  "t_end": float(run["t_end"])} for v in speeds]
    metrics = data.get("metrics", list(DEFAULT_METRICS))
    if not isinstance(metrics, list) or not metrics:
        fail("metrics", f"must be a non-empty list of metric names ({', '.join(METRICS)})")
    metrics = tuple(metrics)
    for metric in metrics:
        if metric not in METRICS:
            fail("metrics", f"unknown metric {metric!r} (use {', '.join(METRICS)})")
    vary = data.get("vary", {})
    if not isinstance(vary, dict) or set(vary) - {"method", "models", "parameters", "samples",
                                                  "seed"}:
        fail("vary", "takes method, models, parameters, samples, seed")
    method = vary.get("method", "grid")
    if method not in ("grid", "list", "lhs"):
        fail("vary.method", f"{method!r} is not one of grid, list, lhs")
    models = vary.get("models", [data.get("model")])
    if not isinstance(models, list) or not models:
        fail("vary.models", "must be a non-empty list of MODEL names")
    parameters = vary.get("parameters", {})
    if not isinstance(parameters, dict):
        fail("vary.parameters", "must be a table of name = [values]")
    vehicle = str(data["vehicle"])
    if (path.parent / vehicle).exists():          # a vehicle file beside the study file
        vehicle = str((path.parent / vehicle).resolve())
    if not all(model is None or isinstance(model, str) for model in models):
        fail("vary.models", "must be a list of MODEL names")
    study = Study(data["name"], data.get("description", ""), vehicle,
                  runs, models, {}, method, data.get("wheel"), data.get("track"), metrics,
                  data.get("traces", True), source=str(path))
    study.parameters, study.points = _points(fail, method, parameters, vary,
                                             max_cases // (len(models) * len(runs)))
    return study


def _number(fail, where, value, positive=True, high=math.inf):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        fail(where, f"must be a finite number, got {value!r}")
    if value < 0 or (positive and value == 0):
        fail(where, f"must be {'positive' if positive else 'non-negative'}, got {value!r}")
    if value > high:
        fail(where, f"must be at most {high:g}, got {value!r}")


def _points(fail, method, parameters, vary, max_points):
    """({pattern: kind}, [{pattern: number}]) for the study's method; more than `max_points`
    parameter points is refused before any is made (a grid multiplies)."""
    kinds, columns = {}, {}
    for pattern, spec in parameters.items():
        where = f"vary.parameters.{pattern}"
        if isinstance(spec, list):
            kind, values = "values", spec
        elif isinstance(spec, dict) and len(spec) == 1:
            (kind, values), = spec.items()
        else:
            fail(where, "must be [values] or one of {scale = [...]}, {range = [lo, hi]}, "
                        "{scale_range = [lo, hi]}")
        allowed = ("range", "scale_range") if method == "lhs" else ("values", "scale")
        if kind not in allowed:
            fail(where, f"the {method} method takes {' or '.join(allowed)}")
        if not isinstance(values, list) or not values:
            fail(where, "needs a non-empty list")
        for v in values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                fail(where, f"must be finite numbers, got {v!r}")
        if method == "lhs" and (len(values) != 2 or values[0] >= values[1]):
            fail(where, "a range is [low, high] with low < high")
        kinds[pattern], columns[pattern] = ("scale" if "scale" in kind else "values"), values
    if not columns:
        return kinds, [{}]
    names = list(columns)
    count = (math.prod(len(columns[n]) for n in names) if method == "grid"
             else vary.get("samples") if method == "lhs" else len(columns[names[0]]))
    if isinstance(count, int) and count > max_points:
        fail("vary", f"{count:.3g} parameter points make more cases than the cap allows "
                     f"({max_points} per MODEL and run); raise it with --max-cases")
    if method == "grid":
        return kinds, [dict(zip(names, combo)) for combo in
                       itertools.product(*(columns[n] for n in names))]
    if method == "list":
        lengths = {len(columns[n]) for n in names}
        if len(lengths) > 1:
            fail("vary.parameters", "the list method needs lists of one length")
        return kinds, [dict(zip(names, combo)) for combo in zip(*(columns[n] for n in names))]
    from scipy.stats import qmc
    samples = vary.get("samples")
    if not isinstance(samples, int) or samples < 1:
        fail("vary.samples", "the lhs method needs samples = a positive integer")
    unit = qmc.LatinHypercube(d=len(names), seed=int(vary.get("seed", 0))).random(samples)
    low = np.array([columns[n][0] for n in names])
    high = np.array([columns[n][1] for n in names])
    return kinds, [dict(zip(names, map(float, row))) for row in low + unit * (high - low)]


# -- the worker side: one process runs batches of cases of one layout ---------------------

_PREPARED: dict = {}      # (vehicle, model, wheel, track, course) -> pipeline.Case, per process


def overrides(case_parameters, study_kinds, names, nominal) -> dict:
    """{parameter: value} for one parameter point: each pattern set on every name it matches."""
    values = {}
    for pattern, value in case_parameters.items():
        matched = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not matched:
            raise InputError(unknown_name_message("parameter", pattern, names))
        for name in matched:
            values[name] = value * nominal[name] if study_kinds[pattern] == "scale" else value
    return values


def run_batch(job) -> list[dict]:
    """Run a batch of cases of one layout and course; every case returns a row (a failure
    too, with its error). The prepared (compiled) case stays loaded for the next batch."""
    from . import pipeline
    from .solvers import Result
    key = (job["vehicle"], job["model"], job["wheel"], job["track"], job["course"])
    rows = []
    try:
        if key not in _PREPARED:
            _PREPARED[key] = pipeline.prepare(job["vehicle"], job["course"], job["model"],
                                              job["wheel"], job["track"])
        base = _PREPARED[key]
    except Exception as error:               # every case of the layout fails, the study goes on
        return [_failed(case, error, 0.0) for case in job["cases"]]
    names = base.model.parameters.names
    nominal = dict(zip(names, base.p))
    speed_index = names.index("V")
    for case in job["cases"]:
        start = time.perf_counter()
        try:
            values = overrides(case["point"], job["kinds"], names, nominal)
            p = base.model.p(values)
            p[speed_index] = case["speed_kmh"] * pipeline.KMH
            result, _, _, metrics = pipeline.run(replace(base, p=p), case["t_end"])
            rows.append({"case": case["case"], "status": "ok", "error": "",
                         "wall_s": time.perf_counter() - start, "applied": values,
                         "metrics": {k: metrics.get(k, 0.0) if k in ACTUATOR_KEYS
                                     else metrics[k] for k in job["metrics"]},
                         "result": result if job["traces"] else None,
                         "spec": base.vehicle.spec if job["traces"] else None})
        except Exception as error:            # recorded with the case; the study goes on
            partial = getattr(error, "partial", None)   # a Result when IDAS stopped part-way
            partial = partial if job["traces"] and isinstance(partial, Result) else None
            rows.append(_failed(case, error, time.perf_counter() - start, partial))
    return rows


def _failed(case, error, wall, partial=None):
    """A failed case's row; `partial` is what a failed solve computed (kept as its run)."""
    first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return {"case": case["case"], "status": "failed", "error": f"{type(error).__name__}: {first}",
            "wall_s": wall, "applied": {}, "metrics": {}, "result": partial}


# -- the parent side ---------------------------------------------------------------------

def batches(study: Study, pending: list[dict], workers: int) -> list[dict]:
    """Jobs of cases sharing a layout and course, small enough that every worker gets a few;
    the layouts interleaved so that workers start on different models."""
    groups: dict = {}
    for case in pending:
        groups.setdefault((case["model"], case["course"]), []).append(case)
    size = min(MAX_BATCH, max(1, math.ceil(len(pending) / (BATCHES_PER_WORKER * workers))))
    per_group = [[cases[i:i + size] for i in range(0, len(cases), size)]
                 for cases in groups.values()]
    jobs = []
    for chunk in itertools.zip_longest(*per_group):
        for cases in chunk:
            if cases:
                jobs.append({"vehicle": study.vehicle, "model": cases[0]["model"],
                             "wheel": study.wheel, "track": study.track,
                             "course": cases[0]["course"], "cases": cases,
                             "kinds": study.parameters, "metrics": list(study.metrics),
                             "traces": study.traces})
    return jobs


def check_parameters(study: Study):
    """Every course loads, and every pattern names a parameter of every layout the study runs
    and gives it a value in its range at every parameter point (assembled, not compiled): a
    mistake stops the study before any case runs, instead of failing every case."""
    from .components import course
    from .vehicles import vehicle
    for name in {run["course"] for run in study.runs}:
        course(name)
    flat = course("flat")
    for model in study.models:
        parameters = vehicle(study.vehicle, flat, model=model, wheel=study.wheel,
                             track=study.track).model.parameters
        names = parameters.names
        nominal = dict(zip(names, parameters.values()))
        for point in study.points:
            for name, value in overrides(point, study.parameters, names, nominal).items():
                parameters[name].check(value)


OTHER = ("refuse", "aside", "delete")     # what a job does with an archive of another job


def recorded_job(out: Path, job, what: str, other="refuse") -> dict | None:
    """The job's runs recorded in the archive `out` (io.archive.read_study), None if there are
    none. An archive of another job (another plan, or its vehicle file or a course changed
    since: the digests differ) is refused (`other` "refuse"), or, for a job with no --out to
    move to (validate --bands), moved aside to OUT.<digest>.h5 ("aside": nothing is lost) or
    deleted ("delete", --force), with a warning: its runs are of no use to this one."""
    from .io.archive import read_study
    recorded = read_study(out) if out.exists() else None
    if recorded is None or recorded["digest"] == job.digest():
        return recorded
    if other == "refuse":
        raise InputError(f"{out} holds another {what} ({recorded['name']}, {recorded['digest']}: "
                         "another plan, or its vehicle file or a course changed since); use "
                         "another --out for this one")
    if other == "delete":
        out.unlink()
        done = "deleted (--force)"
    else:
        aside = _aside(out, recorded["digest"])
        out.rename(aside)
        done = f"moved aside to {aside.name} (--force deletes it instead)"
    logging.getLogger("ridsim_sym").warning(
        "%s holds the runs of other samples or inputs: %s; the runs start afresh", out, done)
    return None


def _aside(out: Path, digest: str) -> Path:
    """A free name beside `out` for the archive of another job: OUT.<digest>[.N].h5."""
    stem = f"{out.stem}.{str(digest)[:12]}"
    candidate, n = out.with_name(stem + out.suffix), 1
    while candidate.exists():
        candidate, n = out.with_name(f"{stem}.{n}{out.suffix}"), n + 1
    return candidate


def run_study(study: Study, out, executor, workers: int, progress=None,
              retry_failed=False, other="refuse") -> dict:
    """Run every case of `study` not yet recorded in the archive `out` (with `retry_failed`
    also those recorded as failed; an archive of another study: recorded_job's `other`);
    returns a summary. The job holds the archive from start to end (io.archive.job_lock)."""
    from .io.archive import job_lock
    with job_lock(out, f"the study {study.name}"):
        return _run_study(study, out, executor, workers, progress, retry_failed, other)


def _run_study(study: Study, out, executor, workers, progress, retry_failed, other):
    from .io.archive import remove_stale_scratch, write_study_rows
    from .solvers.executors import WorkerDied
    check_parameters(study)
    out = Path(out)
    remove_stale_scratch(out)
    cases = study.cases()
    recorded = recorded_job(out, study, "study", other)
    done = {row["case"] for row in recorded["rows"]
            if not (retry_failed and row["status"] != "ok")} if recorded else set()
    pending = [case for case in cases if case["case"] not in done]
    counts = {"ok": sum(r["status"] == "ok" and r["case"] in done for r in recorded["rows"])
              if recorded else 0}
    counts["failed"] = len(done) - counts["ok"]
    kept = len(done)
    start = time.perf_counter()
    if progress:
        progress(counts["ok"], counts["failed"], len(pending))
    ran = 0
    jobs = batches(study, pending, workers)
    for index, rows in executor.map_unordered(run_batch, jobs):
        if isinstance(rows, WorkerDied):             # the job took its worker down, twice
            rows = [_failed(case, rows, 0.0) for case in jobs[index]["cases"]]
        write_study_rows(out, study, cases, rows)
        ran += len(rows)
        for row in rows:
            counts[row["status"]] += 1
        if progress:
            progress(counts["ok"], counts["failed"], len(pending) - ran)
    return {"study": study.name, "archive": str(out), "cases": len(cases), "kept": kept,
            "ran": ran, "ok": counts["ok"], "failed": counts["failed"],
            "executor": executor.name, "wall_s": time.perf_counter() - start}


def case_label(row, kinds) -> str:
    """What distinguishes a case: its MODEL (when varied) and its parameter values."""
    parts = [row["model"]] if row["model"] else []
    for pattern, value in row["point"].items():
        parts.append(f"{pattern} x{value:g}" if kinds.get(pattern) == "scale"
                     else f"{pattern} = {value:g}")
    return ", ".join(parts) or "nominal"


def case_table(info, sort=None) -> tuple[str, list]:
    """The study's case table as text, sorted by the metric `sort` (default: the first kept),
    and its rows."""
    metrics = info["metrics"]
    key = sort or metrics[0]
    if key not in metrics:
        raise InputError(f"--sort: {key!r} is not a metric of this study "
                         f"(use {', '.join(metrics)})")
    rows = sorted(info["rows"], key=lambda r: (r["course"], r["speed_kmh"],
                                               math.inf if r["metrics"].get(key) is None
                                               else r["metrics"][key]))
    header = (f"{'case':>5s}  {'course':16s}{'km/h':>6s}  {'status':7s}"
              + "".join(f"{m:>18s}" for m in metrics) + f"{'wall s':>8s}  design")
    lines = [f"{info['name']}: {len(info['rows'])} of {info['cases_total']} cases recorded, "
             f"sorted by {key}", header]
    for r in rows:
        values = "".join(f"{'-' if r['metrics'].get(m) is None else format(r['metrics'][m], '.4g'):>18s}"
                         for m in metrics)
        label = case_label(r, info["parameters"])
        if r["status"] != "ok":
            label += f"  [{r['error']}]"
        lines.append(f"{r['case']:5d}  {r['course']:16s}{r['speed_kmh']:6.1f}  {r['status']:7s}"
                     f"{values}{r['wall_s']:8.1f}  {label}")
    return "\n".join(lines), rows


def json_schema() -> dict:
    """The study file as a JSON Schema (draft 2020-12), what `ridsim schema --json-schema
    study` prints: the keys load_study takes, their types and bounds. (What depends on the
    vehicle, the parameter names and MODELs, is checked when the study loads.)"""
    numbers = {"type": "array", "minItems": 1, "items": {"type": "number"}}
    pair = {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}}
    speed = {"type": "number", "minimum": 0, "maximum": MAX_SPEED_KMH}
    run = {"type": "object", "required": ["course", "speed_kmh", "t_end"],
           "additionalProperties": False,
           "properties": {"course": {"type": "string", "description": "a course name, a "
                                     "parametric course or a CSV file"},
                          "speed_kmh": {"anyOf": [speed, {"type": "array", "minItems": 1,
                                                          "items": speed}]},
                          "t_end": {"type": "number", "exclusiveMinimum": 0,
                                    "maximum": MAX_T_END_S}}}
    relative = {"type": "object", "minProperties": 1, "maxProperties": 1,
                "additionalProperties": False,
                "properties": {"scale": numbers, "range": pair, "scale_range": pair}}
    vary = {"type": "object", "additionalProperties": False,
            "properties": {"method": {"enum": ["grid", "list", "lhs"]},
                           "models": {"type": "array", "minItems": 1,
                                      "items": {"type": "string"}},
                           "samples": {"type": "integer", "minimum": 1},
                           "seed": {"type": "integer", "minimum": 0},
                           "parameters": {"type": "object",
                                          "additionalProperties": {"anyOf": [numbers,
                                                                             relative]}}}}
    text = {"type": "string"}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://ridsim-sym.invalid/study-file.schema.json",
            "title": "ridsim_sym study file", "type": "object",
            "required": ["name", "vehicle", "runs"], "additionalProperties": False,
            "properties": {"name": {"type": "string", "pattern": f"^{SAFE_NAME.pattern}$"},
                           "description": text, "vehicle": text, "model": text, "wheel": text,
                           "track": text, "traces": {"type": "boolean"},
                           "metrics": {"type": "array", "minItems": 1,
                                       "items": {"enum": list(METRICS)}},
                           "runs": {"type": "array", "minItems": 1, "items": run},
                           "vary": vary}}
