"""`ridsim calibrate`: a vehicle's named estimates fitted to the user's own measured runs.

The measurements file (TOML, MEASUREMENTS below; docs/measurements_file.md) lists runs, each a
course, a speed and a record, with measured metrics (seat peak and rms, pitch rms, ...) or a
measured trace (CSV) that the metrics are computed from as the model's are (25 Hz low-pass
before peak and rms, ride/metrics.py). The fit is weighted least squares on log ratios:

    r = (ln predicted - ln measured) / sigma,    sigma = the run's `uncertainty` (default 5 %),

over x_j = ln(scale_j), each estimate's factor on its parameters (the estimate's `parameters`
pattern, as `validate --bands` varies it), bounded by the estimate's own range (scipy's
least_squares, trust-region reflective). The Jacobian is central differences of whole runs
(`step` on the log scale), run at pipeline.GRADIENT_RTOL: at the ride tolerance a metric moves
with the step sequence by about 1e-3 of itself, and differenced that noise decorrelated two
estimates the runs can hardly tell apart (the test's rates and dampers, correlated 0.98: 8 %
and 12 % standard errors at rtol 1e-3 that moved with every change of the integrator's steps,
15 % and 18 % at 1e-5). Not the AD sensitivities through IDAS (sensitivities.py): over a
course a wheel crossing a vertex switches its force law, and the AD derivative misses the
jump term. Measured on the two-axle example's synthetic test (rates x1.25, dampers x0.8, two
runs over the triangular bump, 2 % noise): differences recover 50 900 +- 7 400 N/m and
1 680 +- 310 N s/m (truth 50 000 and 1 600), 156 runs in 6 s; the AD Jacobian gave
42 800 +- 1 400 and 1 339 +- 52, biased by 14-16 % with standard errors that do not cover it,
in 5 min (measured before the differences were tightened). No run a user measures is smooth in
that sense, so the differences are the only Jacobian offered.

Reported: each estimate's fitted value with its standard error (from the Jacobian at the fit,
(J^T J)^-1 times the reduced chi-square when that exceeds 1: the stated uncertainty is a floor,
not a licence), the correlations, each run's residuals, and each run's leave-one-out prediction
error (the fit refitted without that run, then predicting it). An estimate the data do not
identify (the Jacobian nearly singular along it, or its standard error more than half its
range's width on the log scale) is named, left at the file's value and given no fitted value;
the others are refitted with it held.

The fit is written as an overlay vehicle file that `extends` the vehicle (the original is never
changed): its [calibration] table holds the scales (applied to the parameters at build), the
fitted 5-95 % ranges that `validate --bands` and `limits --bands` sample instead of the file's,
and the fit's provenance, which every archive of a run of the overlay carries in its vehicle
spec.
"""
from __future__ import annotations

import csv
import datetime
import fnmatch
import hashlib
import math
import time
from pathlib import Path

import numpy as np

from . import pipeline
from .bands import Z_5_95, sampled_estimates
from .core.parameters import unknown_name_message
from .errors import InputError
from .inputs import read_text, read_toml
from .io.files import written
from .ride.metrics import G, trace_metrics   # G: the library's g, 9.81 (the thesis's)
from .schema import NUM, POS, Checker, Custom, Schema, file_json_schema, file_reference
from .study import overrides

# the metrics a run may give, and the trace channel each is computed from
METRICS = {
    "seat_peak_g": "seat_acc_g", "seat_rms_g": "seat_acc_g",
    "pitch_rms_rad_s2": "pitch_acc_rad_s2", "hull_peak_g": "hull_acc_g",
    "absorbed_power_w": "seat_acc_g", "seat_wk_rms_m_s2": "seat_acc_g",
    "seat_vdv_m_s175": "seat_acc_g",
}
# a trace's columns: its name -> (the model output it stands for, the factor to SI)
CHANNELS = {"seat_acc_g": ("seat_acc_y", G), "hull_acc_g": ("hull_acc_y", G),
            "pitch_acc_rad_s2": ("pitch_acc", 1.0)}
MIN_TRACE_HZ = 60.0     # above twice the 25 Hz low-pass the peak and rms are taken after
UNIDENTIFIED_CONDITION = 1e-6   # singular value over the largest below which a direction is null
UNIDENTIFIED_SPAN = 0.5         # standard error over the range's log width beyond which, too


def _window(check, where, value):
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value) or not 0 <= value[0] < value[1]):
        check.fail(where, f"must be [start, stop] seconds with 0 <= start < stop, got {value!r}")


def _fitted(check, where, value):
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        check.fail(where, "must be a non-empty array of metric names")
    for name in value:
        if name not in METRICS:
            check.fail(where, unknown_name_message("metric", name, METRICS))


MEASURED = Schema(
    {"seat_peak_g": (NUM, POS, False, "seat vertical acceleration, peak after the 25 Hz "
                                      "low-pass, g"),
     "seat_rms_g": (NUM, POS, False, "seat vertical acceleration, rms after the low-pass, g"),
     "pitch_rms_rad_s2": (NUM, POS, False, "hull pitch acceleration, rms after the low-pass, "
                                           "rad/s^2"),
     "hull_peak_g": (NUM, POS, False, "hull c.g. vertical acceleration, peak, g"),
     "absorbed_power_w": (NUM, POS, False, "the driver's absorbed power, W (the form of "
                                           "ride/absorbed_power.py's default)"),
     "seat_wk_rms_m_s2": (NUM, POS, False, "ISO 2631-1 Wk-weighted seat rms, m/s^2"),
     "seat_vdv_m_s175": (NUM, POS, False, "ISO 2631-1 vibration dose value, m/s^1.75")},
    {"seat_peak_g": (1e-4, 50.0), "seat_rms_g": (1e-5, 20.0), "pitch_rms_rad_s2": (1e-4, 500.0),
     "hull_peak_g": (1e-4, 50.0), "absorbed_power_w": (1e-6, 1e4),
     "seat_wk_rms_m_s2": (1e-4, 200.0), "seat_vdv_m_s175": (1e-4, 1e3)},
    title="[runs.measured]", name="measured")
RUN = Schema(
    {"name": ("str", None, True, "the run's name, unique in the file (the report names runs by "
                                 "it)"),
     "course": ("str", None, True, "a course name (`ridsim courses`) or a profile CSV (x, y in "
                                   "metres), relative to this file"),
     "speed_kmh": (NUM, POS, True, "the run's speed, km/h (the thesis simulated the rms of "
                                   "the measured speed trace)"),
     "duration_s": (NUM, POS, True, "seconds simulated, from the vehicle's front at the "
                                    "course's start"),
     "window_s": ("custom", Custom(_window, "[start, stop]", "window"), False,
                  "the part of the simulated record the metrics cover, s (default: all of it)"),
     "model": ("str", None, False, "the vehicle's MODEL for this run (default: its "
                                   "default_model)"),
     "seed": (NUM, POS, False, "the sample of a synthetic random course (default 0)"),
     "uncertainty": (NUM, POS, False, "the measured metrics' relative standard deviation "
                                      "(default 0.05: 5 %)"),
     "measured": ("table", MEASURED, False, "measured metrics"),
     "trace": ("str", None, False, "CSV of the measured record, relative to this file: a "
                                   "header line, then a column t_s and any of seat_acc_g, "
                                   "hull_acc_g, pitch_acc_rad_s2 (uniformly sampled, at least "
                                   "60 Hz); the metrics are computed from it as the model's "
                                   "are, over the whole trace (cut it to the record window)"),
     "fit": ("custom", Custom(_fitted, "array of metric names", "metrics",
                              {"type": "array", "items": {"enum": list(METRICS)}}), False,
             "the metrics fitted (default: every one the run gives)")},
    {"speed_kmh": (0.5, 180.0), "duration_s": (0.1, 600.0), "seed": (1, 2 ** 31),
     "uncertainty": (1e-3, 1.0)},
    title="[[runs]]", name="run")
MEASUREMENTS = Schema(
    {"vehicle": ("str", None, False, "the vehicle the runs were measured on: checked against "
                                     "the one calibrated (its name or its file's stem)"),
     "description": ("str", None, False, "one line"),
     "runs": ("tables", RUN, True, "the measured runs [[runs]]")},
    title="(top level)", name="measurements")


def measurements_markdown() -> str:
    """The measurements file's reference (docs/measurements_file.md is this text)."""
    return file_reference(
        "# Measurements files: the reference",
        "Generated by `ridsim schema --measurements` from `ridsim_sym/calibrate.py` (do not "
        "edit: a test compares). A measurements file is TOML listing the runs a user measured "
        "on their own vehicle, for `ridsim calibrate VEHICLE FILE`, which fits the vehicle's "
        "named estimates to them and writes an overlay vehicle file (docs/uncertainty.md, "
        "'Calibrating to your own runs'). `ridsim schema --json-schema measurements` writes "
        "it as a JSON Schema.", EXAMPLE, (MEASUREMENTS, RUN, MEASURED))


def json_schema() -> dict:
    """The measurements file as a JSON Schema (draft 2020-12)."""
    return file_json_schema("ridsim_sym measurements file", MEASUREMENTS)


EXAMPLE = """
vehicle = "m113a1-B"
description = "config B over the 6 in half-round (Table 3.3's run S-19-1-3)"

[[runs]]
name = "S-19-1-3"
course = "half-round-6in"
speed_kmh = 14.3
duration_s = 2.5
uncertainty = 0.05           # 5 % on each measured metric
[runs.measured]
seat_peak_g = 0.660
seat_rms_g = 0.197
pitch_rms_rad_s2 = 1.60

[[runs]]
name = "proving-ground-13"
course = "proving_ground.csv"   # the course's profile, x and y in metres
speed_kmh = 13.5
duration_s = 20.0
window_s = [5.0, 20.0]       # the metrics of the settled part
trace = "proving-ground-13.csv"   # t_s, seat_acc_g, pitch_acc_rad_s2: metrics computed from it
"""


def load_measurements(path) -> dict:
    """The checked measurements file: every run with its measured metrics (from `measured`
    and from its `trace`) and the metrics fitted."""
    path = Path(path)
    data = read_toml(path, "measurements file")
    check = Checker(path)
    check.table("", data, MEASUREMENTS)
    if not data["runs"]:
        check.fail("runs", "lists no run")
    names = set()
    for i, run in enumerate(data["runs"], start=1):
        where = f"runs[{i}]"
        if run["name"] in names:
            check.fail(f"{where}.name", f"{run['name']!r} names two runs")
        names.add(run["name"])
        if "seed" in run and not float(run["seed"]).is_integer():
            check.fail(f"{where}.seed", f"must be a whole number, got {run['seed']!r}")
        if "window_s" in run and run["window_s"][1] > run["duration_s"]:
            check.fail(f"{where}.window_s", f"ends at {run['window_s'][1]:g} s, after the "
                                            f"run's duration_s ({run['duration_s']:g} s)")
        measured = dict(run.get("measured", {}))
        if "trace" in run:
            from_trace = trace_file_metrics(path.parent / run["trace"], f"{path}: {where}.trace")
            both = sorted(set(measured) & set(from_trace))
            if both:
                check.fail(where, f"{', '.join(both)} given both in measured and by the trace: "
                                  "keep one")
            measured |= from_trace
        if not measured:
            check.fail(where, "gives no measured metric (a [runs.measured] table or a trace)")
        fitted = run.get("fit", sorted(measured))
        missing = [m for m in fitted if m not in measured]
        if missing:
            check.fail(f"{where}.fit", f"{', '.join(missing)} not measured in this run")
        course = run["course"]
        if course.lower().endswith(".csv"):
            course = str(path.parent / course)
        run.update(measured=measured, fit=fitted, course=course,
                   uncertainty=run.get("uncertainty", 0.05))
    return data | {"file": str(path)}


def trace_file_metrics(path: Path, where: str) -> dict:
    """The metrics of a measured trace CSV, computed as the model's are (trace_metrics)."""
    text = read_text(path, "trace file")
    rows = [r for r in csv.reader(text.splitlines()) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 3:
        raise InputError(f"{where}: {path} needs a header line and at least two samples")
    header = [h.strip() for h in rows[0]]
    unknown = [h for h in header if h != "t_s" and h not in CHANNELS]
    if "t_s" not in header or unknown or len(set(header)) < len(header):
        raise InputError(f"{where}: {path}: the header must name t_s and channels among "
                         f"{', '.join(CHANNELS)} once each (units in the names), got "
                         f"{','.join(header)}")
    try:
        values = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError:
        raise InputError(f"{where}: {path}: every line after the header must be numbers") \
            from None
    if values.shape[1] != len(header) or not np.isfinite(values).all():
        raise InputError(f"{where}: {path}: every line needs {len(header)} finite numbers")
    t = values[:, header.index("t_s")]
    dt = np.diff(t)
    if not (dt > 0).all() or np.ptp(dt) > 0.01 * dt.mean():
        raise InputError(f"{where}: {path}: t_s must rise in equal steps (resample the record "
                         "uniformly)")
    if 1.0 / dt.mean() < MIN_TRACE_HZ:
        raise InputError(f"{where}: {path}: sampled at {1 / dt.mean():.3g} Hz, below the "
                         f"{MIN_TRACE_HZ:g} Hz a 25 Hz low-pass needs")
    given = [h for h in header if h in CHANNELS]
    outputs = {output: np.zeros_like(t) for output, _ in CHANNELS.values()}
    for name in given:
        output, factor = CHANNELS[name]
        outputs[output] = values[:, header.index(name)] * factor
    metrics = trace_metrics(t - t[0], outputs)
    return {m: float(metrics[m]) for m, channel in METRICS.items() if channel in given}


def chosen_estimates(spec: dict, names, asked=None) -> list[dict]:
    """The estimates fitted: those asked for by name (each must set parameters of the
    model), or every estimate with a range that `validate --bands` samples. Each gets its
    bounds (its range, divided by an earlier calibration's scale) and value (the file's, times
    that scale)."""
    entries = {e["name"]: e for e in spec.get("estimates", [])}
    if asked is None:
        chosen = [e["name"] for e in sampled_estimates(spec, names)]
        if not chosen:
            raise InputError(f"{spec['name']}: no estimate with a range sets this model's "
                             "parameters: name them with --estimates")
    else:
        chosen = list(asked)
    out = []
    for name in chosen:
        if name not in entries:
            raise InputError("--estimates: " + unknown_name_message("estimate", name, entries))
        entry = entries[name]
        pattern = entry.get("parameters")
        if pattern is None:
            raise InputError(f"--estimates: {name} sets no model parameter (it is a reading: "
                             f"{entry.get('range_reason') or entry['source']}), so it cannot "
                             "be fitted")
        if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
            raise InputError(f"--estimates: {name} ({pattern}) sets no parameter of this "
                             "model")
        low, high = entry.get("range", (0.5, 2.0))
        # a calibrated vehicle's parameters already carry an earlier fit's scale: the bounds
        # keep the total within the estimate's own range
        earlier = spec.get("calibration", {}).get("scales", {}).get(pattern, 1.0)
        out.append({"name": name, "pattern": pattern, "value": entry["value"] * earlier,
                    "unit": entry["unit"], "bounds": (low / earlier, high / earlier),
                    "bounded_by": "its range" if "range" in entry
                    else "0.5-2x (the estimate states no range)"})
    return out


class _Runs:
    """The measured runs' predictions at a point x (log scales of the estimates), each run
    prepared (compiled) once and each point computed once."""

    def __init__(self, vehicle, runs, estimates, progress=None):
        self.runs, self.estimates, self.progress = runs, estimates, progress
        self.cases = {}
        for run in runs:
            self._tell(f"preparing {run['name']}")
            case = pipeline.prepare(vehicle, run["course"], model=run.get("model"),
                                    speed_kmh=run["speed_kmh"],
                                    seed=int(run["seed"]) if "seed" in run else None)
            self.cases[run["name"]] = case
        self.memo: dict = {}
        self.count = 0

    def _tell(self, text):
        if self.progress is not None:
            self.progress(text)

    def metrics(self, run, x) -> dict:
        key = (run["name"], tuple(np.round(x, 12)))
        if key not in self.memo:
            case = self.cases[run["name"]]
            names = case.model.parameters.names
            nominal = dict(zip(names, case.model.parameters.values()))
            scales = {e["pattern"]: math.exp(v) for e, v in zip(self.estimates, x)}
            values = overrides(scales, dict.fromkeys(scales, "scale"), names, nominal)
            values["V"] = run["speed_kmh"] / 3.6
            case.p = case.model.p(values)
            window = tuple(run["window_s"]) if "window_s" in run else None
            # differenced runs: at the ride tolerance the Jacobian is the step sequence's
            self.memo[key] = pipeline.run(case, run["duration_s"], window=window,
                                          rtol=pipeline.GRADIENT_RTOL, metrics_only=True)[3]
            self.count += 1
        return self.memo[key]

    def rows(self, x, left_out=None) -> np.ndarray:
        """The weighted log residuals of every fitted metric of every run (but `left_out`)."""
        out = []
        for run in self.runs:
            if run["name"] == left_out:
                continue
            predicted = self.metrics(run, x)
            for metric in run["fit"]:
                value = predicted[metric]
                if value is None or not value > 0:
                    raise InputError(f"run {run['name']}: the model gives {metric} = {value} "
                                     "(a vehicle without that output?): drop it from `fit`")
                out.append((math.log(value) - math.log(run["measured"][metric]))
                           / run["uncertainty"])
        return np.array(out)


def _jacobian(runs: _Runs, x, free, step, left_out=None) -> np.ndarray:
    columns = []
    for j in free:
        ends = []
        for sign in (1, -1):
            shifted = np.array(x, dtype=float)
            shifted[j] += sign * step
            ends.append(runs.rows(shifted, left_out))
        columns.append((ends[0] - ends[1]) / (2 * step))
    return np.array(columns).T


def _solve(runs: _Runs, x0, free, bounds, step, left_out=None):
    from scipy.optimize import least_squares

    def full(z):
        x = np.array(x0, dtype=float)
        x[free] = z
        return x

    def jac(z):
        return _jacobian(runs, full(z), free, step, left_out)

    low = np.array([bounds[j][0] for j in free])
    high = np.array([bounds[j][1] for j in free])
    start = np.clip(np.asarray(x0, dtype=float)[free], low + 1e-9, high - 1e-9)
    solution = least_squares(lambda z: runs.rows(full(z), left_out), start, jac=jac,
                             bounds=(low, high), method="trf", x_scale=1.0, xtol=1e-4,
                             ftol=1e-6, max_nfev=40)
    return full(solution.x), solution


def _identification(J, free, estimates, bounds):
    """(covariance of the free log scales, their names the data do not identify)."""
    names = [estimates[j]["name"] for j in free]
    if J.size == 0:
        return None, names
    u, s, vt = np.linalg.svd(J, full_matrices=True)
    null = [k for k in range(vt.shape[0]) if k >= s.size or s[k] < UNIDENTIFIED_CONDITION * s[0]]
    bad = {names[i] for k in null for i in np.flatnonzero(np.abs(vt[k]) > 0.3)}
    covariance = np.linalg.pinv(J.T @ J)
    for i, j in enumerate(free):
        width = bounds[j][1] - bounds[j][0]
        if not math.sqrt(max(covariance[i, i], 0.0)) <= UNIDENTIFIED_SPAN * width:
            bad.add(names[i])
    return covariance, [n for n in names if n in bad]


def calibrate(vehicle, measurements_path, estimate_names=None, step=0.02,
              progress=None) -> dict:
    """The fit of the vehicle's estimates to the measured runs (see the module's text)."""
    from .vehicles import vehicle_path
    from .vehicles.files import load
    if not (math.isfinite(step) and 1e-4 <= step <= 0.2):
        raise InputError(f"--step must lie in 1e-4 .. 0.2 (on the log scale), got {step}")
    start = time.perf_counter()
    measured = load_measurements(measurements_path)
    spec = load(vehicle_path(vehicle))
    said = measured.get("vehicle")
    calibrated_from = spec.get("calibration", {}).get("vehicle")    # an overlay's vehicle
    if said is not None and said not in (spec["name"], Path(str(vehicle)).stem,
                                         calibrated_from):
        raise InputError(f"{measurements_path}: vehicle = {said!r}, but the vehicle calibrated "
                         f"is {spec['name']!r}")
    from .components import course
    from .vehicles import vehicle as build
    names = sorted({n for model in {run.get("model") for run in measured["runs"]}
                    for n in build(vehicle, course("flat"), model=model).model.parameters.names})
    estimates = chosen_estimates(spec, names, estimate_names)     # before any compiling
    runs = _Runs(vehicle, measured["runs"], estimates, progress)
    bounds = [(math.log(e["bounds"][0]), math.log(e["bounds"][1])) for e in estimates]
    n = len(estimates)
    zero = np.zeros(n)
    file_rows = runs.rows(zero)
    free = list(range(n))
    runs._tell(f"fitting {n} estimates to {file_rows.size} measured metrics")
    x, solution = _solve(runs, zero, free, bounds, step)
    J = np.atleast_2d(solution.jac)
    covariance, unidentified = _identification(J, free, estimates, bounds)
    if unidentified:
        free = [j for j in free if estimates[j]["name"] not in unidentified]
        held = np.array([0.0 if estimates[j]["name"] in unidentified else x[j] for j in range(n)])
        if free:
            runs._tell(f"refitting without {', '.join(unidentified)} (not identified)")
            x, solution = _solve(runs, held, free, bounds, step)
            J = np.atleast_2d(solution.jac)
            covariance = np.linalg.pinv(J.T @ J)
        else:
            x, covariance = held, None
    residuals = runs.rows(x)
    m, k = residuals.size, len(free)
    chi2 = float(residuals @ residuals)
    inflation = max(1.0, chi2 / (m - k)) if m > k else 1.0
    if covariance is not None:
        covariance = covariance * inflation
    report = _report(estimates, x, free, covariance, bounds, unidentified)
    loo = _leave_one_out(runs, x, free, bounds, step)
    return {"vehicle": spec["name"], "vehicle_file": spec["file"],
            "earlier_scales": dict(spec.get("calibration", {}).get("scales", {})),
            "measured_vehicle": said or calibrated_from or spec["name"],
            "measurements": str(measurements_path),
            "measurements_sha256": hashlib.sha256(
                read_text(measurements_path, "measurements file").encode()).hexdigest(),
            "models": sorted({c.vehicle.spec["model"] for c in runs.cases.values()}),
            "step": step, "estimates": report,
            "correlations": _correlations(covariance, [estimates[j]["name"] for j in free]),
            "unidentified": unidentified,
            "chi2": chi2, "metrics_fitted": m, "dof": m - k, "se_inflation": math.sqrt(inflation),
            "runs": _run_rows(runs, zero, x, loo), "cost_file": float(file_rows @ file_rows),
            "runs_made": runs.count, "wall_s": time.perf_counter() - start,
            "warnings": _warnings(report, unidentified, m, k)}


def _report(estimates, x, free, covariance, bounds, unidentified) -> list[dict]:
    out = []
    for j, e in enumerate(estimates):
        row = {"name": e["name"], "parameters": e["pattern"], "unit": e["unit"],
               "file_value": e["value"], "bounds": list(e["bounds"]),
               "bounded_by": e["bounded_by"]}
        if e["name"] in unidentified or j not in free:
            out.append(row | {"identified": False, "scale": None, "value": None, "se": None,
                              "p5": None, "p95": None})
            continue
        i = free.index(j)
        se_log = math.sqrt(max(covariance[i, i], 0.0))
        scale = math.exp(x[j])
        at_bound = min(abs(x[j] - bounds[j][0]), abs(x[j] - bounds[j][1])) < 1e-3
        out.append(row | {"identified": True, "scale": scale, "value": e["value"] * scale,
                          "se_log": se_log, "se": e["value"] * scale * se_log,
                          "p5": e["value"] * scale * math.exp(-Z_5_95 * se_log),
                          "p95": e["value"] * scale * math.exp(Z_5_95 * se_log),
                          "at_bound": at_bound})
    return out


def _correlations(covariance, names) -> dict:
    if covariance is None or not names:
        return {}
    sd = np.sqrt(np.clip(np.diag(covariance), 1e-300, None))
    r = covariance / np.outer(sd, sd)
    return {a: {b: float(r[i, k]) for k, b in enumerate(names)} for i, a in enumerate(names)}


def _leave_one_out(runs: _Runs, x, free, bounds, step) -> dict:
    """Each run's metrics predicted by the fit refitted without it (from the full fit)."""
    if len(runs.runs) < 2 or not free:
        return {}
    out = {}
    for run in runs.runs:
        runs._tell(f"leave-one-out: without {run['name']}")
        refit, _ = _solve(runs, x, free, bounds, step, left_out=run["name"])
        out[run["name"]] = runs.metrics(run, refit)
    return out


def _run_rows(runs: _Runs, zero, x, loo) -> list[dict]:
    rows = []
    for run in runs.runs:
        before, after = runs.metrics(run, zero), runs.metrics(run, x)
        metrics = {}
        for metric in run["fit"]:
            value = run["measured"][metric]
            pct = lambda predicted: 100.0 * (predicted / value - 1.0)
            metrics[metric] = {"measured": value, "file": before[metric],
                               "fitted": after[metric], "file_pct": pct(before[metric]),
                               "residual_pct": pct(after[metric])}
            if run["name"] in loo:
                metrics[metric]["loo_pct"] = pct(loo[run["name"]][metric])
        rows.append({"name": run["name"], "course": run["course"],
                     "speed_kmh": run["speed_kmh"], "metrics": metrics})
    return rows


def _warnings(report, unidentified, m, k) -> list[str]:
    out = [f"{name}: not identified by these runs (its direction is nearly flat, or its "
           "standard error exceeds half its range): left at the file's value, no fitted value "
           "reported" for name in unidentified]
    out += [f"{r['name']}: fitted at the bound of {r['bounded_by']} ({r['scale']:.3g} x the "
            "file's value): the data pull it further; its standard error does not cover that"
            for r in report if r.get("at_bound")]
    if m <= k:
        out.append(f"{m} measured metrics for {k} estimates: the fit interpolates, and its "
                   "standard errors assume the stated uncertainty alone")
    return out


# -- the overlay ------------------------------------------------------------------------------

def overlay_text(fit: dict, out: Path, command: str = "") -> str:
    """The overlay vehicle file of a fit: `extends` the vehicle (a bundled one by name, a file
    by its path from the overlay's folder), its [calibration] table the scales, the fitted
    ranges and the provenance."""
    from .vehicles.registry import extends_reference, toml_value
    base = extends_reference(fit["vehicle_file"], out)
    fitted = [e for e in fit["estimates"] if e["identified"]]
    written_utc = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    lines = [f"# Written by `ridsim calibrate` ({written_utc}): {fit['vehicle']} fitted to "
             f"{fit['measurements']}.",
             "# The original file is unchanged; this one starts from it and scales the fitted "
             "estimates' parameters.",
             f"extends = {toml_value(str(base))}",
             f"name = {toml_value(fit['vehicle'] + ' (calibrated)')}",
             f"description = {toml_value('calibrated to ' + Path(fit['measurements']).name)}",
             "", "[calibration]",
             f"vehicle = {toml_value(fit['measured_vehicle'])}",
             f"source = {toml_value(command or 'ridsim calibrate')}",
             f"measurements = {toml_value(str(Path(fit['measurements']).resolve()))}",
             f"measurements_sha256 = {toml_value(fit['measurements_sha256'])}",
             f"written_utc = {toml_value(written_utc)}",
             f"models = {toml_value(fit['models'])}",
             f"unidentified = {toml_value(fit['unidentified'])}",
             f"chi2 = {fit['chi2']!r}", f"metrics_fitted = {fit['metrics_fitted']}",
             "", "[calibration.scales]   # parameter pattern = factor on the file's value"]
    # tables merge key by key over the file extended: a pattern an earlier calibration scaled
    # gets the product (the scales apply to the original file's values)
    earlier = fit.get("earlier_scales", {})
    lines += [f"{toml_value(e['parameters'])} = {e['scale'] * earlier.get(e['parameters'], 1.0)!r}"
              for e in fitted]
    lines += ["", "[calibration.ranges]   # estimate = its fitted 5-95 % range, as factors on "
                  "the calibrated value (what the bands sample)"]
    spread = lambda e: [math.exp(-Z_5_95 * e["se_log"]), math.exp(Z_5_95 * e["se_log"])]
    lines += [f"{toml_value(e['name'])} = {toml_value(spread(e))}" for e in fitted]
    lines += ["", "[calibration.fitted]   # estimate = [value, standard error] in its unit"]
    lines += [f"{toml_value(e['name'])} = {toml_value([e['value'], e['se']])}" for e in fitted]
    return "\n".join(lines) + "\n"


def write_overlay(fit: dict, out, command: str = "", force=False) -> Path:
    out = Path(out)
    if out.exists() and not force:
        raise InputError(f"{out} exists (an earlier calibration?): give another --out, or "
                         "--force to replace it")
    if not out.name.endswith(".toml"):
        raise InputError(f"--out {out}: an overlay vehicle file ends in .toml")
    with written(out) as scratch:
        scratch.write_text(overlay_text(fit, out, command))
    return out
