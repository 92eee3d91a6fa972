"""The vocabulary input files are checked in: a table's keys with their kind, constraint, physical
range and meaning, and the checker that applies it.

It sits just above `core` (for its did-you-mean) and below `components`, so that the components that own a part of a vehicle file declare
that part themselves (a suspension type its station table, a unit law its law table) and the
vehicle-file loader only composes them.

An entry is (kind, constraint, required, doc). Kinds: NUM (constraint POS "> 0", NONNEG ">= 0",
NEG "< 0" or ANY), "str" (constraint: the choices, or None), "bool", "point" ([a, b, radius]),
"table" (constraint: the sub-table's Schema), "tables" (an array of them), "custom" (constraint:
a Custom, for values with their own rules, e.g. a force table), "any" (checked elsewhere).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from .core.parameters import unknown_name_message
from .errors import InputError

NUM, POS, NONNEG, NEG, ANY = "num", "+", "0+", "-", "any"
LENGTH = (-30.0, 30.0)          # m: a point of the vehicle from the hull's c.g.
RADIUS = (0.05, 5.0)            # m: a wheel's radius


@dataclass
class Schema:
    """A table's keys, their physical ranges (SI: a value outside is a slip such as millimetres
    for metres, not a design), an extra check over the whole table, and the title and kind label
    the generated reference gives it."""

    keys: dict
    ranges: dict = field(default_factory=dict)
    check: Callable | None = None        # check(checker, where, table) after the keys pass
    title: str = ""                      # its own section in the reference, when it has one
    label: str = "table"
    name: str = ""                       # a sub-table's kind in `ridsim schema --json`

    def __or__(self, other: "Schema") -> "Schema":
        """The keys and ranges of both (the other's win); both checks; self's title."""
        checks = [c for c in (self.check, other.check) if c is not None]
        return Schema(self.keys | other.keys, self.ranges | other.ranges,
                      (lambda checker, where, v: [c(checker, where, v) for c in checks])
                      if checks else None, self.title, self.label, self.name)


@dataclass
class Custom:
    """A value with its own rules: check(checker, where, value); `label` for the reference."""

    check: Callable
    label: str
    name: str
    json: dict | None = None            # its JSON Schema, where one can say it


class Checker:
    """Applies schemas to one file's data; the first fault is one InputError naming the file,
    the key and the reason."""

    def __init__(self, path):
        self.path = path

    def fail(self, key, reason):
        raise InputError(f"{self.path}: {key}: {reason}")

    def table(self, key, value, schema: Schema):
        if not isinstance(value, dict):
            self.fail(key, "must be a table")
        for name in value:
            if name not in schema.keys:
                self.fail(f"{key}.{name}" if key else name,
                          unknown_name_message("key", name, schema.keys))
        for name, (kind, constraint, required, _doc) in schema.keys.items():
            where = f"{key}.{name}" if key else name
            if name not in value:
                if required:
                    self.fail(where, "missing")
                continue
            self.value(where, value[name], kind, constraint, schema.ranges.get(name))
        if schema.check is not None:
            schema.check(self, key, value)

    def value(self, where, v, kind, constraint, physical=None):
        if kind == NUM:
            self.number(where, v, constraint, physical)
        elif kind == "bool":
            if not isinstance(v, bool):
                self.fail(where, f"must be true or false, got {v!r}")
        elif kind == "str":
            if not isinstance(v, str):
                self.fail(where, f"must be a string, got {v!r}")
            if constraint and v not in constraint:
                self.fail(where, f"{v!r} is not one of {', '.join(constraint)}")
        elif kind == "table":
            self.table(where, v, constraint)
        elif kind == "tables":
            if not isinstance(v, list):
                self.fail(where, f"must be an array of tables [{{{', '.join(constraint.keys)}}}]")
            for n, item in enumerate(v, start=1):
                self.table(f"{where}[{n}]", item, constraint)
        elif kind == "point":
            if (not isinstance(v, list) or len(v) != 3
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                               and math.isfinite(x) for x in v)):
                self.fail(where, f"must be [a, b, radius] in metres, got {v!r}")
            for name, x, (low, high) in zip(("a", "b", "radius"), v, (LENGTH, LENGTH, RADIUS)):
                if not low <= x <= high:
                    self.fail(where, f"{name} = {x!r} is outside the physical range "
                                     f"{low:g} .. {high:g} m")
        elif kind == "custom":
            constraint.check(self, where, v)

    def number(self, where, v, constraint=ANY, physical=None):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(where, f"must be a finite number, got {v!r}")
        if constraint == POS and v <= 0:
            self.fail(where, f"must be positive, got {v!r}")
        if constraint == NONNEG and v < 0:
            self.fail(where, f"must not be negative, got {v!r}")
        if constraint == NEG and v >= 0:
            self.fail(where, f"must be negative (behind/below the c.g.), got {v!r}")
        low, high = physical or (-math.inf, math.inf)
        if not low <= v <= high:
            unit = "km/h" if where.endswith("_kmh") else "SI units"
            self.fail(where, f"{v!r} is outside the physical range {low:g} .. {high:g} ({unit})")


def nested(schemas) -> list[Schema]:
    """The titled sub-table schemas the given schemas hold, depth first, each once."""
    found: list[Schema] = []

    def walk(schema):
        for kind, constraint, _required, _doc in schema.keys.values():
            if kind in ("table", "tables") and all(constraint is not s for s in found):
                if constraint.title:
                    found.append(constraint)
                walk(constraint)

    for schema in schemas:
        walk(schema)
    return found


def markdown_rows(schema: Schema) -> list[str]:
    """The reference's table of one schema: key, kind, required, allowed values, meaning."""
    constraint_text = {POS: "> 0", NONNEG: ">= 0", NEG: "< 0", ANY: "any"}
    lines = ["| key | kind | required | allowed | meaning |", "|---|---|---|---|---|"]
    for key, (kind, constraint, required, doc) in schema.keys.items():
        allowed = ""
        if kind == NUM:
            kind_text, allowed = "number", constraint_text.get(constraint, str(constraint))
            if key in schema.ranges:
                low, high = schema.ranges[key]
                allowed += f", {low:g} .. {high:g}"
        elif kind == "str" and constraint:
            kind_text, allowed = "string", " / ".join(f"`{c}`" for c in constraint)
        elif kind in ("table", "custom"):
            kind_text = constraint.label
        else:
            kind_text = {"str": "string", "bool": "true/false", "point": "[a, b, radius]",
                         "tables": "array of tables", "any": "see below"}[kind]
        lines.append(f"| `{key}` | {kind_text} | {'yes' if required else ''} | {allowed} "
                     f"| {doc} |")
    return lines


def json_schema(schema: Schema, partial=False) -> dict:
    """The JSON Schema (draft 2020-12) of a table: its keys with their types, signs, physical
    ranges and choices, no other keys; `partial`: none required (a table that `extends`
    another file or starts from a shared unit says only what differs)."""
    properties = {}
    for key, (kind, constraint, _required, doc) in schema.keys.items():
        entry = _json_entry(kind, constraint, partial, schema.ranges.get(key))
        properties[key] = {**entry, "description": doc} if doc else entry
    out = {"type": "object", "properties": properties, "additionalProperties": False}
    required = [k for k, (_, _, req, _) in schema.keys.items() if req]
    if required and not partial:
        out["required"] = required
    return out


def _json_entry(kind, constraint, partial, physical) -> dict:
    if kind == NUM:
        entry = {"type": "number"}
        if constraint == POS:
            entry["exclusiveMinimum"] = 0
        elif constraint == NONNEG:
            entry["minimum"] = 0
        elif constraint == NEG:
            entry["exclusiveMaximum"] = 0
        if physical:
            entry["minimum"] = max(physical[0], entry.get("minimum", physical[0]))
            entry["maximum"] = physical[1]
        return entry
    if kind == "str":
        return {"type": "string", **({"enum": list(constraint)} if constraint else {})}
    if kind == "bool":
        return {"type": "boolean"}
    if kind == "point":
        return {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
    if kind == "table":
        return json_schema(constraint, partial)
    if kind == "tables":
        return {"type": "array", "items": json_schema(constraint, partial)}
    if kind == "custom":
        return dict(constraint.json) if getattr(constraint, "json", None) else {}
    return {}


DRAFT = "https://json-schema.org/draft/2020-12/schema"


def file_json_schema(title: str, schema: Schema) -> dict:
    """An input file's JSON Schema (draft 2020-12): its top-level schema under `title`."""
    return {"$schema": DRAFT, "title": title, **json_schema(schema)}


def file_reference(heading: str, intro: str, example: str, schemas, between=()) -> str:
    """An input file's generated reference: the heading, the introduction, an example file,
    any `between` lines, then each schema's table under its title."""
    lines = [heading, "", intro, "", "```toml", example.strip(), "```", "", *between]
    for schema in schemas:
        lines += [f"## {schema.title}", "", *markdown_rows(schema), ""]
    return "\n".join(lines)
