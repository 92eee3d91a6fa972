"""`ridsim validate`: the calibration set of data_and_targets.md sec 4 side by side with the
thesis, then predictions for the field-test conditions that have no disclosed target.

Rows: natural frequencies (secant stiffness, the thesis's sec 2.6 method) of the M113A1 MODEL I
and MODEL III in configurations A-D (Tables 3.5, 5.3), the measured ride resonances of the sine
course (Table 3.6, against the thesis's MODEL I and our MODEL III), the SFAV and M923 (Tables 6.2,
6.4), and the config B 6" run at 14.3 km/h against the field data (thesis column: its MODEL III,
Table 5.4). Predictions (no target): the 6" runs of Table 3.3, the 8" obstacle at 7.7, 12.8 and
18.9 km/h, the sine course at the resonance speeds of Fig 3.11 and at 6.7 km/h, LETE48 at
13.5 km/h and the Belgian pave at 35 km/h (both synthetic profiles), all config B MODEL III
unless the condition names another configuration.
"""
from __future__ import annotations

import numpy as np

from . import pipeline
from .io.files import written
from .ride.absorbed_power import DEFAULT_FORM, FORMS
from .ride.metrics import power_key

FREQUENCY_TARGETS = {  # bounce, pitch, wheel/arm 1..5 (Tables 3.5 and 5.3)
    ("I", "A"): [1.654, 1.239, 11.39, 12.20, 12.26, 12.34, 11.97],
    ("I", "B"): [1.856, 1.316, 11.32, 12.08, 12.05, 12.01, 11.41],
    ("I", "C"): [1.866, 1.325, 11.47, 12.03, 12.00, 11.98, 11.53],
    ("I", "D"): [1.848, 1.307, 11.17, 12.13, 12.09, 12.05, 11.29],
    ("III", "A"): [1.539, 1.163, 9.253, 9.606, 9.522, 9.460, 9.110],
    ("III", "B"): [1.699, 1.196, 8.971, 9.401, 9.313, 9.249, 8.834],
    ("III", "C"): [1.702, 1.199, 9.071, 9.387, 9.303, 9.244, 8.929],
    ("III", "D"): [1.694, 1.189, 8.778, 9.346, 9.254, 9.184, 8.648],
}
MODE_NAMES = ["bounce", "pitch", "wheel 1", "wheel 2", "wheel 3", "wheel 4", "wheel 5"]
MEASURED_RESONANCES = {"A": (1.71, 1.41), "B": (1.97, 1.28)}     # Table 3.6: bounce, pitch
WHEELED_TARGETS = {"sfav": [1.37, 1.71, 11.2, 12.5],
                   "m923": [1.58, 1.82, 5.94, 6.70, 7.62, 18.0]}
FIELD_6IN = {"seat_peak_g": 0.660, "seat_rms_g": 0.197, "pitch_rms_rad_s2": 1.60}
THESIS_6IN = {"seat_peak_g": 0.583, "seat_rms_g": 0.175, "pitch_rms_rad_s2": 1.45}
HULL_LENGTH = 4.9     # m, M113A1 front to rear: the time to pass an obstacle, plus a second

PREDICTIONS = (
    [("B", "half-round-6in", v, w) for v, w in ((20.1, 2.5), (29.4, 1.8))]
    + [("C", "half-round-6in", v, w) for v, w in ((14.9, 2.5), (22.3, 2.0), (28.2, 1.6))]
    + [("D", "half-round-6in", v, w) for v, w in ((15.4, 2.5), (22.3, 2.0), (28.5, 1.6))]
    + [("B", "half-round-8in", v, None) for v in (7.7, 12.8, 18.9)]
    + [("A", "sine", 4.7, 5.0), ("B", "sine", 5.4, 5.0), ("B", "sine", 6.7, 5.0)]
    + [("B", "lete48", 13.5, 20.0), ("B", "belgian-pave", 35.0, 20.0)]
)


def run_window(speed_kmh, window=None) -> float:
    """A prediction's run: its record window, or the time to pass an obstacle and a second."""
    return window or HULL_LENGTH / (speed_kmh / 3.6) + 1.0


def _target_order(case, modes):
    """Indices of `modes` in the targets' order: hull bounce, pitch (None where no mode is
    dominated by it), then the stations 1..5 by the coordinate that dominates each mode, or
    ascending where two modes share a dominant coordinate."""
    names = case.model.coordinate_names
    stations = [n for n in names if n not in ("y_h", "theta_h")]
    index = {d: k for k, d in enumerate(modes.dominant)}
    hull = [index.get("y_h"), index.get("theta_h")]
    if len(index) < len(names):
        return hull + [k for k, d in enumerate(modes.dominant) if d in stations]
    return hull + [index[s] for s in stations]


# Config B, MODEL II (secant stiffness), by wheel model (Table 4.4: point contact and rigid tread
# band share a column) and by track model (Table 4.9), in MODE_NAMES' order.
TABLE_4_4 = {
    "point": (1.885, 1.343, 12.82, 12.87, 12.85, 12.84, 12.83),
    "tread-band": (1.885, 1.343, 12.82, 12.87, 12.85, 12.84, 12.83),
    "fixed-footprint": (1.866, 1.324, 11.89, 12.59, 12.54, 12.50, 11.94),
    "adaptive-footprint": (1.842, 1.307, 11.32, 11.95, 11.91, 11.88, 11.37),
    "adaptive-spring": (1.843, 1.307, 11.34, 11.97, 11.93, 11.89, 11.39),
}
TABLE_4_9 = {
    "1": (1.856, 1.316, 11.34, 12.08, 12.05, 12.01, 11.40),
    "2": (1.843, 1.307, 11.34, 11.97, 11.93, 11.89, 11.39),
    "3": (1.841, 1.306, 11.37, 11.99, 11.95, 11.92, 11.43),
    "4": (1.820, 1.345, 11.97, 11.94, 11.93, 11.95, 11.92),
}


def _tell(progress, text):
    if progress is not None:
        progress(text)


def model_ii_rows(progress=None):
    """Tables 4.4 and 4.9: config B's MODEL II frequencies by wheel and by track model (modes
    only: the models stay on CasADi's VM, nothing is compiled)."""
    rows = []
    for table, column, targets in ([("Table 4.4", {"wheel": k}, v) for k, v in TABLE_4_4.items()]
                                   + [("Table 4.9", {"track": k}, v)
                                      for k, v in TABLE_4_9.items()]):
        label = (f"{column['wheel']} wheels" if "wheel" in column
                 else f"track {column['track']}")
        _tell(progress, f"MODEL II modes, {label}")
        case = pipeline.prepare("m113a1-B", "flat", model="II", compile_c=False, **column)
        rows += [_row(f"m113a1-B MODEL II, {label}, {name} Hz ({table})", t, t, f)
                 for name, t, f in zip(MODE_NAMES, targets, frequencies(case))]
    return rows


def _pick(f_hz, k):
    return np.nan if k is None else float(f_hz[k])


def frequencies(case, stiffness="secant"):
    """Secant (or tangent) frequencies in the targets' order (_target_order)."""
    _, modes = pipeline.modes(case, stiffness=stiffness)
    return [_pick(modes.f_hz, k) for k in _target_order(case, modes)]


def secant_and_tangent(case):
    """The secant frequencies in the targets' order and, beside each, the tangent-stiffness
    frequency of the same mode (pipeline.tangent_beside)."""
    settled, secant = pipeline.modes(case, stiffness="secant")
    tangent, _ = pipeline.tangent_beside(case, settled, secant)
    order = _target_order(case, secant)
    return [_pick(secant.f_hz, k) for k in order], [_pick(tangent, k) for k in order]


def _row(quantity, target, thesis, ours):
    return {"quantity": quantity, "target": target, "thesis": thesis, "ours": float(ours),
            "error_pct": 100.0 * (float(ours) / target - 1.0)}


def calibration_rows(progress=None):
    """The calibration set, target beside ours; `progress(text)` is told of each step."""
    rows = []
    for (model, config), targets in FREQUENCY_TARGETS.items():
        _tell(progress, f"m113a1-{config} MODEL {model} modes")
        case = pipeline.prepare(f"m113a1-{config}", "flat", model=model)
        ours = frequencies(case)
        rows += [_row(f"m113a1-{config} MODEL {model} {name} Hz", t, t, f)
                 for name, t, f in zip(MODE_NAMES, targets, ours)]
        if model == "III" and config in MEASURED_RESONANCES:
            source = "Table 3.6, sine course"
            thesis = FREQUENCY_TARGETS[("I", config)][:2]
            rows += [_row(f"m113a1-{config} measured {name} resonance Hz ({source})", t, th, f)
                     for name, t, th, f in zip(("bounce", "pitch"),
                                               MEASURED_RESONANCES[config], thesis, ours)]
    rows += model_ii_rows(progress)
    for name, targets in WHEELED_TARGETS.items():
        _tell(progress, f"{name} modes")
        ours = np.sort(frequencies(pipeline.prepare(name, "flat")))
        rows += [_row(f"{name} mode {k} Hz", t, t, f)
                 for k, (t, f) in enumerate(zip(targets, ours), start=1)]
    for model in ("I", "II"):          # the thesis's MODEL I and II figures are not disclosed
        _tell(progress, f'm113a1-B MODEL {model} over the 6"')
        other = pipeline.run(pipeline.prepare("m113a1-B", "half-round-6in", model=model,
                                              speed_kmh=14.3), 2.5)[3]
        rows += [_row(f'm113a1-B MODEL {model} 6" at 14.3 km/h {key}', FIELD_6IN[key], None,
                      other[key]) for key in FIELD_6IN]
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="III", speed_kmh=14.3)
    result, _, _, metrics = pipeline.run(case, 2.5)
    rows += [_row(f'm113a1-B MODEL III 6" at 14.3 km/h {key}', FIELD_6IN[key], THESIS_6IN[key],
                  metrics[key]) for key in FIELD_6IN]
    return rows, (case, result, metrics)


RANDOM_COURSE_SEEDS = 3      # samples of a synthetic random course per prediction


def prediction_rows(archive=None, progress=None, absorbed_power=DEFAULT_FORM):
    """One row per field-test condition; on a synthetic random course the metrics are the mean
    over RANDOM_COURSE_SEEDS samples, with their range ("spread": metric -> [min, max]);
    absorbed_power_w by the form `absorbed_power` (both forms are in every row)."""
    from .components.terrain import RANDOM_COURSES
    from .io import write_run
    rows = []
    for config, course, speed, window in PREDICTIONS:
        window = run_window(speed, window)
        seeds = range(RANDOM_COURSE_SEEDS) if course in RANDOM_COURSES else [None]
        samples = []
        for seed in seeds:
            _tell(progress, f"m113a1-{config} {course} at {speed:g} km/h"
                            + ("" if seed is None else f", seed {seed}"))
            case = pipeline.prepare(f"m113a1-{config}", course, model="III", speed_kmh=speed,
                                    seed=seed)
            result, _, modes, metrics = pipeline.run(case, window, absorbed_power=absorbed_power)
            samples.append(metrics)
            if archive:
                suffix = "" if seed is None else f"_seed{seed}"
                write_run(archive, f"validate_{config}_{course}_{speed:g}kmh{suffix}", result,
                          case.vehicle.spec, metrics, modes,
                          {"course": case.course.spec(), "speed_kmh": speed})
        numbers = [k for k, v in samples[0].items() if isinstance(v, (int, float))]
        row = {"condition": f"m113a1-{config} {course} at {speed:g} km/h, {window:.1f} s",
               "synthetic_course": case.course.synthetic, **samples[0],
               **{k: float(np.mean([m[k] for m in samples])) for k in numbers}}
        if len(samples) > 1:
            row["condition"] += f", mean of seeds 0-{len(samples) - 1}"
            row["spread"] = {k: [float(min(m[k] for m in samples)),
                                 float(max(m[k] for m in samples))] for k in numbers}
        rows.append(row)
    return rows


def frequency_sets() -> list[dict]:
    """Every disclosed frequency table `validate --bands` bands: {table, vehicle, model, wheel,
    track, targets, names, sort, calibrated}. `calibrated`: an estimate was fitted to it
    (Table 3.5: SPRING_EQUIVALENT and I_h on config B's MODEL I bounce and pitch; Tables 6.2
    and 6.4: the wheeled vehicles' rates), so its coverage is in sample; Tables 4.4, 4.9 and 5.3
    were fitted to nothing (MODEL III's ARM_CG estimate is the arms' c.g., calibrated against
    nothing)."""
    sets = [{"table": table, "vehicle": f"m113a1-{config}", "model": model,
             "targets": FREQUENCY_TARGETS[(model, config)], "names": MODE_NAMES,
             "calibrated": True}
            for model, table in (("I", "Table 3.5"), ("III", "Table 5.3")) for config in "ABCD"]
    sets += [{"table": "Table 4.4", "vehicle": "m113a1-B", "model": "II", "wheel": wheel,
              "targets": targets, "names": MODE_NAMES} for wheel, targets in TABLE_4_4.items()]
    sets += [{"table": "Table 4.9", "vehicle": "m113a1-B", "model": "II", "track": track,
              "targets": targets, "names": MODE_NAMES} for track, targets in TABLE_4_9.items()]
    sets += [{"table": table, "vehicle": name, "targets": sorted(WHEELED_TARGETS[name]),
              "names": [f"mode {k}" for k in range(1, len(WHEELED_TARGETS[name]) + 1)],
              "sort": True, "calibrated": True}
             for name, table in (("sfav", "Table 6.2"), ("m923", "Table 6.4"))]
    return sets


def band_conditions() -> list[dict]:
    """The conditions `validate --bands` bands: the disclosed 6" run (its field values the
    targets) and every prediction condition, MODEL III; a synthetic course as its sample 0
    (the band is over the estimates; the seeds' spread is the predictions table's)."""
    conditions = [{"vehicle": "m113a1-B", "course": "half-round-6in", "speed_kmh": 14.3,
                   "t_end": 2.5, "label": 'm113a1-B 6" at 14.3 km/h (calibration)',
                   "targets": dict(FIELD_6IN), "family": 'the 6" run (field, Table 5.4)',
                   "calibrated": True}]
    for config, course, speed, window in PREDICTIONS:
        conditions.append({"vehicle": f"m113a1-{config}", "course": course, "speed_kmh": speed,
                           "t_end": run_window(speed, window),
                           "label": f"m113a1-{config} {course} at {speed:g} km/h"})
    return conditions


def model_ii_comparison(progress=None):
    """Config B's MODEL II on the disclosed run (6" at 14.3 km/h, 2.5 s), every wheel model with
    track 2 and every track model with the adaptive spring, beside the field: seat peak, seat
    rms, pitch rms and the run's wall time (each variant compiled once, cached)."""
    from .components import WHEEL_MODELS
    from .components.track import TRACK_MODELS
    rows = []
    for wheel, track in ([(w, None) for w in WHEEL_MODELS]
                         + [(None, t) for t in TRACK_MODELS if t != "none"]):
        _tell(progress, f"MODEL II over the 6\", {wheel or 'adaptive-spring'} wheels, track "
                        f"{track or '2'}")
        case = pipeline.prepare("m113a1-B", "half-round-6in", model="II", wheel=wheel,
                                track=track, speed_kmh=14.3)
        result, _, _, metrics = pipeline.run(case, 2.5)
        rows.append({"wheel": case.vehicle.spec["wheel"], "track": case.vehicle.spec["track"],
                     "varied": "wheel" if wheel else "track", "wall_s": result.wall_s,
                     **{key: metrics[key] for key in FIELD_6IN}})
    return rows


def markdown(rows, predictions, comparison=(), absorbed_power=DEFAULT_FORM):
    lines = ["# ridsim validate", "", "| quantity | target | thesis | ours | error % |",
             "|---|---|---|---|---|"]
    lines += [f"| {r['quantity']} | {r['target']:.4g} | "
              f"{'—' if r['thesis'] is None else format(r['thesis'], '.4g')} | {r['ours']:.4g} | "
              f"{r['error_pct']:+.1f} |" for r in rows]
    other = next(form for form in FORMS if form != absorbed_power)
    if predictions:
        lines += ["", "Predictions (no disclosed target; LETE48 and Belgian pave are synthetic):",
                  "", "| condition | seat peak g | seat rms g | pitch rms rad/s² | absorbed power W "
                  f"({absorbed_power}) | {other} W |",
                  "|---|---|---|---|---|---|"]
        def cell(p, key, form):
            if key not in p:
                return "—"
            text = format(p[key], form)
            if "spread" in p:                        # the range over the course's samples
                low, high = p["spread"][key]
                text += f" ({format(low, form)}-{format(high, form)})"
            return text
        lines += [f"| {p['condition']} | {cell(p, 'seat_peak_g', '.3f')} | "
                  f"{cell(p, 'seat_rms_g', '.3f')} | {cell(p, 'pitch_rms_rad_s2', '.3f')} | "
                  f"{cell(p, 'absorbed_power_w', '.2f')} | "
                  f"{cell(p, power_key(other), '.2f')} |" for p in predictions]
    if comparison:
        field = FIELD_6IN
        lines += ["", 'MODEL II by wheel model (track 2) and by track model (adaptive spring), '
                  'm113a1-B, 6" at 14.3 km/h, 2.5 s; error against the field in brackets:', "",
                  "| wheel | track | seat peak g | seat rms g | pitch rms rad/s² | wall s |",
                  "|---|---|---|---|---|---|"]
        lines.append(f"| field | | {field['seat_peak_g']:.3f} | {field['seat_rms_g']:.3f} | "
                     f"{field['pitch_rms_rad_s2']:.3f} | |")
        lines += ["| {wheel} | {track} | ".format(**r) + " | ".join(
            f"{r[k]:.3f} ({100 * (r[k] / field[k] - 1):+.0f} %)" for k in field)
            + f" | {r['wall_s']:.2f} |" for r in comparison]
    return "\n".join(lines) + "\n"


def run(archive="results/validate.h5", report="results/validate.md", predictions=True,
        progress=None, absorbed_power=DEFAULT_FORM):
    from pathlib import Path
    from .io import write_report, write_run
    rows, (case, result, metrics) = calibration_rows(progress)
    write_run(archive, "validate_B_half-round-6in_14.3kmh", result, case.vehicle.spec, metrics,
              attrs={"course": case.course.spec(), "speed_kmh": 14.3})
    predicted = prediction_rows(archive, progress, absorbed_power) if predictions else []
    comparison = model_ii_comparison(progress) if predictions else []
    text = markdown(rows, predicted, comparison, absorbed_power) + (
        f'\nAbsorbed power of the calibration run (6" at 14.3 km/h, 2.5 s): eq 1.7 '
        f"{metrics[power_key('lee-pradko')]:.3f} W, filter {metrics[power_key('filter')]:.3f} W"
        f" (docs/ride_metrics.md).\n")
    write_report(archive, "validation", {"rows": rows, "predictions": predicted,
                                         "model_ii_comparison": comparison}, text)
    Path(report).parent.mkdir(parents=True, exist_ok=True)
    with written(report) as scratch:
        scratch.write_text(text)
    return {"rows": rows, "predictions": predicted, "model_ii_comparison": comparison,
            "archive": str(archive), "report": str(report)}
