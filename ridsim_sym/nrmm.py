"""NRMM ride and shock curves: the table VEHDYN II supplies the NATO Reference Mobility Model
(thesis secs 1.2, 3.2).

- Ride: for each rms roughness, the speed at which the driver's average absorbed power reaches
  6 W, on `random:RMS:SEED` courses (components/terrain.py: the calibrated spectral model, rms in
  Table 3.1's sense; each curve row also gives the courses' rms in NRMM's detrended sense,
  `nrmm_roughness`), averaged over the stationary part of each run (speeds.RunPlan.window); the
  mean over seeds with their spread.
- Shock: for each half-round height, the speed at which the peak seat vertical acceleration
  (25 Hz low-pass) reaches 2.5 g.

Every limit is one search (speeds.speed_search) over the vehicle's speed range, from
LOWEST_KMH to its max_speed_kmh; the searches are jobs on the sweep engine's executors (a local
pool or Dask). The archive holds every run as a row of a study table (/study), written after
each search, so a killed `nrmm` resumes: a search whose runs are all recorded is replayed from
them (the search is deterministic in its runs' values), the others are run again. The two
curves go to /nrmm/ride and /nrmm/shock and to a CSV beside the archive.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from . import pipeline
from .components.terrain import EXTENT, course, nrmm_roughness
from .errors import InputError
from .io.files import written
from .ride.absorbed_power import DEFAULT_FORM, FORMS, response
from .ride.metrics import power_key
from .speeds import (KINDS, RECORD_KINDS, STATIONARY_S, SETTLE_S, TOP_SPEED_KMH, RunPlan,
                     criterion_limit, drive, outcome, run_at, spectral_crossing, spectral_powers,
                     speed_search)
from .study import inputs_fingerprint, job_digest, recorded_job

RMS_IN = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)       # NRMM's roughness range (thesis sec 1.2)
HEIGHTS_IN = (6.0, 8.0, 10.0, 12.0, 14.0, 16.0)   # and its obstacle heights
LOWEST_KMH = 3.0             # the slowest speed tried: below it no vehicle is "limited"
TOL_KMH = 0.2
# Searches one job may hold (seeds x rms levels + heights) before it asks to be told so: the
# default job is 24, a limit search about 9 runs (RIDSIM_MAX_SEARCHES raises it)
MAX_SEARCHES = 2000
ROWS_PER_SEARCH = 1000       # case numbers: search index x this + run index within the search
METRICS = ("absorbed_power_w", "hull_absorbed_power_w",
           *(power_key(form, hull) for form in FORMS for hull in (False, True)),
           "seat_peak_g", "hull_peak_g")


@dataclass
class Search:
    """One limit: a ride search on one roughness and seed, or a shock search on one height."""
    index: int
    kind: str
    value_in: float            # rms roughness or obstacle height, inches
    seed: int | None
    course: str
    start_kmh: float | None = None   # where the search begins (speed_search's start), if set
    slope: float | None = None       # and the metric's log-log slope there (speed_search's)

    @cached_property
    def profile(self):
        """The course itself (a random one is generated once, not for every use)."""
        return course(self.course)

    def as_job(self, plan: "NrmmPlan") -> dict:
        return {"vehicle": plan.vehicle, "model": plan.model, "kind": self.kind,
                "course": self.course, "bracket": plan.bracket, "tol_kmh": plan.tol_kmh,
                "metrics": list(plan.metrics),
                "limit": plan.spine_limit if self.kind == "spine" else None,
                "stationary_s": STATIONARY_S if self.kind == "ride" else None,
                "absorbed_power": plan.absorbed_power, "start_kmh": self.start_kmh,
                "slope": self.slope}


@dataclass
class NrmmPlan:
    """The searches of one `nrmm` job, and what io.archive.write_study_rows needs of a study
    (name, digest, vehicle record...) to keep their runs."""
    vehicle: str
    model: str | None
    rms_in: tuple
    heights_in: tuple
    seeds: int
    bracket: tuple
    course_length: float
    spec: dict = field(default_factory=dict, repr=False)
    tol_kmh: float = TOL_KMH
    searches: list = field(default_factory=list)
    method: str = "nrmm"
    parameters: dict = field(default_factory=dict)
    metrics: tuple = METRICS
    source: str = ""
    absorbed_power: str = DEFAULT_FORM         # the form of the ride limit's absorbed power
    # what the height curve judges: "shock" (2.5 g) or "spine" (ISO 2631-5's R, speeds.KINDS)
    shock_criterion: str = "shock"
    spine_limit: float | None = None           # the spine criterion's R, if not SPINE_LIMIT_R
    _digest: str | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def name(self):
        return f"nrmm_{Path(self.vehicle).stem}"

    @property
    def description(self):
        metric, limit = KINDS[self.shock_criterion]
        judged = ("2.5 g" if self.shock_criterion == "shock"
                  else f"{metric} {self.spine_limit or limit:g}")
        return (f"NRMM ride (6 W) and {self.shock_criterion} ({judged}) curves of "
                f"{self.vehicle}, MODEL "
                f"{self.model or 'default'}: rms {', '.join(f'{v:g}' for v in self.rms_in)} in "
                f"x {self.seeds} seeds, half-rounds {', '.join(f'{v:g}' for v in self.heights_in)}"
                f" in, speeds {self.bracket[0]:g}-{self.bracket[1]:g} km/h")

    def digest(self) -> str:
        """What makes two nrmm runs the same job; taken once, as Study.digest."""
        if self._digest is None:
            self._digest = job_digest({
                "vehicle": self.vehicle, "model": self.model,
                "courses": [s.course for s in self.searches], "bracket": self.bracket,
                "tol": self.tol_kmh, "settle": SETTLE_S, "stationary": STATIONARY_S,
                **({} if self.absorbed_power == DEFAULT_FORM
                   else {"absorbed_power": self.absorbed_power}),
                **({} if self.shock_criterion == "shock"
                   else {"shock_criterion": self.shock_criterion}),
                **({} if self.spine_limit is None else {"spine_limit": self.spine_limit}),
                **({"starts": [s.start_kmh for s in self.searches]}
                   if any(s.start_kmh is not None for s in self.searches) else {}),
                # the steps a guided search takes (speed_search): its runs are replayed by them
                **({"slopes": [s.slope for s in self.searches]}
                   if any(s.slope is not None for s in self.searches) else {}),
                "inputs": inputs_fingerprint(self.vehicle, [s.profile for s in self.searches])})
        return self._digest

    def vehicle_record(self):
        """The vehicle file's text and its resolved spec (what a study archive keeps)."""
        from .vehicles import vehicle_path
        return Path(vehicle_path(self.vehicle)).read_text(), self.spec


def plan_nrmm(vehicle, model=None, rms_in=RMS_IN, heights_in=HEIGHTS_IN, seeds=3,
              tol_kmh=TOL_KMH, absorbed_power=DEFAULT_FORM, spectral=True,
              shock_criterion="shock", spine_limit=None) -> NrmmPlan:
    """The searches for `vehicle`: every roughness x seed (ride) and every height (shock), over
    the vehicle's speed range; the random courses long enough for a stationary run at its top
    speed. `absorbed_power`: the form the ride limits take (ride.absorbed_power.FORMS).
    `spectral`: each ride search starts at the spectral estimate of its limit and steps by
    the estimate's slope (spectral_starts) instead of scanning up from the bottom of the
    range. `shock_criterion`: what the height curve judges, "shock" (the seat's 2.5 g peak) or
    "spine" (ISO 2631-5's risk factor R of the crossing reaching `spine_limit`, default
    speeds.SPINE_LIMIT_R)."""
    response(absorbed_power)                               # an unknown form: one line
    if shock_criterion not in RECORD_KINDS:
        raise InputError(f"the height curve's criterion is one of {', '.join(RECORD_KINDS)}, "
                         f"got {shock_criterion!r}")
    criterion_limit(shock_criterion, spine_limit)           # a bad --r-limit: one line, now
    from .vehicles import vehicle_path
    from .vehicles.files import load
    for label, values in (("--rms", rms_in), ("--heights", heights_in)):
        if any(not (math.isfinite(v) and v > 0) for v in values):
            raise InputError(f"{label} takes positive inches, got {', '.join(map(str, values))}")
        if len(set(values)) < len(values):
            raise InputError(f"{label} lists a value twice ({', '.join(map(str, values))}): "
                             "each level is one search")
    if not (isinstance(seeds, int) and seeds >= 1):
        raise InputError(f"--seeds must be a count >= 1, got {seeds}")
    if not (rms_in or heights_in):
        raise InputError("nothing to do: give --rms or --heights values")
    searches = seeds * len(rms_in) + len(heights_in)
    budget = int(os.environ.get("RIDSIM_MAX_SEARCHES", MAX_SEARCHES))
    if searches > budget:
        raise InputError(f"{searches} searches ({seeds} seeds x {len(rms_in)} rms levels + "
                         f"{len(heights_in)} heights), about {9 * searches} runs, is over the "
                         f"job budget of {budget}: ask for fewer, or raise RIDSIM_MAX_SEARCHES")
    spec = load(vehicle_path(vehicle))
    top = float(spec.get("max_speed_kmh", TOP_SPEED_KMH))
    hull = spec["hull"]["front"] - spec["hull"]["rear"]
    # the fastest ride run: the vehicle's length, the settling and the stationary window
    length = 10.0 * math.ceil((hull + top * pipeline.KMH * (SETTLE_S + STATIONARY_S)) / 10.0
                              + 1.0)
    if length > EXTENT - 10.0:
        raise InputError(f"{vehicle}: a stationary ride run at its top speed, {top:g} km/h, "
                         f"needs a {length:g} m course, longer than a course may be "
                         f"({EXTENT - 10.0:g} m): give the vehicle file max_speed_kmh")
    plan = NrmmPlan(str(vehicle), model, tuple(map(float, rms_in)),
                    tuple(map(float, heights_in)), seeds, (LOWEST_KMH, top), length, spec,
                    tol_kmh, absorbed_power=absorbed_power, shock_criterion=shock_criterion,
                    spine_limit=spine_limit,
                    metrics=METRICS + (("seat_r_factor",) if shock_criterion == "spine"
                                       else ()))
    for rms in plan.rms_in:
        for seed in range(seeds):
            plan.searches.append(Search(len(plan.searches), "ride", rms, seed,
                                        f"random:{rms:g}in:{seed}:length={length:g}m"))
    for height in plan.heights_in:
        plan.searches.append(Search(len(plan.searches), shock_criterion, height, None,
                                    f"half-round:{height:g}in"))
    for search in plan.searches:                  # built now: a bad course fails before any run
        _ = search.profile
    if spectral and plan.rms_in:
        starts = spectral_starts(plan)
        for search in plan.searches:
            if search.kind == "ride":
                search.start_kmh, search.slope = starts[search.value_in]
    return plan


def spectral_starts(plan: NrmmPlan) -> dict:
    """{rms in: (km/h, slope)} where each roughness's ride limit is expected and the absorbed
    power's log-log slope there (speeds.spectral_crossing on the first course sample's PSD), from
    one linearisation of the vehicle. The estimate is linear in the course's PSD, so a course
    that is another's elevations scaled (the roughness levels of one seed: terrain.random_profile
    scales one sum of cosines to each rms) has that one's power curve times the scale squared:
    one curve serves every level (24 spectral estimates in all instead of 24 a level, 0.65 s a
    set)."""
    case = pipeline.prepare(plan.vehicle, "flat", model=plan.model, compile_c=False)
    linear = pipeline.linearize(case)
    starts, curves = {}, []                 # curves: (profile, (speeds, power)) computed
    for rms in plan.rms_in:
        profile = next(s for s in plan.searches if s.kind == "ride" and s.value_in == rms).profile
        powers = next(((speeds, power * scale ** 2) for reference, (speeds, power) in curves
                       if (scale := elevation_scale(reference, profile)) is not None), None)
        if powers is None:
            powers = spectral_powers(linear, profile, plan.bracket, plan.absorbed_power)
            curves.append((profile, powers))
        starts[rms] = spectral_crossing(*powers, plan.bracket)
    return starts


def elevation_scale(reference, profile) -> float | None:
    """s where `profile` is `reference` with its elevations times s (the same abscissae, the
    elevations within 1e-12 of the largest), else None."""
    if reference.x.shape != profile.x.shape or not np.array_equal(reference.x, profile.x):
        return None
    norm = float(np.dot(reference.y, reference.y))
    if norm == 0.0:
        return None
    scale = float(np.dot(reference.y, profile.y)) / norm
    tolerance = 1e-12 * max(float(np.max(np.abs(profile.y))), 1e-300)
    return scale if np.max(np.abs(profile.y - scale * reference.y)) <= tolerance else None


def run_search(job) -> dict:
    """In a worker: one limit's search, every run kept. A failed run is recorded with its error
    and ends the search; a failure before any run (the vehicle or course) is the answer's note."""
    start, runs = time.perf_counter(), []
    try:
        prepared = pipeline.prepare(job["vehicle"], job["course"], model=job["model"],
                                    speed_kmh=job["bracket"][0])
        plan = RunPlan.make(prepared.vehicle.spec, prepared.course, job["kind"],
                            job["bracket"], stationary_s=job["stationary_s"],
                            absorbed_power=job["absorbed_power"], limit=job.get("limit"))
    except Exception as error:                   # every run of the search would fail alike
        return {"metric": None, "limit": None, "speed_kmh": None, "runs": [],
                "note": f"failed before its first run: {_first_line(error)}",
                "wall_s": time.perf_counter() - start}

    def evaluate(v_kmh):
        began, t_end = time.perf_counter(), plan.window(v_kmh)[0]
        try:
            metrics = run_at(prepared, plan, v_kmh)
        except Exception as error:               # recorded with the run; the search ends
            runs.append({"speed_kmh": float(v_kmh), "t_end": t_end, "status": "failed",
                         "error": _first_line(error), "metrics": {},
                         "wall_s": time.perf_counter() - began})
            return None
        runs.append({"speed_kmh": float(v_kmh), "t_end": t_end, "status": "ok", "error": "",
                     "metrics": {k: metrics[k] for k in job.get("metrics", METRICS)},
                     "wall_s": time.perf_counter() - began})
        return metrics[plan.metric]

    speed, note = drive(speed_search(*plan.bracket, plan.limit, job["tol_kmh"],
                                     job["start_kmh"], job.get("slope")), evaluate)
    return {"metric": plan.metric, "limit": plan.limit, "speed_kmh": speed,
            "note": "; ".join([note, *plan.notes]), "runs": runs,
            "wall_s": time.perf_counter() - start}


def _first_line(error) -> str:
    text = str(error).strip()
    return f"{type(error).__name__}: {text.splitlines()[0] if text else ''}".rstrip(": ")


def replay(search: Search, plan: NrmmPlan, recorded: dict) -> dict | None:
    """The search's answer from its recorded runs ({case: row}), or None if a run it needs is
    not recorded (a search killed part-way is run again)."""
    base = search.index * ROWS_PER_SEARCH
    by_speed = {row["speed_kmh"]: row for case, row in recorded.items()
                if base <= case < base + ROWS_PER_SEARCH}
    if not by_speed:
        return None
    limit_plan = RunPlan.make(plan.spec, search.profile, search.kind, plan.bracket,
                              stationary_s=STATIONARY_S if search.kind == "ride" else None,
                              absorbed_power=plan.absorbed_power)
    runs = []

    def evaluate(v_kmh):
        if float(v_kmh) not in by_speed:
            raise _Missing
        row = by_speed[float(v_kmh)]
        runs.append({key: row[key] for key in ("speed_kmh", "t_end", "status", "error",
                                               "metrics", "wall_s")})
        return row["metrics"][limit_plan.metric] if row["status"] == "ok" else None

    try:
        speed, note = drive(speed_search(*plan.bracket, limit_plan.limit, plan.tol_kmh,
                                         search.start_kmh, search.slope), evaluate)
    except _Missing:
        return None
    return {"metric": limit_plan.metric, "limit": limit_plan.limit, "speed_kmh": speed,
            "note": "; ".join([note, *limit_plan.notes]), "runs": runs,
            "wall_s": sum(r["wall_s"] for r in runs)}


class _Missing(Exception):
    """A run the replayed search needs is not in the archive."""


def run_nrmm(plan: NrmmPlan, out, executor, progress=None, retry_failed=False) -> dict:
    """Every search of `plan` not answered by the runs already in the archive `out`, on
    `executor` (with `retry_failed` also those whose recorded runs failed: searched again from
    the start, their old runs replaced); the runs are written after each search, the curves at
    the end. Returns the report: {ride: [...], shock: [...], archive, csv, wall_s, ...}. The
    job holds the archive from start to end (io.archive.job_lock)."""
    from .io.archive import job_lock
    with job_lock(out, f"the nrmm job {plan.name}"):
        return _run_nrmm(plan, out, executor, progress, retry_failed)


def _run_nrmm(plan: NrmmPlan, out, executor, progress, retry_failed) -> dict:
    from .io.archive import remove_stale_scratch, write_study_rows
    from .solvers.executors import WorkerDied
    out = Path(out)
    remove_stale_scratch(out)
    recorded = recorded_job(out, plan, "job")
    rows = {row["case"]: row for row in recorded["rows"]} if recorded else {}
    retried = {case // ROWS_PER_SEARCH for case, row in rows.items()
               if row["status"] != "ok"} if retry_failed else set()
    stale = {case for case in rows if case // ROWS_PER_SEARCH in retried}
    rows = {case: row for case, row in rows.items() if case not in stale}
    answers = {}
    for search in plan.searches:
        answer = replay(search, plan, rows)
        if answer is not None:
            answers[search.index] = answer
    kept, start = len(answers), time.perf_counter()
    pending = [s for s in plan.searches if s.index not in answers]
    cases = {case: _case(row) for case, row in rows.items()}
    if progress:
        progress(len(answers), len(plan.searches))
    for index, answer in executor.map_unordered(run_search, [s.as_job(plan) for s in pending]):
        search = pending[index]
        if isinstance(answer, WorkerDied):
            answer = {"metric": None, "limit": None, "speed_kmh": None, "runs": [],
                      "note": f"failed: {answer.message}", "wall_s": 0.0}
        answers[search.index] = answer
        new = []
        for k, run in enumerate(answer["runs"]):
            case = search.index * ROWS_PER_SEARCH + k
            cases[case] = {"case": case, "model": plan.model, "course": search.course,
                           "speed_kmh": run["speed_kmh"], "t_end": run["t_end"], "point": {}}
            new.append({"case": case, "status": run["status"], "error": run["error"],
                        "wall_s": run["wall_s"], "applied": {}, "metrics": run["metrics"],
                        "result": None})
        dropped = {case for case in stale if case // ROWS_PER_SEARCH == search.index}
        if new or dropped:
            write_study_rows(out, plan, sorted(cases.values(), key=lambda c: c["case"]), new,
                             dropped - {row["case"] for row in new})
        if progress:
            progress(len(answers), len(plan.searches))
    report = curves(plan, answers)
    report.update(vehicle=plan.vehicle, model=plan.model, archive=str(out),
                  tol_kmh=plan.tol_kmh, searches=len(plan.searches), kept=kept,
                  ran=len(pending), retried=len(retried),
                  runs=sum(len(a["runs"]) for a in answers.values()),
                  executor=executor.name, wall_s=time.perf_counter() - start)
    report["csv"] = str(write_curves(out, plan, report))
    return report


def _case(row) -> dict:
    return {key: row[key] for key in ("case", "model", "course", "speed_kmh", "t_end", "point")}


def _outcome(answer) -> str:
    return outcome(answer["speed_kmh"], answer["note"])


def curves(plan: NrmmPlan, answers: dict) -> dict:
    """The two curves from the searches' answers: for every roughness the mean, spread and
    per-seed speeds (with the courses' rms in NRMM's sense), for every height the speed; each
    with what the limit was judged at and, where no speed was found, why."""
    low, top = plan.bracket
    at = lambda metric: ("hull c.g." if metric and metric.startswith("hull") else
                         "driver's seat")
    ride, shock = [], []
    for rms in plan.rms_in:
        searches = [s for s in plan.searches if s.kind == "ride" and s.value_in == rms]
        found = [answers[s.index]["speed_kmh"] for s in searches
                 if answers[s.index]["speed_kmh"] is not None]
        outcomes = [_outcome(answers[s.index]) for s in searches]
        nrmm = float(np.mean([nrmm_roughness(s.profile) for s in searches])) / 0.0254
        row = {"rms_in": rms, "rms_nrmm_in": nrmm, "seeds": len(searches),
               "found": len(found), "by_seed": [answers[s.index]["speed_kmh"] for s in searches],
               "outcomes": outcomes, "metric": answers[searches[0].index]["metric"],
               "speed_kmh": float(np.mean(found)) if found else None,
               "std_kmh": float(np.std(found, ddof=1)) if len(found) > 1 else None,
               "min_kmh": min(found) if found else None, "max_kmh": max(found) if found else None,
               "starts_kmh": [s.start_kmh for s in searches],
               "runs_by_seed": [len(answers[s.index]["runs"]) for s in searches]}
        row["measured_at"] = at(row["metric"])
        row["note"] = _range_note("ride", outcomes, low, top,
                                  [answers[s.index]["note"] for s in searches])
        ride.append(row)
    variant = plan.spec["models"][plan.model or plan.spec["default_model"]]
    # a point follower meets a half-round's vertical flanks as steps: spikes of tens of g at
    # some speeds and not at others (the wheel models of ch. 4 envelop the obstacle)
    point = variant.get("contact", plan.spec["contact"]["model"]) == "point"
    for height in plan.heights_in:
        (search,) = [s for s in plan.searches if s.kind == plan.shock_criterion
                     and s.value_in == height]
        answer = answers[search.index]
        outcome = _outcome(answer)
        note = _range_note(plan.shock_criterion, [outcome], low, top, [answer["note"]])
        if point:
            note = "; ".join(filter(None, [note, "point contact: not an enveloping wheel "
                                                 "model, its half-round peaks are unreliable"]))
        shock.append({"height_in": height, "height_m": height * 0.0254,
                      "speed_kmh": answer["speed_kmh"], "outcome": outcome,
                      "metric": answer["metric"], "measured_at": at(answer["metric"]),
                      "note": note})
    return {"ride": ride, "shock": shock, "bracket_kmh": list(plan.bracket),
            "stationary_s": STATIONARY_S, "settle_s": SETTLE_S,
            "course_length_m": plan.course_length}


def _range_note(kind, outcomes, low, top, notes) -> str:
    """What a curve row says beyond its speed: a limit outside the vehicle's range, failures."""
    parts = []
    above, below = outcomes.count("above range"), outcomes.count("below range")
    failed = [n for o, n in zip(outcomes, notes) if o == "failed"]
    of = lambda count: "" if len(outcomes) == 1 else f" ({count} of {len(outcomes)} seeds)"
    if above:
        parts.append(f"not {kind}-limited below {top:g} km/h" + of(above))
    if below:
        parts.append(f"{kind}-limited below {low:g} km/h" + of(below))
    parts += [f"failed: {n}" for n in failed]
    return "; ".join(parts)


COLUMNS = {       # a curve table's columns (archive /nrmm/ride, /nrmm/shock): unit, meaning
    "rms_in": ("in", "rms roughness, Table 3.1's definition (rms elevation about the mean)"),
    "rms_nrmm_in": ("in", "the courses' rms in NRMM's sense (wavelengths over 3 m removed), "
                          "mean over seeds"),
    "seeds": ("-", "course samples searched"), "found": ("-", "samples with a limit found"),
    "by_seed": ("km/h", "limiting speed of each sample (NaN: none in the range)"),
    "starts_kmh": ("km/h", "where each sample's search began (the spectral estimate; NaN: the "
                           "scan from the bottom)"),
    "runs_by_seed": ("-", "the runs each sample's search took"),
    "outcomes": ("-", "each sample's outcome: found, above range, below range, failed"),
    "metric": ("-", "the metric judged"), "measured_at": ("-", "where: driver's seat or hull c.g."),
    "speed_kmh": ("km/h", "limiting speed (ride: mean over the samples that found one)"),
    "std_kmh": ("km/h", "standard deviation over samples"),
    "min_kmh": ("km/h", "lowest over samples"), "max_kmh": ("km/h", "highest over samples"),
    "note": ("-", "a limit outside the vehicle's speed range, or a failure"),
    "height_in": ("in", "half-round obstacle height"), "height_m": ("m", "the same, in metres"),
    "outcome": ("-", "found, above range, below range or failed"),
    # with --bands (limit_bands.run_curve_bands; docs/uncertainty.md)
    "p5_kmh": ("km/h", "the limit's 5 % point: estimates, model forms and course samples"),
    "p95_kmh": ("km/h", "the limit's 95 % point"),
    "median_kmh": ("km/h", "the median over the estimates' hypercube"),
    "p5_parameters_kmh": ("km/h", "5 % point over the estimates alone"),
    "p95_parameters_kmh": ("km/h", "95 % point over the estimates alone"),
    "s_form": ("-", "the model forms' log spread about the file's values"),
    "s_seed": ("-", "the course samples' log spread"),
    "samples_found": ("-", "hypercube points with a limit in the range"),
    "band_point_kmh": ("km/h", "the band's search at the file's values (first course sample)"),
    "p5_at_range_end": ("-", "1: the 5 % point is the speed range's bottom (the limit lies "
                             "below it there)"),
    "p95_at_range_end": ("-", "1: the 95 % point is the speed range's top (the limit lies "
                              "beyond it there)"),
}
CSV_COLUMNS = ("curve", "value_in", "value_m", "rms_nrmm_in", "speed_kmh", "std_kmh", "min_kmh",
               "max_kmh", "seeds", "found", "measured_at", "note")
# the CSV's, when the curves have intervals (an end at 1: the interval reaches the speed range's
# end there, and says only that the limit lies beyond it)
BAND_COLUMNS = ("p5_kmh", "p95_kmh", "p5_at_range_end", "p95_at_range_end")


def write_curves(out, plan: NrmmPlan, report) -> Path:
    """The two curves as one CSV beside the archive (NRMM's input: speed against roughness,
    speed against obstacle height; a units line under the names) and as tables in the
    archive (/nrmm/ride, /nrmm/shock)."""
    import csv

    from .io.archive import write_table
    path = Path(out).with_suffix(".csv")
    banded = "bands" in report
    columns = CSV_COLUMNS + (BAND_COLUMNS if banded else ())
    band = lambda r: {k: r.get(k) for k in BAND_COLUMNS} if banded else {}
    rows = [{"curve": "ride", "value_in": r["rms_in"], "value_m": r["rms_in"] * 0.0254,
             **{k: r[k] for k in ("rms_nrmm_in", "speed_kmh", "std_kmh", "min_kmh", "max_kmh",
                                  "seeds", "found", "measured_at", "note")}, **band(r)}
            for r in report["ride"]]
    rows += [{"curve": plan.shock_criterion, "value_in": r["height_in"], "value_m": r["height_m"],
              "speed_kmh": r["speed_kmh"], "seeds": 1, "found": int(r["speed_kmh"] is not None),
              "measured_at": r["measured_at"], "note": r["note"], **band(r)}
             for r in report["shock"]]
    units = {"curve": "-", "value_in": "in", "value_m": "m", "rms_nrmm_in": "in",
             "speed_kmh": "km/h", "std_kmh": "km/h", "min_kmh": "km/h", "max_kmh": "km/h",
             "seeds": "-", "found": "-", "measured_at": "-", "note": "-", "p5_kmh": "km/h",
             "p95_kmh": "km/h", "p5_at_range_end": "-", "p95_at_range_end": "-"}
    with written(path) as scratch, open(scratch, "w", newline="") as handle:
        writer = csv.DictWriter(handle, columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerow(units)
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None or row[k] != row[k] else
                             int(row[k]) if isinstance(row[k], bool) else
                             (f"{row[k]:.4g}" if isinstance(row[k], float) else row[k])
                             for k in columns})
    write_table(out, "nrmm", {"ride": report["ride"], "shock": report["shock"]},
                lambda column: COLUMNS[column],
                {"description": plan.description, "digest": plan.digest(),
                 "definition_rms": "rms_in: the rms elevation about the mean (Table 3.1's "
                                   "definition, rms_roughness); rms_nrmm_in: after removing "
                                   "wavelengths longer than 3 m (NRMM's, nrmm_roughness)",
                 "stationary_s": STATIONARY_S, "settle_s": SETTLE_S,
                 "bracket_kmh": json.dumps(list(plan.bracket)),
                 **({"bands": json.dumps(report["bands"], default=str)} if banded else {})})
    return path
