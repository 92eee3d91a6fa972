"""Vehicle files: TOML, read with the standard library's tomllib, checked against a schema.

A file describes one vehicle: hull, seat, stations (each a suspension template with its
parameters), contact, track, the thesis MODEL variants it offers, and the estimates it relies
on. `extends = "other.toml"` starts from another file (tables merge key by key, arrays are
replaced; `extends = "m113a1-B"`, a name without .toml, from a bundled vehicle), so a configuration that differs in a few values is a few lines. Every number is SI.

Validation happens at load time: an unknown key, a missing value, a value of the wrong type, sign
or range, overlapping stations, a station outside the hull, or geometry a wheel cannot take
gives one InputError naming the file, the key and the reason.
"""
from __future__ import annotations

import copy
import math
from pathlib import Path

from ..components.active import CONTROL
from ..components.suspensions import SUSPENSIONS
from ..components.unit_law import LAW
from ..components.wheels import DAMPING_LAWS
from ..core.parameters import unknown_name_message
from ..errors import InputError
from ..inputs import read_toml
from ..schema import (ANY, LENGTH, NEG, NONNEG, NUM, POS, RADIUS, Checker, Custom, Schema,
                      json_schema as json_schema_of, markdown_rows, nested)

# The vehicle file's own tables; a station's keys come from its suspension type
# (components.suspensions) and a unit law's from components.unit_law: the vocabulary is ridsim_sym.schema.
# Physical ranges (SI) of the numbers: what a half-vehicle model of a road or off-road vehicle can
# have. A value outside is a slip (millimetres for metres, grams for kilograms, a stray exponent),
# not a design; the model would run and give nonsense (a seat 500 km from the hull, 10^6 g) or
# take hours (a damper of 1e300).
RANGES = {
    "mass": (1.0, 1e6), "pitch_inertia": (1.0, 1e8), "cg_height": (0.05, 10.0),
    "front": (0.05, 30.0), "rear": (-30.0, -0.05), "top": (0.01, 10.0), "bottom": (-10.0, -0.01),
    "a": LENGTH, "b": LENGTH, "free_length": (0.01, 5.0), "radius": RADIUS,
    "weight": (0.1, 1e5), "stiffness": (1e3, 1e10), "pretension": (1.0, 1e7),
    "face_depth": (0.0, 0.5), "wheel_mass": (0.1, 1e5), "contact_stiffness": (1e2, 1e10),
    "contact_damping": (0.0, 1e8),
    # km/h: a searched speed range starts at 3 km/h (nrmm) and the hull's speed parameter ends
    # at 180 km/h; a top speed below 5 leaves no range to search
    "max_speed_kmh": (5.0, 180.0),
}


def _ranged(keys: dict, **schema) -> Schema:
    """A Schema of the file's own keys with their ranges from RANGES."""
    return Schema(keys, {k: RANGES[k] for k in keys if k in RANGES}, **schema)


STATION_COMMON_KEYS = {
    "wheel_mass": (NUM, POS, True, "wheel (or arm + wheel) mass, kg; a beam's: both wheels"),
    "radius": (NUM, POS, False, "wheel radius (default: [contact] radius), m"),
    "contact_stiffness": (NUM, POS, False, "wheel contact constant in the unit of the file's "
                          "[contact] model: N/m (point, tread-band), N/m per segment (fixed-, "
                          "adaptive-footprint), N/m/rad (ideal-, adaptive-spring); another "
                          "--wheel takes its equivalent (the same static deflection under the "
                          "wheel's static load); default: Table 4.3"),
    "contact_damping": (NUM, NONNEG, False, "wheel contact damping, N s/m (N s/m per segment "
                        "for the footprints), converted with contact_stiffness for another "
                        "--wheel; default: Table 4.3"),
    "source": ("str", None, False, "data source"),
}


def station_common() -> Schema:
    """The keys every station has, `type` naming a registered suspension type."""
    return _ranged({"type": ("str", tuple(SUSPENSIONS), True, "suspension template")}
                   | STATION_COMMON_KEYS)


def station_schema(kind) -> Schema:
    """The whole table of a station of this type."""
    return station_common() | SUSPENSIONS[kind].schema


def _scales(check, where, value):
    if not isinstance(value, dict) or not value:
        check.fail(where, "must be a table of parameter pattern = factor")
    for pattern, factor in value.items():
        check.number(f"{where}.{pattern}", factor, POS, (1e-3, 1e3))


def _factor_range(check, where, band):
    """An estimate's range: [low, high] factors on its value, 0 < low <= 1 <= high <= 100 and
    low < high (one end may be the value itself: a reading that bounds the range)."""
    if (not isinstance(band, list) or len(band) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                       and math.isfinite(x) for x in band)
            or not (0 < band[0] <= 1 <= band[1] <= 100 and band[0] < band[1])):
        check.fail(where, f"must be [low, high] factors on the value with 0 < low <= 1 <= "
                          f"high <= 100 and low < high, got {band!r}")


def _wheel_numbers(check, where, value):
    if (not isinstance(value, list) or not value
            or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in value)
            or sorted(set(value)) != value):
        check.fail(where, f"must be road wheel numbers (1 = front) in increasing order, got "
                          f"{value!r}")


def _fitted_ranges(check, where, value):
    if not isinstance(value, dict):
        check.fail(where, "must be a table of estimate = [low, high]")
    for name, band in value.items():
        _factor_range(check, f"{where}.{name}", band)


CALIBRATION = Schema({
    "scales": ("custom", Custom(_scales, "table of pattern = factor", "scales",
                                {"type": "object", "additionalProperties": {
                                    "type": "number", "exclusiveMinimum": 0}}), True,
               "parameter name or glob = factor on its value, applied when the vehicle is "
               "built (a pattern applies to the MODELs that have its parameters)"),
    "ranges": ("custom", Custom(_fitted_ranges, "table of estimate = [low, high]", "ranges",
                                {"type": "object", "additionalProperties": {
                                    "type": "array", "items": {"type": "number"},
                                    "minItems": 2, "maxItems": 2}}), False,
               "estimate name = its fitted 5-95 % range as factors on the calibrated value: "
               "what the bands sample instead of the estimate's own range"),
    "fitted": ("any", None, False, "estimate name = [value, standard error] in its unit"),
    "vehicle": ("str", None, False, "the vehicle the runs were measured on (a measurements "
                                    "file's `vehicle` names it, or this overlay)"),
    "source": ("str", None, True, "the command that wrote it"),
    "measurements": ("str", None, False, "the measurements file fitted to"),
    "measurements_sha256": ("str", None, False, "its digest"),
    "written_utc": ("str", None, False, "when"),
    "models": ("any", None, False, "the MODELs the measured runs were simulated with"),
    "unidentified": ("any", None, False, "estimates the runs did not identify (left as they "
                                         "were)"),
    "chi2": (NUM, ANY, False, "the fit's sum of squared weighted log residuals"),
    "metrics_fitted": (NUM, ANY, False, "how many measured metrics it fitted"),
}, title="[calibration]", name="calibration")


def _design_table(check, where, value, factors):
    if not isinstance(value, dict):
        check.fail(where, "must be a table of parameter pattern = "
                          + ("factor" if factors else "value"))
    for pattern, number in value.items():
        check.number(f"{where}.{pattern}", number, POS if factors else ANY,
                     (1e-3, 1e3) if factors else None)


def _design_check(check, where, table):
    if not table.get("scales") and not table.get("values"):
        check.fail(where, "sets nothing: give scales or values")


DESIGN = Schema({
    "scales": ("custom", Custom(lambda c, w, v: _design_table(c, w, v, True),
                                "table of pattern = factor", "scales",
                                {"type": "object", "additionalProperties": {
                                    "type": "number", "exclusiveMinimum": 0}}), False,
               "parameter name or glob = factor on its value (after any calibration's), "
               "applied when the vehicle is built"),
    "values": ("custom", Custom(lambda c, w, v: _design_table(c, w, v, False),
                                "table of pattern = value", "values",
                                {"type": "object", "additionalProperties": {"type": "number"}}),
               False, "parameter name or glob = its value, SI"),
    "source": ("str", None, True, "the command that wrote it"),
    "problem": ("str", None, False, "the design problem file"),
    "problem_sha256": ("str", None, False, "its digest"),
    "written_utc": ("str", None, False, "when"),
    "objective": ("str", None, False, "the objective optimised"),
    "objective_value": (NUM, ANY, False, "its value at the design"),
    "baseline_value": ("any", None, False, "its value at the baseline design"),
}, check=_design_check, title="[design]", name="design")


SECTIONS = _ranged({
    "extends": ("str", None, False, "file this one starts from"),
    "units": ("any", None, False, "shared station definitions [units.NAME] (any station keys, "
                                  "and `unit` to start from another): a station with "
                                  "`unit = \"NAME\"` starts from it, its own keys merged over"),
    "name": ("str", None, True, "vehicle name"),
    "description": ("str", None, True, "one line"),
    "hull": ("table", _ranged({
        "mass": (NUM, POS, True, "hull mass, half vehicle, kg"),
        "pitch_inertia": (NUM, POS, True, "about the c.g., half vehicle, kg m^2"),
        "cg_height": (NUM, POS, True, "static c.g. height above flat ground, m"),
        "front": (NUM, POS, True, "front end a_F, m"), "rear": (NUM, NEG, True, "rear end, m"),
        "top": (NUM, POS, True, "top b_T, m"), "bottom": (NUM, NEG, True, "bottom b_B, m"),
    }), True, ""),
    "seat": ("table", _ranged({
        "type": ("str", ("none", "rigid", "suspended"), True, "seat option (Appendix II)"),
        "a": (NUM, ANY, False, "m"), "b": (NUM, ANY, False, "m"),
        "mass": (NUM, POS, False, "driver + seat, kg (suspended)"),
        "free_length": (NUM, POS, False, "unit's free length above (a, b), m (suspended)"),
        "law": ("table", LAW, False, "seat unit (suspended)"),
    }), True, ""),
    "contact": ("table", _ranged({
        "model": ("str", ("point", "tread-band", "fixed-footprint", "adaptive-footprint",
                          "ideal-spring", "adaptive-spring"), True, "default wheel model"),
        "radius": (NUM, POS, True, "road wheel radius, m"),
        "damping_law": ("str", DAMPING_LAWS, False, "the rate the radial springs' damping "
                        "(ideal-spring, adaptive-spring) acts on: patch-deflection (the "
                        "default), the exact rate of the chord patch's deflection, or "
                        "terrain-midpoint, eq 2.29's terrain-imposed rate at the patch's "
                        "mid-point (components/wheels.py)"),
    }), True, ""),
    "track": ("table", _ranged({
        "model": ("str", ("none", "1", "2", "3", "4"), True, "default track model"),
        "sprocket": ("point", None, True, "[a, b, radius], m"),
        "idler": ("point", None, True, "[a, b, radius], m"),
        "weight": (NUM, POS, False, "N/m"), "stiffness": (NUM, POS, False, "K_tr, N/m"),
        "pretension": (NUM, POS, False, "T0, N"),
        "face_depth": (NUM, NONNEG, False, "how far the track's ground face lies outside the "
                       "radius the belt wraps the sprocket and idler at (their contact circle "
                       "is radius + face_depth), m; default 0"),
        "rests_on_wheels": ("bool", None, False, "the upper strand rides over the road wheels "
                            "that rise into it (track models 1-3; model 4 has no belt; the "
                            "thesis's strand hangs through them, its Fig 4.5 measured it "
                            "resting on wheels 3 and 4); default false"),
        "strand_supports": ("custom", Custom(_wheel_numbers, "[road wheel, ...]",
                                             "strand_supports",
                                             {"type": "array", "items": {"type": "integer",
                                                                         "minimum": 1}}),
                            False, "road wheels (1 = front) the slack upper strand lies on at "
                            "rest (track models 2 and 3: its free spans' tension law and the "
                            "weight the wheels carry; model 1's belt has no sag, model 4 no "
                            "belt, and they take none; Fig 4.5 measured wheels 3 and 4); "
                            "default none"),
    }), False, ""),
    "models": ("any", None, True, "MODEL variants: name -> {stations, contact, track}"),
    "default_model": ("str", None, True, "the MODEL used when none is asked for"),
    "max_speed_kmh": (NUM, POS, False, "top speed, km/h: where limiting-speed searches end "
                                       "(`limits`, `nrmm`; default 180)"),
    "estimates": ("any", None, False, "named estimates with their sources"),
    "calibration": ("table", CALIBRATION, False, "what `ridsim calibrate` fitted (an overlay "
                                                  "file's): scales on parameters, the fitted "
                                                  "ranges, the provenance"),
    "design": ("table", DESIGN, False, "what `ridsim optimize` chose (an overlay file's): "
                                       "scales or values on parameters, the provenance"),
})


MODEL_VARIANT = Schema({
    "stations": ("any", None, True, "array of station tables [[models.NAME.stations]], front "
                                    "to rear, or the name of another MODEL of the file whose "
                                    "stations these are (a variant that differs in its "
                                    "contact, track or damping law only)"),
    "contact": ("str", SECTIONS.keys["contact"][1].keys["model"][1], False,
                "wheel model of this MODEL"),
    "track": ("str", ("none", "1", "2", "3", "4"), False, "track model of this MODEL"),
    "damping_law": ("str", DAMPING_LAWS, False, "the radial springs' damping law of this MODEL "
                    "([contact] damping_law)"),
    "description": ("str", None, False, "one line"),
    "control": ("table", CONTROL, False, "state feedback on this MODEL's active actuators "
                                         "(components/active.py)"),
})
ESTIMATE = Schema({
    "name": ("str", None, True, "the estimate's name"), "value": (NUM, ANY, True, "its value"),
    "unit": ("str", None, True, "its unit"), "source": ("str", None, True, "where it comes from"),
    "calibrated_against": ("str", None, True, "the target it was fitted to, or 'nothing'"),
    "parameters": ("str", None, False, "the model parameters it sets (a name or a glob, e.g. "
                                       "shock?_damper_scale): what `validate --bands` varies"),
    "range": ("any", None, False, "[low, high]: its plausible range as factors on the value "
                                  "(low <= 1 <= high, low < high), sampled by `validate --bands`"),
    "range_reason": ("str", None, False, "why the range is as wide as it is (or why the "
                                         "estimate is not sampled)"),
})


def schema_tables() -> list[tuple[str, Schema]]:
    """(table path, its schema) for every table a vehicle file can hold, in reading order."""
    own = [(k, v) for k, v in SECTIONS.keys.items()]
    tables = [("(top level)", Schema({k: v for k, v in own if v[0] != "table"}, SECTIONS.ranges))]
    tables += [(f"[{k}]", v[1]) for k, v in own if v[0] == "table"]
    tables += [("[models.NAME]", MODEL_VARIANT),
               ("[[models.NAME.stations]] (every type)", station_common())]
    tables += [(f"[[models.NAME.stations]] type = \"{kind}\"", cls.schema)
               for kind, cls in SUSPENSIONS.items()]
    tables += [(schema.title, schema) for schema in nested(cls.schema for cls in
                                                           SUSPENSIONS.values())]
    return tables + [("[[estimates]]", ESTIMATE)]


def schema_markdown() -> str:
    """The vehicle-file reference (docs/vehicle_file.md is this text; a test keeps it so)."""
    lines = ["# Vehicle files: the reference", "",
             "Generated by `ridsim schema` from `ridsim_sym/vehicles/files.py` (do "
             "not edit: a test compares). A vehicle file is TOML describing a **half vehicle** "
             "(one side: masses and inertias per side, the seat on the hull, stations front to "
             "rear); every number is SI. `extends = \"other.toml\"` starts from another file "
             "(tables merge key by key, arrays are replaced; `extends = \"m113a1-B\"`, a "
             "name without .toml, from a bundled vehicle), and a station with `unit = "
             "\"NAME\"` from the shared definition [units.NAME] (the same merge). Numbers also have a physical "
             "range: a value outside it is refused as a slip.", "",
             "An editor can check and complete a vehicle file as it is typed: `ridsim schema "
             "--json-schema > vehicle.schema.json` writes this reference as a JSON Schema "
             "(draft 2020-12; `--json-schema study` the study file's). Editors that read TOML "
             "through Taplo (VS Code's Even Better TOML, Zed, Helix, Neovim) take it from a "
             "first line `#:schema ./vehicle.schema.json` in the file, or from a `[[rule]]` "
             "with `schema.path` in `.taplo.toml`. The schema says what a file alone can "
             "say; what needs the vehicle (a station inside the hull, a road arm reaching the "
             "ground) is checked when the file loads.", ""]
    for title, schema in schema_tables():
        lines += [f"## {title}", "", *markdown_rows(schema), ""]
    return "\n".join(lines)


def load(path) -> dict:
    """Read, merge (`extends`), resolve the stations' units and validate a vehicle file;
    returns the checked spec dict (its stations written out: no `units` left)."""
    path = Path(path)
    data = _resolve_units(path, _read(path, set()))
    _check(path, data)
    data["file"] = str(path)
    return data


MAX_EXTENDS = 16      # files in one `extends` chain
BUNDLED = Path(__file__).parent / "data"      # `extends = "m113a1-B"`: a bundled vehicle


def _read(path: Path, seen: set) -> dict:
    if path in seen:
        raise InputError(f"{path}: extends itself (circular 'extends')")
    if len(seen) >= MAX_EXTENDS:
        raise InputError(f"{path}: more than {MAX_EXTENDS} files in one 'extends' chain")
    data = read_toml(path, "vehicle file")
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise InputError(f"{path}: extends: must be a file name")
    bundled = BUNDLED / f"{base}.toml"
    if not base.endswith(".toml") and "/" not in base and bundled.exists():
        return _merge(_read(bundled, seen | {path}), data)      # a bundled vehicle by name
    return _merge(_read((path.parent / base).resolve(), seen | {path}), data)


def _resolve_units(path, data: dict) -> dict:
    """Every station with `unit = "NAME"` becomes [units.NAME] (itself resolved: a unit may
    start from another) with the station's own keys merged over it, key by key."""
    units = data.pop("units", {})
    if not isinstance(units, dict) or not all(isinstance(u, dict) for u in units.values()):
        raise InputError(f"{path}: units: must be tables [units.NAME] of station keys")

    def resolved(table, where, chain=()):
        name = table.get("unit")
        if name is None:
            return table
        if not isinstance(name, str) or name not in units:
            raise InputError(f"{path}: {where}.unit: "
                             + unknown_name_message("unit", str(name), units))
        if name in chain:
            raise InputError(f"{path}: units.{name}: starts from itself "
                             f"({' -> '.join([*chain, name])})")
        base = resolved(units[name], f"units.{name}", (*chain, name))
        return _merge(base, {k: v for k, v in table.items() if k != "unit"})

    models = data.get("models", {})
    for model, variant in (models.items() if isinstance(models, dict) else ()):  # else: _check
        other = variant.get("stations") if isinstance(variant, dict) else None
        if isinstance(other, str):           # another MODEL's stations, the same hardware
            own = models.get(other)
            if not isinstance(own, dict) or not isinstance(own.get("stations"), list):
                raise InputError(f"{path}: models.{model}.stations: {other!r} is not a MODEL "
                                 "of this file with stations of its own")
            variant["stations"] = copy.deepcopy(own["stations"])
    for model, variant in (models.items() if isinstance(models, dict) else ()):
        stations = variant.get("stations") if isinstance(variant, dict) else None
        if isinstance(stations, list):
            variant["stations"] = [resolved(station, f"models.{model}.stations[{i}]")
                                   if isinstance(station, dict) else station
                                   for i, station in enumerate(stations, start=1)]
    return data


def _merge(base: dict, override: dict) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = _merge(base[key], value)
        else:
            merged[key] = value
    return merged


# A hull's radius of gyration in pitch, sqrt(I / m), against its length: a uniform beam has
# 0.29 of it, the M113A1 0.27, the bundled wheeled vehicles 0.25-0.31. Outside 0.1-0.6 the mass
# and the inertia do not describe one hull (a mass typed in tonnes, an inertia in t m^2).
GYRATION_RANGE = (0.1, 0.6)


def _check_hull_inertia(check, hull):
    length = hull["front"] - hull["rear"]
    if length <= 0:
        return                                  # the outline's own check names it
    ratio = (hull["pitch_inertia"] / hull["mass"]) ** 0.5 / length
    if not GYRATION_RANGE[0] <= ratio <= GYRATION_RANGE[1]:
        likely = ("the mass in tonnes (or the inertia in kg m^2 of a heavier hull)?"
                  if ratio > GYRATION_RANGE[1] else "the inertia in t m^2 (or the mass in g)?")
        check.fail("hull", f"a {hull['mass']:g} kg hull with {hull['pitch_inertia']:g} kg m^2 "
                           f"of pitch inertia has a radius of gyration of "
                           f"{ratio * length:.3g} m, {ratio:.2f} of its {length:.2f} m length "
                           f"(a hull: {GYRATION_RANGE[0]:g}-{GYRATION_RANGE[1]:g}): {likely}")


def _check(path, data):
    check = Checker(path)
    check.table("", data, SECTIONS)
    hull = data["hull"]
    _check_hull_inertia(check, hull)
    seat = data["seat"]
    needs = {"none": (), "rigid": ("a", "b"), "suspended": ("a", "b", "mass", "free_length", "law")}
    for key in needs[seat["type"]]:
        if key not in seat:
            check.fail(f"seat.{key}", f"missing (a {seat['type']} seat needs it)")
    models = data["models"]
    if not isinstance(models, dict) or not models:
        check.fail("models", "must be a table of MODEL variants, e.g. [models.I]")
    if data["default_model"] not in models:
        check.fail("default_model", unknown_name_message("model", data["default_model"], models))
    for name, variant in models.items():
        where = f"models.{name}"
        check.table(where, variant, MODEL_VARIANT)
        stations = variant["stations"]
        if not isinstance(stations, list) or not stations:
            check.fail(f"{where}.stations", "must be a non-empty array of tables")
        positions = []
        for i, station in enumerate(stations, start=1):
            key = f"{where}.stations[{i}]"
            if not isinstance(station, dict):
                check.fail(key, "must be a table")
            kind = station.get("type")
            if not isinstance(kind, str) or kind not in SUSPENSIONS:
                check.value(f"{key}.type", kind, "str", tuple(SUSPENSIONS))
            check.table(key, station, station_schema(kind))
            wheels = SUSPENSIONS[kind].wheel_xs(station)
            for x in wheels:
                if not hull["rear"] < x < hull["front"]:
                    check.fail(key, f"wheel at a = {x:g} m lies outside the hull "
                                    f"({hull['rear']:g} .. {hull['front']:g} m)")
            positions += wheels
            SUSPENSIONS[kind].check_spec(check, key, station, hull,
                                         station.get("radius", data["contact"]["radius"]))
        order = sorted(positions, reverse=True)
        if positions != order:
            check.fail(f"{where}.stations", "stations (and a beam's wheels) must be listed "
                                            "front to rear")
        radius = data["contact"]["radius"]
        for (i, a1), a2 in zip(enumerate(positions, start=1), positions[1:]):
            if a1 - a2 < 2 * radius:
                check.fail(f"{where}.stations", f"wheel {i + 1} overlaps wheel {i}: "
                           f"{a1 - a2:.3f} m apart, less than a wheel diameter")
        if variant.get("track", "none") != "none" and "track" not in data:
            check.fail(f"{where}.track", "a track model needs a [track] section")
    estimates = data.get("estimates", [])
    if not isinstance(estimates, list):
        check.fail("estimates", "must be an array of tables [[estimates]]")
    for i, estimate in enumerate(estimates, start=1):
        check.table(f"estimates[{i}]", estimate, ESTIMATE)
        band = estimate.get("range")
        if band is not None:
            _factor_range(check, f"estimates[{i}].range", band)
            if "parameters" not in estimate or "range_reason" not in estimate:
                check.fail(f"estimates[{i}].range", "needs the parameters it varies and its "
                                                    "range_reason")


def json_schema() -> dict:
    """The vehicle file as a JSON Schema (draft 2020-12): what `ridsim schema --json-schema`
    prints, for an editor that validates and completes TOML against one (docs/vehicle_file.md).
    A file that `extends` another, and a station that starts from a shared `unit`, say only
    what differs: nothing in them is required."""
    stations = [{"if": {"required": ["type"], "properties": {"type": {"const": kind}}},
                 "then": {"anyOf": [json_schema_of(station_schema(kind)),
                                    _with_unit(json_schema_of(station_schema(kind), True))]}}
                for kind in SUSPENSIONS]
    every_key = station_common()
    for cls in SUSPENSIONS.values():
        every_key = every_key | cls.schema
    station = {"type": "object", "allOf": stations,
               "properties": {"type": {"enum": list(SUSPENSIONS)}},
               "anyOf": [{"required": ["type"]},
                         _with_unit(json_schema_of(every_key, True), required=True)]}
    variant = json_schema_of(MODEL_VARIANT)
    variant["properties"]["stations"] = {"anyOf": [
        {"type": "array", "minItems": 1, "items": station},
        {"type": "string", "description": "another MODEL whose stations these are"}]}
    partial_variant = json_schema_of(MODEL_VARIANT, True)
    partial_variant["properties"]["stations"] = variant["properties"]["stations"]

    def top(partial):
        out = json_schema_of(SECTIONS, partial)
        out["properties"]["models"] = {"type": "object", "minProperties": 0 if partial else 1,
                                       "additionalProperties": partial_variant if partial
                                       else variant}
        out["properties"]["estimates"] = {"type": "array", "items": json_schema_of(ESTIMATE)}
        out["properties"]["units"] = {"type": "object", "additionalProperties": _with_unit(
            json_schema_of(every_key, True))}
        return out

    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://ridsim-sym.invalid/vehicle-file.schema.json",
            "title": "ridsim_sym vehicle file (half vehicle, SI units)",
            "description": "Generated by `ridsim schema --json-schema` from "
                           "ridsim_sym/vehicles/files.py and the suspension types' schemas.",
            "if": {"required": ["extends"]}, "then": top(True), "else": top(False)}


def _with_unit(schema: dict, required=False) -> dict:
    """`schema` also taking `unit = "NAME"` (a shared station definition it starts from)."""
    out = dict(schema, properties={**schema["properties"], "unit": {"type": "string"}})
    return dict(out, required=["unit"]) if required else out
