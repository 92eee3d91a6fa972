"""`ridsim optimize`: suspension design by optimisation (docs/design_m113a1.md).

A design problem (TOML, PROBLEM below; docs/problem_file.md) names the vehicle, the design
variables (parameter patterns linked to one factor or value, with bounds), one or two
objectives and any constraints, each a metric of the vehicle:

    a run's metric on a course at a speed (absorbed power, seat rms, ISO 2631 Wk rms, VDV,
        pitch rms, seat or hull peak, time on the bump stops, the largest stop force, wheel
        lift-off time); a ride run's metrics are of its stationary part (speeds.RunPlan)
    a limiting speed on a course (the 6 W ride limit, the 2.5 g shock limit: speeds.py)
    the static equilibrium (an output there, e.g. a station's deflection)
    a natural frequency (the k-th mode, ascending: ridsim modes)

The variables are scaled to u in [0, 1]. The algorithm, and why (`algorithm = "auto"`):
    one objective, every metric smooth in the parameters (rms, absorbed power, VDV, a static
        output, a frequency): SLSQP (scipy), the gradient by central differences of whole
        evaluations (2 per variable, run in parallel on the workers). Not the AD sensitivities
        through IDAS (sensitivities.py): over a course a wheel crossing a vertex switches its
        force law, and the AD derivative misses that jump's term (measured 13-21 % off on
        the two-axle example); the differences are of exactly what is optimised, the static
        set-up found again at every design as `--set` does.
    one objective with a non-smooth metric (a peak, a limiting speed, which moves in steps of
        the search's tolerance; time on the stops): COBYQA (scipy), derivative-free with
        bounds and nonlinear constraints, the successor of Powell's COBYLA (fewer
        evaluations on the same problems); each design's runs in parallel.
    two objectives: NSGA-II (pymoo, the `optimize` extra), its population evaluated in
        parallel; the front is its non-dominated set. A limiting speed is a step function, so
        a population method that needs no model of it is the fitting one.
A discrete choice (shock placement as MODEL variants, `models = [...]`) is enumerated: the
continuous problem is solved for each, the best kept.

Every evaluation (a design's task: one run, one limit search, the statics or the modes) is
recorded in the job's archive (/jobs/optimize_<name>: io.archive.write_job_rows) after each
batch; a killed job started again replays the deterministic algorithm (fixed seed) against
the recorded evaluations and runs only what is missing. Results: the optimum with its
constraints' activity and the baseline beside it, the front (CSV and figure), and the design
as an overlay vehicle file that `extends` the original ([design] scales, applied at build).
"""
from __future__ import annotations

import datetime
import fnmatch
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import pipeline
from .core.parameters import unknown_name_message
from .errors import InputError
from .inputs import read_toml
from .io.files import written
from .ride.metrics import ACTUATOR_KEYS
from .schema import ANY, NUM, POS, Checker, Custom, Schema, file_json_schema, file_reference
from .study import inputs_fingerprint, job_digest

# metric -> (what computes it, smooth in the parameters, default sense, unit, meaning)
RUN_METRICS = {
    "absorbed_power_w": (True, "min", "W", "the driver's absorbed power (eq 1.7)"),
    "seat_rms_g": (True, "min", "g", "seat vertical acceleration rms (25 Hz)"),
    "seat_wk_rms_m_s2": (True, "min", "m/s^2", "ISO 2631-1 Wk-weighted seat rms"),
    "seat_vdv_m_s175": (True, "min", "m/s^1.75", "ISO 2631-1 vibration dose value"),
    "pitch_rms_rad_s2": (True, "min", "rad/s^2", "hull pitch acceleration rms (25 Hz)"),
    "seat_peak_g": (False, "min", "g", "seat vertical acceleration peak (25 Hz)"),
    "hull_peak_g": (False, "min", "g", "hull c.g. vertical acceleration peak (25 Hz)"),
    "stop_time_s": (False, "min", "s", "the longest time any unit spends on its bump stops"),
    "stop_force_n": (False, "min", "N or N m", "the largest bump-stop force of any unit"),
    "lift_off_s": (False, "min", "s", "the longest time any road wheel is off the ground"),
    # a controlled vehicle's actuators (ride.metrics.actuator_metrics; 0 without any)
    "actuator_rms_force_n": (True, "min", "N", "the largest actuator's rms force"),
    "actuator_peak_force_n": (False, "min", "N", "the largest actuator force"),
    "actuator_mean_power_w": (True, "min", "W", "the actuators' mean power taken from the "
                                                "motion (negative: given)"),
    "actuator_drive_power_w": (True, "min", "W", "the actuators' mean supply (no "
                                                 "regeneration)"),
}
RIDE_WINDOWED = {"absorbed_power_w", "seat_rms_g", "seat_wk_rms_m_s2", "seat_vdv_m_s175",
                 "pitch_rms_rad_s2"}   # on a random course: of the stationary part
LIMIT_METRICS = {"ride_limit_kmh": ("ride", "the 6 W ride-limiting speed on the course"),
                 "shock_limit_kmh": ("shock", "the 2.5 g shock-limiting speed over the "
                                              "course")}
OTHER_METRICS = {"static_output": (True, "min", "(the output's)", "a named output at the "
                                   "static equilibrium (the largest magnitude over the outputs "
                                   "`output` matches)"),
                 "frequency_hz": (True, "min", "Hz", "the `mode`-th natural frequency "
                                  "(ascending)")}
METRIC_NAMES = [*RUN_METRICS, *LIMIT_METRICS, *OTHER_METRICS]
ALGORITHMS = ("auto", "slsqp", "cobyqa", "nelder-mead", "nsga2")
CONSTRAINT_TOL = 0.01      # a constraint within 1 % of its bound (of its scale) is active
FD_STEP = 0.02             # central-difference step on the unit scale of a variable
# The runs' tolerance under a gradient method: pipeline.GRADIENT_RTOL.
GRADIENT_RTOL = pipeline.GRADIENT_RTOL
LIMIT_BRACKET = (5.0, 60.0)


def _pair(check, where, value):
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value) or not value[0] < value[1]):
        check.fail(where, f"must be [low, high] with low < high, got {value!r}")


def _bound(check, where, value):
    if value == "baseline":
        return
    check.number(where, value)


def _patterns(check, where, value):
    values = [value] if isinstance(value, str) else value
    if not isinstance(values, list) or not values or not all(isinstance(v, str) for v in values):
        check.fail(where, "must be a parameter name or glob, or a list of them")


PAIR = Custom(_pair, "[low, high]", "pair", {"type": "array", "items": {"type": "number"},
                                               "minItems": 2, "maxItems": 2})
BOUND = Custom(_bound, "number or \"baseline\"", "bound",
               {"oneOf": [{"type": "number"}, {"const": "baseline"}]})
VARIABLE = Schema({
    "name": ("str", None, True, "the variable's name (the report and the front name it)"),
    "parameters": ("custom", Custom(_patterns, "name, glob or list", "patterns",
                                    {"oneOf": [{"type": "string"},
                                               {"type": "array", "items": {"type": "string"}}]}),
                   True, "the parameters it sets, linked: one factor (or value) for every "
                         "parameter the patterns match (`torsion?_k`: every station's)"),
    "scale": ("custom", PAIR, False, "bounds as factors on each parameter's file value"),
    "range": ("custom", PAIR, False, "bounds as values, SI (every matched parameter gets the "
                                     "value)"),
    "start": (NUM, ANY, False, "where the search starts, in the bounds' terms (default: the "
                               "file's value, 1 for a scale)"),
}, title="[[variables]]", name="variable")
GOAL = Schema({
    "metric": ("str", tuple(METRIC_NAMES), True, "what is measured (docs/problem_file.md)"),
    "course": ("str", None, False, "the course (`ridsim courses`) of a run or limit metric"),
    "speed_kmh": (NUM, POS, False, "the run's speed (a run metric)"),
    "t_end": (NUM, POS, False, "the run's duration, s (default: a ride run's stationary part "
                               "on a random course, else the crossing and a second)"),
    "seed": (NUM, POS, False, "the sample of a synthetic random course"),
    "output": ("str", None, False, "static_output: the output name or glob"),
    "mode": (NUM, POS, False, "frequency_hz: which mode, 1 the lowest"),
    "sense": ("str", ("min", "max"), False, "an objective's direction (default: max for a "
                                            "limiting speed, min otherwise)"),
    "min": ("custom", BOUND, False, "a constraint's lower bound, or \"baseline\": the "
                                    "baseline design's value"),
    "max": ("custom", BOUND, False, "a constraint's upper bound, or \"baseline\""),
}, {"speed_kmh": (0.5, 180.0), "t_end": (0.1, 600.0), "seed": (1, 2 ** 31), "mode": (1, 200)},
    title="[[objectives]] and [[constraints]]", name="goal")
METHOD = Schema({
    "algorithm": ("str", ALGORITHMS, False, "auto (default: SLSQP if every metric is smooth, "
                                            "else COBYQA; NSGA-II for two objectives)"),
    "max_evaluations": (NUM, POS, False, "designs evaluated at most, per MODEL (default 40)"),
    "population": (NUM, POS, False, "NSGA-II's population (default 12)"),
    "generations": (NUM, POS, False, "NSGA-II's generations (default 5)"),
    "seed": (NUM, ANY, False, "NSGA-II's random seed (default 0)"),
    "step": (NUM, POS, False, f"SLSQP's central-difference step on the unit scale (default "
                              f"{FD_STEP:g})"),
}, {"max_evaluations": (1, 10000), "population": (4, 1000), "generations": (1, 1000),
    "step": (1e-6, 0.25)}, title="[method]", name="method")
PROBLEM = Schema({
    "name": ("str", None, True, "the problem's name (its archive, CSV, figure and overlay are "
                                "named after it)"),
    "description": ("str", None, False, "one line"),
    "vehicle": ("str", None, True, "a bundled vehicle or a vehicle file (relative to this "
                                   "file)"),
    "model": ("str", None, False, "the MODEL (default: the vehicle's)"),
    "models": ("any", None, False, "MODEL variants to choose between (a discrete variable, "
                                   "e.g. shock placement): each solved, the best kept"),
    "wheel": ("str", None, False, "the wheel model (default: the MODEL's)"),
    "track": ("str", None, False, "the track model (default: the MODEL's)"),
    "variables": ("tables", VARIABLE, True, "the design variables [[variables]]"),
    "objectives": ("tables", GOAL, True, "one or two objectives [[objectives]]"),
    "constraints": ("tables", GOAL, False, "constraints [[constraints]], each with min or max"),
    "method": ("table", METHOD, False, "the algorithm and its budget"),
}, title="(top level)", name="problem")


def problem_markdown() -> str:
    """The problem file's reference (docs/problem_file.md is this text)."""
    rows = ["| metric | needs | smooth | default sense | unit | meaning |",
            "|---|---|---|---|---|---|"]
    for name, (smooth, sense, unit, doc) in RUN_METRICS.items():
        rows.append(f"| `{name}` | course, speed_kmh (t_end, seed) | {'yes' if smooth else 'no'}"
                    f" | {sense} | {unit} | {doc} |")
    for name, (_kind, doc) in LIMIT_METRICS.items():
        rows.append(f"| `{name}` | course (seed) | no | max | km/h | {doc} |")
    for name, (smooth, sense, unit, doc) in OTHER_METRICS.items():
        needs = "output" if name == "static_output" else "mode"
        rows.append(f"| `{name}` | {needs} | yes | {sense} | {unit} | {doc} |")
    return file_reference(
        "# Design problem files: the reference",
        "Generated by `ridsim schema --problem` from `ridsim_sym/optimize.py` (do not edit: a "
        "test compares). A problem file is TOML naming a vehicle, the design variables, one "
        "or two objectives and any constraints, for `ridsim optimize PROBLEM.toml`; `ridsim "
        "schema --json-schema problem` writes it as a JSON Schema. How the algorithm is "
        "chosen, and the worked M113A1 problem: docs/design_m113a1.md.", EXAMPLE,
        (PROBLEM, VARIABLE, GOAL, METHOD),
        between=["## Metrics", "",
                 "A run's metrics on a random course (no `t_end`) are of its stationary part, "
                 "as the ride limit's (from the vehicle's rear on the course plus 2 s to its "
                 "front leaving it); over an obstacle of the whole crossing and a second. A "
                 "limiting speed not reached below the top of the search (60 km/h, or the "
                 "vehicle's max_speed_kmh) counts as that top.", "", *rows, ""])


def json_schema() -> dict:
    """The problem file as a JSON Schema (draft 2020-12)."""
    return file_json_schema("ridsim_sym design problem file", PROBLEM)


EXAMPLE = """
name = "b-ride"
description = "config B: the highest ride-limiting speed on LETE48, the 10-inch shock limit kept"
vehicle = "m113a1-B"
models = ["III", "III-shocks-125", "III-shocks-all"]     # shock placement, enumerated

[[variables]]
name = "torsion_bar_rate"
parameters = "torsion?_k"          # linked: one factor for every station's bar
scale = [0.7, 1.2]

[[variables]]
name = "shock_level"
parameters = "shock?_damper_scale"
scale = [0.5, 2.0]

[[objectives]]
metric = "ride_limit_kmh"          # maximised (a limiting speed's default sense)
course = "lete48"

[[constraints]]
metric = "shock_limit_kmh"
course = "half-round:10in"
min = "baseline"                   # not below the baseline design's

[method]
max_evaluations = 20
"""


@dataclass
class Variable:
    name: str
    patterns: list
    kind: str                  # "scale" or "range"
    low: float
    high: float
    start: float

    def value(self, u: float) -> float:
        return self.low + float(u) * (self.high - self.low)

    def unit(self, value: float) -> float:
        return (value - self.low) / (self.high - self.low)


@dataclass
class Goal:
    metric: str
    course: str | None = None
    speed_kmh: float | None = None
    t_end: float | None = None
    seed: int | None = None
    output: str | None = None
    mode: int | None = None
    sense: str = "min"
    low: float | str | None = None
    high: float | str | None = None

    @property
    def smooth(self) -> bool:
        if self.metric in LIMIT_METRICS:
            return False
        return (RUN_METRICS.get(self.metric) or OTHER_METRICS[self.metric])[0]

    @property
    def task(self) -> tuple:
        """What computes it: runs of one course and speed share a task (windowed or not)."""
        if self.metric in RUN_METRICS:
            window = self.t_end is None and self.metric in RIDE_WINDOWED
            return ("run", self.course, self.speed_kmh, self.t_end, self.seed, window)
        if self.metric in LIMIT_METRICS:
            return ("limit", LIMIT_METRICS[self.metric][0], self.course, self.seed)
        return ("static",) if self.metric == "static_output" else ("modes",)

    @property
    def key(self) -> str:
        """The goal's name in the report, the CSV and the archive."""
        where = {"run": lambda: f"{self.course}@{self.speed_kmh:g}kmh",
                 "limit": lambda: self.course, "static": lambda: self.output,
                 "modes": lambda: f"mode{self.mode}"}[self.task[0]]()
        return f"{self.metric}[{where}]"

    def value_of(self, result: dict) -> float:
        return float(result[self.key])


@dataclass
class Problem:
    name: str
    description: str
    vehicle: str
    models: list
    wheel: str | None
    track: str | None
    variables: list
    objectives: list
    constraints: list
    method: dict
    source: str
    source_sha256: str
    _digest: str | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def goals(self) -> list:
        return [*self.objectives, *self.constraints]

    @property
    def smooth(self) -> bool:
        return all(goal.smooth for goal in self.goals)

    def algorithm(self) -> tuple[str, str]:
        """(algorithm, why) for this problem (module docstring)."""
        asked = self.method.get("algorithm", "auto")
        if len(self.objectives) == 2:
            if asked not in ("auto", "nsga2"):
                raise InputError(f"{self.source}: method.algorithm: {asked} takes one "
                                 "objective; two objectives take nsga2")
            return "nsga2", ("two objectives: NSGA-II (pymoo), a population method that needs "
                             "no model of step-like metrics; its non-dominated set is the front")
        if asked == "nsga2":
            raise InputError(f"{self.source}: method.algorithm: nsga2 takes two objectives")
        if asked == "nelder-mead" and self.constraints:
            raise InputError(f"{self.source}: method.algorithm: nelder-mead takes no "
                             "constraints (use cobyqa)")
        if asked == "slsqp" and not self.smooth:
            rough = [g.key for g in self.goals if not g.smooth]
            raise InputError(f"{self.source}: method.algorithm: slsqp needs smooth metrics; "
                             f"{', '.join(rough)} are not (use cobyqa)")
        if asked != "auto":
            return asked, f"{asked}, as the problem file asks"
        if self.smooth:
            return "slsqp", ("every metric smooth in the parameters: SLSQP with central "
                             "differences of whole evaluations (AD misses the terrain "
                             "vertices' jump terms)")
        rough = ", ".join(g.key for g in self.goals if not g.smooth)
        return "cobyqa", (f"{rough} not smooth (a peak or a limiting speed moves in steps): "
                          "COBYQA, derivative-free with bounds and constraints")

    def digest(self) -> str:
        """What makes two runs of the problem one job (a resume checks it)."""
        if self._digest is None:
            from .components import course
            profiles = [course(g.course, g.seed) for g in self.goals if g.course]
            body = {"vehicle": self.vehicle, "models": self.models, "wheel": self.wheel,
                    "track": self.track,
                    "variables": [v.__dict__ for v in self.variables],
                    "goals": [{k: v for k, v in g.__dict__.items()} for g in self.goals],
                    "method": self.method,
                    "inputs": inputs_fingerprint(self.vehicle, profiles)}
            self._digest = job_digest(body)
        return self._digest


def load_problem(path) -> Problem:
    """The checked problem file."""
    path = Path(path)
    data = read_toml(path, "problem file")
    check = Checker(path)
    check.table("", data, PROBLEM)
    if not data["variables"]:
        check.fail("variables", "names no variable")
    if not 1 <= len(data["objectives"]) <= 2:
        check.fail("objectives", f"gives {len(data['objectives'])}: one or two")
    vehicle = data["vehicle"]
    if (path.parent / vehicle).exists():
        vehicle = str((path.parent / vehicle).resolve())
    from .vehicles import vehicle_path
    vehicle_path(vehicle)                                  # unknown: one line
    if "models" in data and "model" in data:
        check.fail("models", "give model or models, not both")
    models = data.get("models", [data.get("model")])
    if not isinstance(models, list) or not models or not all(
            m is None or isinstance(m, str) for m in models):
        check.fail("models", "must be a non-empty list of MODEL names")
    variables, names = [], set()
    for i, entry in enumerate(data["variables"], start=1):
        where = f"variables[{i}]"
        if entry["name"] in names:
            check.fail(f"{where}.name", f"{entry['name']!r} names two variables")
        names.add(entry["name"])
        kinds = [k for k in ("scale", "range") if k in entry]
        if len(kinds) != 1:
            check.fail(where, "give its bounds as scale = [low, high] or range = [low, high]")
        kind = kinds[0]
        low, high = map(float, entry[kind])
        if kind == "scale" and low <= 0:
            check.fail(f"{where}.scale", f"factors must be positive, got {low:g}")
        patterns = entry["parameters"]
        patterns = [patterns] if isinstance(patterns, str) else list(patterns)
        start = float(entry.get("start", 1.0 if kind == "scale" else math.nan))
        if not math.isnan(start) and not low <= start <= high:
            check.fail(f"{where}.start", f"{start:g} is outside [{low:g}, {high:g}]")
        variables.append(Variable(entry["name"], patterns, kind, low, high, start))
    goals = {}
    for table in ("objectives", "constraints"):
        goals[table] = []
        for i, entry in enumerate(data.get(table, []), start=1):
            goals[table].append(_goal(check, f"{table}[{i}]", entry, table, path))
    keys = [g.key for g in goals["objectives"]]
    if len(set(keys)) != len(keys):
        check.fail("objectives", "the two objectives are the same metric")
    text = path.read_bytes()
    problem = Problem(data["name"], data.get("description", ""), vehicle, models,
                      data.get("wheel"), data.get("track"), variables, goals["objectives"],
                      goals["constraints"], dict(data.get("method", {})), str(path),
                      hashlib.sha256(text).hexdigest())
    if not all(c.isalnum() or c in "-_." for c in problem.name):
        check.fail("name", f"{problem.name!r}: use letters, digits, '-', '_' and '.' (it "
                           "names the archive)")
    problem.algorithm()                                     # an impossible choice: one line
    _check_parameters(problem, check)
    return problem


def _goal(check, where, entry, table, path) -> Goal:
    metric = entry["metric"]
    goal = Goal(metric, entry.get("course"), entry.get("speed_kmh"), entry.get("t_end"),
                int(entry["seed"]) if "seed" in entry else None, entry.get("output"),
                int(entry["mode"]) if "mode" in entry else None)
    if goal.course is not None and goal.course.lower().endswith(".csv"):
        goal.course = str(path.parent / goal.course)
    needs = {"run": ("course", "speed_kmh"), "limit": ("course",), "static": ("output",),
             "modes": ("mode",)}[goal.task[0] if metric != "static_output" else "static"]
    for key in needs:
        if getattr(goal, key) is None:
            check.fail(where, f"{metric} needs {key}")
    unused = {"course", "speed_kmh", "t_end", "seed", "output", "mode"} - set(needs) - (
        {"t_end", "seed"} if metric in RUN_METRICS else {"seed"} if metric in LIMIT_METRICS
        else set())
    extra = sorted(unused & set(entry))
    if extra:
        check.fail(where, f"{metric} takes no {', '.join(extra)}")
    if goal.course is not None:
        from .components import course
        course(goal.course, goal.seed)                     # an unknown course: one line
    if table == "objectives":
        if "min" in entry or "max" in entry:
            check.fail(where, "an objective takes sense, not min or max")
        goal.sense = entry.get("sense", "max" if metric in LIMIT_METRICS else "min")
    else:
        if "sense" in entry:
            check.fail(where, "a constraint takes min and/or max, not sense")
        if "min" not in entry and "max" not in entry:
            check.fail(where, "a constraint needs min or max")
        goal.low, goal.high = entry.get("min"), entry.get("max")
        if isinstance(goal.low, (int, float)) and isinstance(goal.high, (int, float)) \
                and goal.low > goal.high:
            check.fail(where, f"min {goal.low:g} is above max {goal.high:g}")
    return goal


def _check_parameters(problem: Problem, check):
    """Every variable's patterns match parameters of every MODEL, and every design in the
    bounds gives each of them a value in its range (assembled, not compiled)."""
    for model in problem.models:
        names, nominal, parameters = _nominal(problem, model)
        for k, variable in enumerate(problem.variables, start=1):
            matched = _matched(variable, names)
            if not matched:
                check.fail(f"variables[{k}].parameters", unknown_name_message(
                    "parameter", variable.patterns[0], names))
            for bound in (variable.low, variable.high):
                for name in matched:
                    value = bound * nominal[name] if variable.kind == "scale" else bound
                    try:
                        parameters[name].check(value)
                    except InputError as error:
                        check.fail(f"variables[{k}]", str(error))
            if variable.kind == "scale" and all(nominal[n] == 0 for n in matched):
                check.fail(f"variables[{k}].scale", "every parameter it matches is 0 in the "
                                                    "file: a factor on 0 changes nothing (use "
                                                    "range)")


_NOMINAL: dict = {}


def _nominal(problem: Problem, model):
    key = (problem.vehicle, model, problem.wheel, problem.track)
    if key not in _NOMINAL:
        from .components import course
        from .vehicles import vehicle
        parameters = vehicle(problem.vehicle, course("flat"), model=model, wheel=problem.wheel,
                             track=problem.track).model.parameters
        _NOMINAL[key] = (parameters.names, dict(zip(parameters.names, parameters.values())),
                         parameters)
    return _NOMINAL[key]


def _matched(variable: Variable, names) -> list:
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in variable.patterns)]


def design_overrides(problem: Problem, model, x) -> dict:
    """{parameter: value} of the design x (the variables' values, in their bounds' terms)."""
    names, nominal, _ = _nominal(problem, model)
    values = {}
    for variable, value in zip(problem.variables, x):
        for name in _matched(variable, names):
            values[name] = value * nominal[name] if variable.kind == "scale" else value
    return values


# -- the worker side: one task of one design -----------------------------------------------

def run_task(job) -> dict:
    """{goal key: value} of one task of one design, or {"error": ...}; with the wall time."""
    start = time.perf_counter()
    try:
        values = _task_values(job)
        return {"status": "ok", "values": values, "wall_s": time.perf_counter() - start}
    except Exception as error:                      # recorded; the design counts as failed
        first = str(error).strip().splitlines()[0] if str(error).strip() else ""
        return {"status": "failed", "error": f"{type(error).__name__}: {first}",
                "values": {}, "wall_s": time.perf_counter() - start}


def _task_values(job) -> dict:
    from . import speeds
    task, goals = tuple(job["task"]), [Goal(**g) for g in job["goals"]]
    layout = dict(model=job["model"], wheel=job["wheel"], track=job["track"])
    kind = task[0]
    if kind == "limit":
        _, limit, course_name, seed = task
        found = speeds.limiting_speed(job["vehicle"], course_name, limit, LIMIT_BRACKET,
                                      seed=seed, overrides=job["overrides"], **layout)
        top = _top_speed(job["vehicle"])
        # no crossing in the bracket: the limit is beyond its top, and counted there
        value = found.speed_kmh if found.speed_kmh is not None else top
        return {g.key: value for g in goals}
    if kind == "run":
        _, course_name, speed_kmh, t_end, seed, windowed = task
        case = pipeline.prepare(job["vehicle"], course_name, speed_kmh=speed_kmh,
                                overrides=job["overrides"], seed=seed, **layout)
        if windowed:
            plan = speeds.RunPlan.make(case.vehicle.spec, case.course, "ride", LIMIT_BRACKET)
            t_run, window = plan.window(speed_kmh)
        else:
            t_run, window = (t_end or pipeline.crossing_time(case)), None
        result, _, _, metrics = pipeline.run(case, t_run, window=window,
                                             rtol=job.get("rtol", pipeline.RIDE_RTOL))
        events = pipeline.run_events(result)
        derived = {
            "stop_time_s": max([e.get("on_stop_s", 0.0) for e in events.values()] or [0.0]),
            "stop_force_n": max([e.get("largest_stop_force", 0.0) for e in events.values()]
                                or [0.0]),
            "lift_off_s": max([e.get("off_ground_s", 0.0) for e in events.values()] or [0.0])}
        derived.update({key: metrics.get(key, 0.0) for key in ACTUATOR_KEYS})
        return {g.key: float(derived[g.metric] if g.metric in derived else metrics[g.metric])
                for g in goals}
    case = pipeline.prepare(job["vehicle"], "flat", overrides=job["overrides"], **layout)
    if kind == "static":
        settled = pipeline.equilibrium(case)
        from .solvers.simulate import evaluate_outputs
        n = case.model.n
        y = evaluate_outputs(case.model, np.zeros(1), settled.q[:, None], np.zeros((n, 1)),
                             np.zeros((n, 1)), case.p)
        out = {}
        for g in goals:
            matched = [name for name in y if fnmatch.fnmatchcase(name, g.output)]
            if not matched:
                raise InputError(unknown_name_message("output", g.output, list(y)))
            out[g.key] = float(max(abs(float(y[name][0])) for name in matched))
        return out
    _, found = pipeline.modes(case)
    f_hz = sorted(map(float, found.f_hz))
    return {g.key: f_hz[g.mode - 1] for g in goals}


def _top_speed(vehicle) -> float:
    from .vehicles import vehicle_path
    from .vehicles.files import load
    return float(min(LIMIT_BRACKET[1], load(vehicle_path(vehicle)).get("max_speed_kmh", 180.0)))


# -- the parent side: evaluations, recorded ------------------------------------------------

class Evaluations:
    """The designs' tasks, run on the executor in batches and recorded in the archive after
    each; a task recorded (this job's, by its digest) is not run again."""

    def __init__(self, problem: Problem, out: Path, executor):
        from .io.archive import read_job_rows
        self.problem, self.out, self.executor = problem, out, executor
        self.rtol = (GRADIENT_RTOL if problem.algorithm()[0] == "slsqp"
                     else pipeline.RIDE_RTOL)
        self.rows: list = []
        self.cache: dict = {}
        self.ran = 0
        recorded = read_job_rows(out, self.job_name) if out.exists() else None
        if recorded is not None:
            digest, rows = recorded
            if digest != problem.digest():
                raise InputError(f"{out} holds another optimisation ({digest}: another "
                                 "problem, or its vehicle file or a course changed since); use "
                                 "another --out for this one")
            self.rows = rows
            self.cache = {self._key(r["model"], r["x"], r["task"]): r for r in rows}
        self.recorded = len(self.rows)          # what the archive held when the job began

    @property
    def job_name(self) -> str:
        return f"optimize_{self.problem.name}"

    @staticmethod
    def _key(model, x, task):
        return (model, tuple(float(f"{v:.12g}") for v in x), json.dumps(list(task)))

    def evaluate(self, model, designs: list) -> list[dict]:
        """{goal key: value, "status", "error"} of every design (values of its variables)."""
        from .io.archive import write_job_rows
        from .solvers.executors import WorkerDied
        tasks: dict = {}
        for goal in self.problem.goals:
            tasks.setdefault(goal.task, []).append(goal)
        pending, jobs = [], []
        for x in designs:
            for task, goals in tasks.items():
                key = self._key(model, x, task)
                if key in self.cache or key in pending:
                    continue
                pending.append(key)
                jobs.append({"vehicle": self.problem.vehicle, "model": model,
                             "rtol": self.rtol,
                             "wheel": self.problem.wheel, "track": self.problem.track,
                             "overrides": design_overrides(self.problem, model, x),
                             "task": list(task), "goals": [g.__dict__ for g in goals],
                             "x": [float(v) for v in x]})
        if jobs:
            for index, answer in self.executor.map_unordered(run_task, jobs):
                if isinstance(answer, WorkerDied):
                    answer = {"status": "failed", "error": answer.message, "values": {},
                              "wall_s": 0.0}
                job = jobs[index]
                row = {"model": model, "x": job["x"], "task": job["task"], **answer}
                self.rows.append(row)
                self.cache[pending[index]] = row
                self.ran += 1
            write_job_rows(self.out, self.job_name, self.problem.digest(), self.rows)
        results = []
        for x in designs:
            merged = {"status": "ok", "error": ""}
            for task in tasks:
                row = self.cache[self._key(model, x, task)]
                merged.update(row["values"])
                if row["status"] != "ok":
                    merged.update(status="failed", error=row["error"])
            results.append(merged)
        return results


# -- the algorithms ----------------------------------------------------------------------

FAILED_PENALTY = 1e6       # a design whose runs fail is the worst there is, for the search


def optimize(problem: Problem, out, executor, progress=None) -> dict:
    """Solve `problem`, recording every evaluation in the archive `out` (resumed if it holds
    this problem's); returns the report (the CLI's JSON)."""
    from .io.archive import job_lock
    out = Path(out)
    with job_lock(out, f"the optimisation {problem.name}"), executor.kept_open():
        return _optimize(problem, out, executor, progress)


def _optimize(problem, out, executor, progress):
    start = time.perf_counter()
    evaluations = Evaluations(problem, out, executor)
    algorithm, why = problem.algorithm()
    report = {"problem": problem.name, "source": problem.source, "vehicle": problem.vehicle,
              "algorithm": algorithm, "why": why, "archive": str(out), "models": []}
    for model in problem.models:
        solved = (_nsga2 if algorithm == "nsga2" else _single)(problem, model, evaluations,
                                                               algorithm, progress)
        report["models"].append(solved)
    if algorithm != "nsga2":
        feasible = [m for m in report["models"] if m["optimum"]["feasible"]] or report["models"]
        objective = problem.objectives[0]
        sign = -1 if objective.sense == "max" else 1
        best = min(feasible, key=lambda m: sign * m["optimum"]["values"][objective.key])
        report["best_model"] = best["model"]
        report["optimum"], report["baseline"] = best["optimum"], best["baseline"]
    report.update(evaluations=len(evaluations.rows), ran=evaluations.ran,
                  kept=evaluations.recorded, wall_s=time.perf_counter() - start,
                  executor=executor.name)
    return report


def _start(problem: Problem, model) -> np.ndarray:
    """The baseline design: each variable's start (default its file value)."""
    names, nominal, _ = _nominal(problem, model)
    x = []
    for variable in problem.variables:
        start = variable.start
        if math.isnan(start):               # a range without start: the file's value, clipped
            start = float(np.clip(nominal[_matched(variable, names)[0]], variable.low,
                                  variable.high))
        x.append(start)
    return np.array(x)


def _design(problem, u) -> np.ndarray:
    return np.array([v.value(np.clip(ui, 0.0, 1.0)) for v, ui in zip(problem.variables, u)])


def _bounds_of(goal: Goal, baseline: dict) -> tuple:
    resolve = lambda b: baseline[goal.key] if b == "baseline" else b
    return resolve(goal.low), resolve(goal.high)


def _margins(problem, values: dict, baseline: dict) -> list[float]:
    """Each constraint bound's margin, >= 0 when met, scaled by the bound's size."""
    margins = []
    for goal in problem.constraints:
        low, high = _bounds_of(goal, baseline)
        value = values.get(goal.key, math.nan)
        for bound, sign in ((low, 1.0), (high, -1.0)):
            if bound is not None:
                scale = max(abs(bound), 1e-9)
                margin = sign * (value - bound) / scale
                margins.append(margin if math.isfinite(margin) else -FAILED_PENALTY)
    return margins


def _summary(problem, x, values, baseline) -> dict:
    low_high = [_bounds_of(g, baseline) for g in problem.constraints]
    constraints = []
    for goal, (low, high) in zip(problem.constraints, low_high):
        value = values.get(goal.key)
        active = [name for name, bound in (("min", low), ("max", high)) if bound is not None
                  and value is not None and abs(value - bound) <= CONSTRAINT_TOL
                  * max(abs(bound), 1e-9)]
        met = value is not None and (low is None or value >= low * (1 - 1e-9) - 1e-12) and (
            high is None or value <= high * (1 + 1e-9) + 1e-12)
        constraints.append({"key": goal.key, "value": value, "min": low, "max": high,
                            "met": bool(met), "active": active})
    return {"x": {v.name: float(xi) for v, xi in zip(problem.variables, x)},
            "parameters": {v.name: {"kind": v.kind, "value": float(xi),
                                    "patterns": v.patterns} for v, xi in
                           zip(problem.variables, x)},
            "values": {g.key: values.get(g.key) for g in problem.goals},
            "status": values.get("status", "ok"), "error": values.get("error", ""),
            "constraints": constraints,
            "feasible": values.get("status") == "ok" and all(c["met"] for c in constraints)}


def _single(problem, model, evaluations, algorithm, progress) -> dict:
    from scipy.optimize import minimize
    objective = problem.objectives[0]
    sign = -1.0 if objective.sense == "max" else 1.0
    x0 = _start(problem, model)
    u0 = np.array([v.unit(x) for v, x in zip(problem.variables, x0)])
    baseline = evaluations.evaluate(model, [x0])[0]
    if baseline["status"] != "ok":
        raise InputError(f"{problem.source}: the baseline design fails "
                         f"(MODEL {model or 'default'}): {baseline['error']}")
    budget = int(problem.method.get("max_evaluations", 40))
    history = []

    def values(u):
        x = _design(problem, u)
        found = evaluations.evaluate(model, [x])[0]
        if not any(np.allclose(x, h[0]) for h in history):
            history.append((x, found))
            if progress:
                progress(len(history), budget)
        return found

    def f(u):
        found = values(u)
        value = found.get(objective.key)
        return sign * value if found["status"] == "ok" else FAILED_PENALTY

    def g(u):
        found = values(u)
        if found["status"] != "ok":
            return np.full(len(_margins(problem, {}, baseline)), -FAILED_PENALTY)
        return np.array(_margins(problem, found, baseline))

    n = len(problem.variables)
    bounds = [(0.0, 1.0)] * n
    constraints = [{"type": "ineq", "fun": g}] if problem.constraints else []
    if algorithm == "slsqp":
        step = float(problem.method.get("step", FD_STEP))
        jac_cache = {}

        def jac_of(u, which):
            key = tuple(np.round(u, 14))
            if key not in jac_cache:
                jac_cache[key] = central_gradient(problem, model, evaluations, u, step, f,
                                                  g if constraints else None)
            return jac_cache[key][which]

        if constraints:
            constraints[0]["jac"] = lambda u: jac_of(u, 1)
        solution = minimize(f, u0, jac=lambda u: jac_of(u, 0), method="SLSQP", bounds=bounds,
                            constraints=constraints,
                            options={"maxiter": max(1, budget // (2 * n + 1)), "ftol": 1e-6})
    elif algorithm == "cobyqa":
        from scipy.optimize import NonlinearConstraint
        cons = [NonlinearConstraint(g, 0.0, np.inf)] if constraints else []
        solution = minimize(f, u0, method="COBYQA", bounds=bounds, constraints=cons,
                            options={"maxfev": budget, "initial_tr_radius": 0.25,
                                     "final_tr_radius": 1e-3})
    else:                                    # nelder-mead
        solution = minimize(f, u0, method="Nelder-Mead", bounds=bounds,
                            options={"maxfev": budget, "xatol": 1e-3, "fatol": 1e-6})
    # the best feasible design evaluated (an algorithm may end on a worse one)
    best_x, best = x0, baseline
    for x, found in history:
        if found["status"] != "ok":
            continue
        feasible = min(_margins(problem, found, baseline) or [0.0]) >= -1e-9
        better = sign * found[objective.key] < sign * best[objective.key]
        best_feasible = min(_margins(problem, best, baseline) or [0.0]) >= -1e-9
        if (feasible and (better or not best_feasible)) or (not best_feasible and better):
            best_x, best = x, found
    return {"model": model, "algorithm": algorithm, "message": str(solution.message),
            "designs": len(history),
            "baseline": _summary(problem, x0, baseline, baseline),
            "optimum": _summary(problem, best_x, best, baseline),
            "history": _history(problem, [(x0, baseline), *history], baseline)}


def central_gradient(problem, model, evaluations, u, step, f, g=None):
    """(d f / d u, d g / d u) by central differences on the unit scale, every point evaluated
    at once (in parallel on the workers; a point past a bound is taken at the bound, one-sided
    there). `f`, `g`: the objective and the constraints' margins of u, read from the
    evaluations."""
    n = len(u)
    points = []
    for k in range(n):
        for sign in (1, -1):
            e = np.array(u, dtype=float)
            e[k] = np.clip(e[k] + sign * step, 0.0, 1.0)
            points.append(e)
    evaluations.evaluate(model, [_design(problem, e) for e in points])
    df = np.zeros(n)
    dg = np.zeros((len(g(u)) if g is not None else 0, n))
    for k in range(n):
        plus, minus = points[2 * k], points[2 * k + 1]
        h = plus[k] - minus[k]
        df[k] = (f(plus) - f(minus)) / h
        if g is not None:
            dg[:, k] = (g(plus) - g(minus)) / h
    return df, dg


def _nsga2(problem, model, evaluations, algorithm, progress) -> dict:
    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem as PymooProblem
        from pymoo.optimize import minimize as pymoo_minimize
    except ImportError:
        raise InputError("two objectives take NSGA-II from pymoo, which is not installed: "
                         "pip install 'ridsim_sym[optimize]' (or pymoo)") from None
    x0 = _start(problem, model)
    baseline = evaluations.evaluate(model, [x0])[0]
    if baseline["status"] != "ok":
        raise InputError(f"{problem.source}: the baseline design fails: {baseline['error']}")
    signs = [-1.0 if o.sense == "max" else 1.0 for o in problem.objectives]
    n_constraints = len(_margins(problem, baseline, baseline))
    population = int(problem.method.get("population", 12))
    generations = int(problem.method.get("generations", 5))
    seen = []

    class Front(PymooProblem):
        def __init__(self):
            super().__init__(n_var=len(problem.variables), n_obj=2, n_ieq_constr=n_constraints,
                             xl=0.0, xu=1.0)

        def _evaluate(self, U, out, *args, **kwargs):
            designs = [_design(problem, u) for u in U]
            found = evaluations.evaluate(model, designs)
            F, G = [], []
            for x, values in zip(designs, found):
                ok = values["status"] == "ok"
                F.append([s * values[o.key] if ok else FAILED_PENALTY
                          for s, o in zip(signs, problem.objectives)])
                G.append([-m for m in _margins(problem, values, baseline)] if ok
                         else [FAILED_PENALTY] * n_constraints)
                seen.append((x, values))
            out["F"] = np.array(F)
            if n_constraints:
                out["G"] = np.array(G)
            if progress:
                progress(len(seen), population * generations)

    # the baseline in the first population: the front is then at least as good as it
    rng = np.random.default_rng(int(problem.method.get("seed", 0)))
    first = rng.random((population, len(problem.variables)))
    first[0] = [v.unit(x) for v, x in zip(problem.variables, x0)]
    pymoo_minimize(Front(), NSGA2(pop_size=population, sampling=first),
                   ("n_gen", generations), seed=int(problem.method.get("seed", 0)),
                   verbose=False)
    front = _non_dominated(problem, seen, baseline)
    return {"model": model, "algorithm": algorithm, "designs": len(seen),
            "baseline": _summary(problem, x0, baseline, baseline),
            "front": [_summary(problem, x, values, baseline) for x, values in front],
            "history": _history(problem, seen, baseline)}


def _history(problem, seen, baseline) -> list:
    """Every design evaluated, once, in order: its variables, goal values, status and whether
    it meets every constraint."""
    rows, done = [], set()
    for x, found in seen:
        key = tuple(np.round(x, 12))
        if key not in done:
            done.add(key)
            ok = found["status"] == "ok"
            rows.append({"x": [float(v) for v in x], "status": found["status"],
                         "feasible": ok and min(_margins(problem, found, baseline)
                                                or [0.0]) >= -1e-9,
                         **{g.key: found.get(g.key) for g in problem.goals}})
    return rows


def _non_dominated(problem, seen, baseline) -> list:
    """The feasible designs no other feasible design beats on both objectives (sorted by the
    first objective), one for each pair of values."""
    signs = [-1.0 if o.sense == "max" else 1.0 for o in problem.objectives]
    unique = {}
    for x, values in seen:
        if values["status"] == "ok" and min(_margins(problem, values, baseline) or [0]) >= 0:
            unique[tuple(np.round(x, 12))] = (x, values)
    points = list(unique.values())
    cost = [[s * v[o.key] for s, o in zip(signs, problem.objectives)] for _, v in points]
    front, taken = [], set()
    for point, c in zip(points, cost):
        beaten = any(all(o <= m for o, m in zip(other, c)) and other != c for other in cost)
        if not beaten and tuple(c) not in taken:   # designs of equal values: the first one
            taken.add(tuple(c))
            front.append(point)
    return sorted(front, key=lambda p: p[1][problem.objectives[0].key])


# -- results: the overlay, the CSV, the figure ---------------------------------------------

def overlay_text(problem: Problem, model, summary: dict, out: Path, command="") -> str:
    """The design as an overlay vehicle file that `extends` the vehicle (a bundled one by
    name, a file by its path from the overlay's folder): its [design] table the factors or
    values on the variables' parameters, and the provenance; the MODEL chosen its default."""
    from .vehicles import vehicle_path
    from .vehicles.files import load
    from .vehicles.registry import extends_reference, toml_value
    source = vehicle_path(problem.vehicle)
    base = extends_reference(source, out)
    name = load(source)["name"]
    stamp = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    objective = problem.objectives[0]
    lines = [f"# Written by `ridsim optimize` ({stamp}): {name}, problem {problem.name}.",
             "# The original file is unchanged; this one starts from it and sets the design's "
             "parameters.",
             f"extends = {toml_value(str(base))}",
             f"name = {toml_value(name + ' (' + problem.name + ')')}",
             f"description = {toml_value('optimised: ' + (problem.description or problem.name))}"]
    if model is not None:
        lines.append(f"default_model = {toml_value(model)}")
    lines += ["", "[design]", f"source = {toml_value(command or 'ridsim optimize')}",
              f"problem = {toml_value(str(Path(problem.source).resolve()))}",
              f"problem_sha256 = {toml_value(problem.source_sha256)}",
              f"written_utc = {toml_value(stamp)}",
              f"objective = {toml_value(objective.key)}",
              f"objective_value = {toml_value(summary['values'][objective.key])}",
              f"baseline_value = {toml_value(summary.get('baseline_value', math.nan))}"]
    scales = [(v, summary["x"][v.name]) for v in problem.variables if v.kind == "scale"]
    values = [(v, summary["x"][v.name]) for v in problem.variables if v.kind == "range"]
    lines += ["", "[design.scales]   # parameter pattern = factor on the file's value"]
    lines += [f"{toml_value(p)} = {x!r}" for v, x in scales for p in v.patterns]
    lines += ["", "[design.values]   # parameter pattern = value, SI"]
    lines += [f"{toml_value(p)} = {x!r}" for v, x in values for p in v.patterns]
    return "\n".join(lines) + "\n"


def outputs_of(out: Path) -> dict:
    """The files a job writes beside its archive: the table (CSV) and the figure."""
    return {"csv": out.with_suffix(".csv"), "figure": out.with_suffix(".png")}


def write_outputs(problem: Problem, report: dict, out: Path, overlay: Path | None = None,
                  force=False, command="") -> dict:
    """The CSV of every design evaluated (the front's flagged), the figure and, for one
    objective, the overlay vehicle file of the optimum (refused over an existing file unless
    `force`). Returns {csv, figure, overlay} paths."""
    from .plot.design import design_figure
    paths = outputs_of(out)
    goals = [g.key for g in problem.goals]
    names = [v.name for v in problem.variables]
    front = {(m["model"], tuple(np.round(list(s["x"].values()), 12)))
             for m in report["models"] for s in m.get("front", [])}
    with written(paths["csv"]) as scratch, open(scratch, "w") as handle:
        handle.write("model," + ",".join(names + goals) + ",status,feasible,front\n")
        for m in report["models"]:
            for row in m["history"]:
                x = row["x"]
                on_front = (m["model"], tuple(np.round(x, 12))) in front
                cells = [str(m["model"] or "")] + [f"{v!r}" for v in x] + [
                    "" if row.get(k) is None else f"{row[k]!r}" for k in goals] + [
                    row["status"], "1" if row["feasible"] else "0", "1" if on_front else "0"]
                handle.write(",".join(cells) + "\n")
    with written(paths["figure"]) as scratch:
        design_figure(problem, report, scratch)
    written_paths = {k: str(v) for k, v in paths.items()}
    if len(problem.objectives) == 1:
        target = Path(overlay) if overlay else out.with_name(f"{problem.name}.design.toml")
        if target.exists() and not force:
            raise InputError(f"{target} exists (an earlier design?): give another --overlay, "
                             "or --force to replace it")
        summary = dict(report["optimum"], baseline_value=report["baseline"]["values"][
            problem.objectives[0].key])
        with written(target) as scratch:
            scratch.write_text(overlay_text(problem, report["best_model"], summary, target,
                                            command))
        written_paths["overlay"] = str(target)
    return written_paths
