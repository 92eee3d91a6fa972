"""Vehicle files: TOML, read with the standard library's tomllib, checked against a schema.

A file describes one vehicle: hull, seat, stations (each a suspension template with its
parameters), contact, track, the thesis MODEL variants it offers, and the estimates it relies
on. `extends = "other.toml"` starts from another file (tables merge key by key, arrays are
replaced), so a configuration that differs in a few values is a few lines. Every number is SI.

Validation happens at load time: an unknown key, a missing value, a value of the wrong type, sign
or range, overlapping stations, a station outside the hull, or geometry a wheel cannot take
gives one InputError naming the file, the key and the reason.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..core.parameters import unknown_name_message
from ..errors import InputError
from ..inputs import read_toml

# key -> (kind, constraint, required, doc). kind: "num", "str", "section" (a table of its own
# schema), "law", "shock", "point" ([a, b, radius]), "curve", "any" (checked separately).
# Constraint for numbers: "+" > 0, "0+" >= 0, "-" < 0, "any"; for strings: the choices.
NUM, POS, NONNEG, ANY = "num", "+", "0+", "any"

# Physical ranges (SI) of the numbers, by key, checked after the sign: what a half-vehicle model
# of a road or off-road vehicle can have. A value outside is a slip (millimetres for metres,
# grams for kilograms, a stray exponent), not a design; the model would run and give nonsense
# (a seat 500 km from the hull, 10^6 g) or take hours (a damper of 1e300).
LENGTH = (-30.0, 30.0)          # m: a point of the vehicle from the hull's c.g.
RANGES = {
    "mass": (1.0, 1e6), "pitch_inertia": (1.0, 1e8), "cg_height": (0.05, 10.0),
    "front": (0.05, 30.0), "rear": (-30.0, -0.05), "top": (0.01, 10.0), "bottom": (-10.0, -0.01),
    "a": LENGTH, "b": LENGTH, "a_t": LENGTH, "b_t": LENGTH, "a_s": LENGTH, "b_s": LENGTH,
    "wheel_mass": (0.1, 1e5), "radius": (0.05, 5.0), "contact_stiffness": (1e2, 1e10),
    "contact_damping": (0.0, 1e8), "arm_length": (0.02, 5.0), "arm_inertia": (0.0, 1e5),
    "cg_distance": (0.0, 5.0), "beam_inertia": (1e-3, 1e6), "l_front": (0.05, 10.0),
    "l_rear": (-10.0, -0.05), "S_a": (0.01, 5.0), "xi_deg": (-360.0, 360.0),
    "k": (0.0, 1e10), "c": (0.0, 1e8), "friction": (0.0, 1e7), "friction_vs": (1e-6, 1e3),
    "upper_limit": (-10.0, 10.0), "lower_limit": (-10.0, 10.0), "upper_rate": (0.0, 1e11),
    "lower_rate": (0.0, 1e11), "free_length": (0.01, 5.0), "rate_ratio": (0.01, 100.0),
    "jounce_stroke": (1e-3, 2.0), "rebound_limit": (-2.0, 2.0), "stop_rate": (0.0, 1e11),
    "weight": (0.1, 1e5), "stiffness": (1e3, 1e10), "pretension": (1.0, 1e7),
    "face_depth": (0.0, 0.5),
    # km/h: a searched speed range starts at 3 km/h (nrmm) and the hull's speed parameter ends
    # at 180 km/h; a top speed below 5 leaves no range to search
    "max_speed_kmh": (5.0, 180.0),
}
CURVE_X, CURVE_Y = 1e4, 1e9      # |x| (m, rad, m/s) and |y| (N, N m) of a force table

LAW = {      # a suspension unit's law (components.stations.UnitLaw)
    "k": (NUM, NONNEG, False, "linear rate, N/m or N m/rad"),
    "c": (NUM, NONNEG, False, "linear damping, N s/m or N m s/rad"),
    "spring": ("curve", None, False, "spring force table {x = [...], y = [...], source = ...}"),
    "damper": ("curve", None, False, "damper force table over the rate"),
    "friction": (NUM, NONNEG, False, "Coulomb friction level"),
    "friction_vs": (NUM, POS, False, "friction smoothing rate"),
    "upper_limit": (NUM, ANY, False, "jounce stop clearance (from the zero-force position)"),
    "upper_from_static": ("bool", None, False, "count upper_limit from the static position"),
    "lower_limit": (NUM, ANY, False, "rebound stop clearance"),
    "upper_rate": (NUM, NONNEG, False, "jounce stop rate"),
    "lower_rate": (NUM, NONNEG, False, "rebound stop rate"),
    "source": ("str", None, False, "where the numbers come from"),
}
SHOCK = {
    "a_s": (NUM, ANY, True, "hull point, forward of the c.g., m"),
    "b_s": (NUM, ANY, True, "hull point, above the c.g., m"),
    "S_a": (NUM, POS, True, "arm overhang length, m"),
    "xi_deg": (NUM, ANY, True, "overhang angle beyond the arm, deg"),
    "law": ("law", None, True, "shock absorber law"),
}
HYDROGAS_LAW = {   # components.hydrogas.HydrogasLaw; its static point is sized by the solver
    "damper": ("curve", None, False, "force-velocity table over the unit's compression rate"),
    "rate_ratio": (NUM, POS, False, "static rate / rate of the replaced torsion bar"),
    "n": (NUM, POS, False, "polytropic exponent, 1.0 (isothermal) to 1.4"),
    "jounce_stroke": (NUM, POS, False, "compression from static to the jounce stop, m"),
    "rebound_limit": (NUM, ANY, False, "compression where the rebound stop engages, m"),
    "stop_rate": (NUM, NONNEG, False, "stop rate, N/m"),
    "source": ("str", None, False, "where the numbers come from"),
}
HYDROGAS = SHOCK | {"law": ("hydrogas_law", None, True, "hydrogas unit law")}
OUTBOARD = {
    "a": (NUM, ANY, True, "hull point, m"), "b": (NUM, ANY, True, "hull point, m"),
    "law": ("law", None, True, "damper law"),
}
STATION_COMMON = {
    "type": ("str", ("unsprung", "vertical", "perpendicular", "trailing-arm", "walking-beam",
                     "bogie"), True, "suspension template"),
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
BEAM = {
    "a": (NUM, ANY, True, "pivot, m"),
    "beam_inertia": (NUM, POS, True, "beam inertia about the pivot, kg m^2"),
    "l_front": (NUM, POS, True, "front wheel along the beam, m"),
    "l_rear": (NUM, "-", True, "rear wheel along the beam, m"),
    "beam_law": ("law", None, False, "torque on the beam's rotation relative to the hull (rad)"),
    "shocks": ("outboard", None, False, "dampers from the hull to the beam / wheels"),
}
STATIONS = {
    "unsprung": {"a": (NUM, ANY, True, "wheel centre, m"), "b": (NUM, ANY, True, "m")},
    "vertical": {"a": (NUM, ANY, True, "station, m"), "b": (NUM, ANY, True, "attachment, m"),
                 "law": ("law", None, True, "suspension unit")},
    "perpendicular": {"a": (NUM, ANY, True, "station, m"),
                      "law": ("law", None, True, "suspension unit")},
    "trailing-arm": {"a_t": (NUM, ANY, True, "torsion bar centre, m"),
                     "b_t": (NUM, ANY, True, "torsion bar centre, m"),
                     "arm_length": (NUM, POS, True, "road arm R_a, m"),
                     "arm_inertia": (NUM, NONNEG, True, "arm + wheel inertia, kg m^2"),
                     "cg_distance": (NUM, POS, False, "arm + wheel c.g. from the torsion bar "
                                                      "(default: the wheel centre), m"),
                     "torsion": ("law", None, True, "torsion bar law (rad)"),
                     "shock": ("shock", None, False, "inclined shock absorber"),
                     "hydrogas": ("hydrogas", None, False, "inclined hydrogas unit in place of "
                                  "the torsion bar and shock absorber (sec 5.5)")},
    "walking-beam": BEAM | {"law": ("law", None, True, "pivot unit (perpendicular to hull)")},
    "bogie": BEAM | {"b": (NUM, ANY, True, "pivot on the hull, m"),
                     "law": ("law", None, True, "each wheel's unit (perpendicular to beam)")},
}
SECTIONS = {
    "extends": ("str", None, False, "file this one starts from"),
    "units": ("any", None, False, "shared station definitions [units.NAME] (any station keys, "
                                  "and `unit` to start from another): a station with "
                                  "`unit = \"NAME\"` starts from it, its own keys merged over"),
    "name": ("str", None, True, "vehicle name"),
    "description": ("str", None, True, "one line"),
    "hull": ("section", {
        "mass": (NUM, POS, True, "hull mass, half vehicle, kg"),
        "pitch_inertia": (NUM, POS, True, "about the c.g., half vehicle, kg m^2"),
        "cg_height": (NUM, POS, True, "static c.g. height above flat ground, m"),
        "front": (NUM, POS, True, "front end a_F, m"), "rear": (NUM, "-", True, "rear end, m"),
        "top": (NUM, POS, True, "top b_T, m"), "bottom": (NUM, "-", True, "bottom b_B, m"),
    }, True, ""),
    "seat": ("section", {
        "type": ("str", ("none", "rigid", "suspended"), True, "seat option (Appendix II)"),
        "a": (NUM, ANY, False, "m"), "b": (NUM, ANY, False, "m"),
        "mass": (NUM, POS, False, "driver + seat, kg (suspended)"),
        "free_length": (NUM, POS, False, "unit's free length above (a, b), m (suspended)"),
        "law": ("law", None, False, "seat unit (suspended)"),
    }, True, ""),
    "contact": ("section", {
        "model": ("str", ("point", "tread-band", "fixed-footprint", "adaptive-footprint",
                          "ideal-spring", "adaptive-spring"), True, "default wheel model"),
        "radius": (NUM, POS, True, "road wheel radius, m"),
    }, True, ""),
    "track": ("section", {
        "model": ("str", ("none", "1", "2", "3", "4"), True, "default track model"),
        "sprocket": ("point", None, True, "[a, b, radius], m"),
        "idler": ("point", None, True, "[a, b, radius], m"),
        "weight": (NUM, POS, False, "N/m"), "stiffness": (NUM, POS, False, "K_tr, N/m"),
        "pretension": (NUM, POS, False, "T0, N"),
        "face_depth": (NUM, NONNEG, False, "how far the track's ground face lies outside the "
                       "radius the belt wraps the sprocket and idler at (their contact circle "
                       "is radius + face_depth), m; default 0"),
    }, False, ""),
    "models": ("any", None, True, "MODEL variants: name -> {stations, contact, track}"),
    "default_model": ("str", None, True, "the MODEL used when none is asked for"),
    "max_speed_kmh": (NUM, POS, False, "top speed, km/h: where limiting-speed searches end "
                                       "(`limits`, `nrmm`; default 180)"),
    "estimates": ("any", None, False, "named estimates with their sources"),
}


MODEL_VARIANT = {
    "stations": ("any", None, True, "array of station tables [[models.NAME.stations]], front "
                                    "to rear"),
    "contact": ("str", SECTIONS["contact"][1]["model"][1], False, "wheel model of this MODEL"),
    "track": ("str", ("none", "1", "2", "3", "4"), False, "track model of this MODEL"),
    "description": ("str", None, False, "one line"),
}
ESTIMATE = {
    "name": ("str", None, True, "the estimate's name"), "value": (NUM, ANY, True, "its value"),
    "unit": ("str", None, True, "its unit"), "source": ("str", None, True, "where it comes from"),
    "calibrated_against": ("str", None, True, "the target it was fitted to, or 'nothing'"),
    "parameters": ("str", None, False, "the model parameters it sets (a name or a glob, e.g. "
                                       "shock?_damper_scale): what `validate --bands` varies"),
    "range": ("any", None, False, "[low, high]: its plausible range as factors on the value "
                                  "(low < 1 < high), sampled by `validate --bands`"),
    "range_reason": ("str", None, False, "why the range is as wide as it is (or why the "
                                         "estimate is not sampled)"),
}


def schema_tables() -> list[tuple[str, dict]]:
    """(table path, its schema) for every table a vehicle file can hold, in reading order."""
    tables = [("(top level)", {k: v for k, v in SECTIONS.items() if v[0] != "section"})]
    tables += [(f"[{k}]", v[1]) for k, v in SECTIONS.items() if v[0] == "section"]
    tables += [("[models.NAME]", MODEL_VARIANT),
               ("[[models.NAME.stations]] (every type)", STATION_COMMON)]
    tables += [(f"[[models.NAME.stations]] type = \"{kind}\"", keys)
               for kind, keys in STATIONS.items()]
    tables += [("law tables (law, torsion, beam_law, a seat's law, a shock's law)", LAW),
               ("shock = {...} (trailing arm)", SHOCK), ("hydrogas = {...} (trailing arm)",
                                                           HYDROGAS),
               ("a hydrogas unit's law", HYDROGAS_LAW), ("shocks = [{...}] (beams)", OUTBOARD),
               ("[[estimates]]", ESTIMATE)]
    return tables


def schema_markdown() -> str:
    """The vehicle-file reference (docs/vehicle_file.md is this text; a test keeps it so)."""
    constraint_text = {POS: "> 0", NONNEG: ">= 0", "-": "< 0", ANY: "any"}
    lines = ["# Vehicle files: the reference", "",
             "Generated by `ridsim schema` from `ridsim_sym/vehicles/files.py` (do "
             "not edit: a test compares). A vehicle file is TOML describing a **half vehicle** "
             "(one side: masses and inertias per side, the seat on the hull, stations front to "
             "rear); every number is SI. `extends = \"other.toml\"` starts from another file "
             "(tables merge key by key, arrays are replaced), and a station with `unit = "
             "\"NAME\"` from the shared definition [units.NAME] (the same merge). Numbers also have a physical "
             "range: a value outside it is refused as a slip.", ""]
    for title, keys in schema_tables():
        lines += [f"## {title}", "", "| key | kind | required | allowed | meaning |",
                  "|---|---|---|---|---|"]
        for key, (kind, constraint, required, doc) in keys.items():
            if kind == NUM:
                low, high = RANGES.get(key, (None, None))
                allowed = constraint_text.get(constraint, str(constraint))
                if low is not None:
                    allowed += f", {low:g} .. {high:g}"
                kind_text = "number"
            elif kind == "str" and constraint:
                kind_text, allowed = "string", " / ".join(f"`{c}`" for c in constraint)
            else:
                kind_text = {"str": "string", "bool": "true/false", "section": "table",
                             "law": "law table", "curve": "table {x, y, source}",
                             "point": "[a, b, radius]", "shock": "table",
                             "hydrogas": "table", "hydrogas_law": "table",
                             "outboard": "array of tables", "any": "see below"}.get(kind, kind)
                allowed = ""
            lines.append(f"| `{key}` | {kind_text} | {'yes' if required else ''} | {allowed} "
                         f"| {doc} |")
        lines.append("")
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

    for model, variant in data.get("models", {}).items():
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


class _Checker:
    def __init__(self, path):
        self.path = path

    def fail(self, key, reason):
        raise InputError(f"{self.path}: {key}: {reason}")

    def table(self, key, value, schema):
        if not isinstance(value, dict):
            self.fail(key, "must be a table")
        for name in value:
            if name not in schema:
                self.fail(f"{key}.{name}" if key else name, unknown_name_message("key", name, schema))
        for name, (kind, constraint, required, _doc) in schema.items():
            where = f"{key}.{name}" if key else name
            if name not in value:
                if required:
                    self.fail(where, "missing")
                continue
            self.value(where, value[name], kind, constraint)

    def value(self, where, v, kind, constraint):
        if kind == NUM:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(where, f"must be a finite number, got {v!r}")
            if constraint == POS and v <= 0:
                self.fail(where, f"must be positive, got {v!r}")
            if constraint == NONNEG and v < 0:
                self.fail(where, f"must not be negative, got {v!r}")
            if constraint == "-" and v >= 0:
                self.fail(where, f"must be negative (behind/below the c.g.), got {v!r}")
            low, high = RANGES.get(where.rsplit(".", 1)[-1], (-math.inf, math.inf))
            if not low <= v <= high:
                unit = "km/h" if where.endswith("_kmh") else "SI units"
                self.fail(where, f"{v!r} is outside the physical range {low:g} .. {high:g} "
                                 f"({unit})")
        elif kind == "bool":
            if not isinstance(v, bool):
                self.fail(where, f"must be true or false, got {v!r}")
        elif kind == "str":
            if not isinstance(v, str):
                self.fail(where, f"must be a string, got {v!r}")
            if constraint and v not in constraint:
                self.fail(where, f"{v!r} is not one of {', '.join(constraint)}")
        elif kind == "section":
            self.table(where, v, constraint)
        elif kind == "law":
            self.table(where, v, LAW)
            if v.get("upper_from_static") and "upper_limit" not in v:
                self.fail(f"{where}.upper_from_static", "needs upper_limit (the clearance it "
                                                        "counts from the static position)")
            for curve in ("spring", "damper"):
                if curve in v:
                    self.curve(f"{where}.{curve}", v[curve])
        elif kind == "shock":
            self.table(where, v, SHOCK)
        elif kind == "hydrogas":
            self.table(where, v, HYDROGAS)
            law = v["law"]
            if not 1.0 <= law.get("n", 1.0) <= 1.4:
                self.fail(f"{where}.law.n", f"must lie in 1.0 .. 1.4 (isothermal .. adiabatic), "
                                            f"got {law['n']!r}")
        elif kind == "hydrogas_law":
            self.table(where, v, HYDROGAS_LAW)
            if "damper" in v:
                self.curve(f"{where}.damper", v["damper"])
        elif kind == "outboard":
            if not isinstance(v, list):
                self.fail(where, "must be an array of tables [{a, b, law}]")
            for n, unit in enumerate(v, start=1):
                self.table(f"{where}[{n}]", unit, OUTBOARD)
        elif kind == "point":
            if (not isinstance(v, list) or len(v) != 3
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                               and math.isfinite(x) for x in v)):
                self.fail(where, f"must be [a, b, radius] in metres, got {v!r}")
            for name, x, (low, high) in zip(("a", "b", "radius"), v,
                                            (LENGTH, LENGTH, RANGES["radius"])):
                if not low <= x <= high:
                    self.fail(where, f"{name} = {x!r} is outside the physical range "
                                     f"{low:g} .. {high:g} m")
        elif kind == "curve":
            self.curve(where, v)

    def curve(self, where, v):
        from ..components.forces import validated_points
        if not isinstance(v, dict) or set(v) - {"x", "y", "source", "beyond"} or not {"x", "y"} <= set(v):
            self.fail(where, "must be a table {x = [...], y = [...], source = \"...\"}")
        if any(isinstance(item, bool) for key in ("x", "y") if isinstance(v[key], list)
               for item in v[key]):
            self.fail(where, "x and y must be numbers (true/false found)")
        try:
            x, y = validated_points("", v["x"], v["y"])
        except (InputError, TypeError, ValueError) as error:
            self.fail(where, str(error).lstrip(": ") or "bad points")
        if abs(x).max() > CURVE_X or abs(y).max() > CURVE_Y:
            self.fail(where, f"values outside the physical range (|x| <= {CURVE_X:g}, "
                             f"|y| <= {CURVE_Y:g}, SI units)")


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
    check = _Checker(path)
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
            if not isinstance(kind, str) or kind not in STATIONS:
                check.value(f"{key}.type", kind, "str", STATION_COMMON["type"][1])
            check.table(key, station, STATION_COMMON | STATIONS[kind])
            a = station.get("a", station.get("a_t"))
            wheels = ([a + station["l_front"], a + station["l_rear"]] if "l_front" in station
                      else [a])
            for x in wheels:
                if not hull["rear"] < x < hull["front"]:
                    check.fail(key, f"wheel at a = {x:g} m lies outside the hull "
                                    f"({hull['rear']:g} .. {hull['front']:g} m)")
            positions += wheels
            if kind == "trailing-arm":
                if "shock" in station and "hydrogas" in station:
                    check.fail(key, "has both a shock and a hydrogas unit: the hydrogas unit "
                                    "replaces the shock absorber (sec 5.5)")
                _check_arm(check, key, station, hull, station.get("radius", data["contact"]["radius"]))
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
            if (not isinstance(band, list) or len(band) != 2
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                               and math.isfinite(x) for x in band)
                    or not 0 < band[0] < 1 < band[1] <= 100):
                check.fail(f"estimates[{i}].range", f"must be [low, high] factors on the value "
                                                    f"with 0 < low < 1 < high <= 100, got {band!r}")
            if "parameters" not in estimate or "range_reason" not in estimate:
                check.fail(f"estimates[{i}].range", "needs the parameters it varies and its "
                                                    "range_reason")


def _check_arm(check, key, station, hull, radius):
    """The road arm must reach the ground: the torsion bar centre, at the static c.g. height
    plus b_t, lies within R_a of the height the wheel centre takes on flat ground."""
    pivot_height = hull["cg_height"] + station["b_t"]
    if abs(pivot_height - radius) >= station["arm_length"]:
        check.fail(key, f"the road arm (R_a = {station['arm_length']:g} m) cannot put a wheel of "
                        f"radius {radius:g} m on the ground from a torsion bar "
                        f"{pivot_height:.3f} m high")
