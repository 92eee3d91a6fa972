"""`vehicles`, `schema`, `params`, `courses`: what the library holds and what a file may say."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..components.terrain import PARAMETRIC_HELP
from ..components.track import TRACK_MODELS
from ..components.wheels import MODELS as WHEEL_MODELS
from .options import VEHICLE_HELP, json_option, to_json


def add(sub):
    sub.add_parser("vehicles", help="list bundled vehicles")
    schema = sub.add_parser("schema", help="the vehicle-file reference: every key, kind, "
                                           "range and meaning")
    json_option(schema)
    schema.add_argument("--json-schema", nargs="?", const="vehicle", default=None,
                        choices=["vehicle", "study", "measurements", "problem"],
                        metavar="vehicle|study|measurements|problem",
                        help="print the JSON Schema (draft 2020-12) of the vehicle file "
                             "(default), the study file, the measurements file (`ridsim "
                             "calibrate`) or the design problem file (`ridsim optimize`), "
                             "for an editor to validate TOML against")
    schema.add_argument("--measurements", action="store_true",
                        help="the measurements file's reference instead (`ridsim calibrate`; "
                             "docs/measurements_file.md)")
    schema.add_argument("--problem", action="store_true",
                        help="the design problem file's reference instead (`ridsim "
                             "optimize`; docs/problem_file.md)")
    params = sub.add_parser("params", help="the parameters a vehicle's model takes (--set "
                                           "NAME=VALUE, studies): value, unit, range, meaning")
    params.add_argument("vehicle", help=VEHICLE_HELP)
    params.add_argument("--model", default=None)
    params.add_argument("--wheel", default=None, choices=WHEEL_MODELS)
    params.add_argument("--track", default=None, choices=TRACK_MODELS)
    json_option(params)
    courses = sub.add_parser("courses", help="list the built-in courses: length, spacing, rms "
                                             "roughness, synthetic or measured")
    courses.add_argument("--plot", default=None, help="PNG of the synthetic courses' "
                                                      "displacement PSD against ISO 8608")
    json_option(courses)


def cmd_vehicles(args):
    from ..vehicles import vehicles
    for name, text in vehicles().items():
        print(f"{name:12s} {text}")


def cmd_schema(args):
    from ..vehicles.files import schema_markdown, schema_tables
    from ..calibrate import json_schema as measurements_schema, measurements_markdown
    if args.json_schema:
        from ..study import json_schema as study_schema
        from ..vehicles.files import json_schema as vehicle_schema
        from ..optimize import json_schema as problem_schema
        print(to_json({"vehicle": vehicle_schema, "study": study_schema,
                       "measurements": measurements_schema,
                       "problem": problem_schema}[args.json_schema]()))
        return
    if args.measurements:
        print(measurements_markdown())
        return
    if args.problem:
        from ..optimize import problem_markdown
        print(problem_markdown())
        return
    if not args.json:
        print(schema_markdown())
        return

    def entry(kind, constraint, required, doc):
        if kind in ("table", "tables", "custom"):        # a sub-table: its kind by name
            kind, constraint = constraint.name, None
        return {"kind": kind, "required": required, "doc": doc,
                "allowed": list(constraint) if isinstance(constraint, tuple) else constraint}

    # a table's own sections ([hull] in the top level) have their own entry, not a row
    print(to_json({title: {key: entry(*value) for key, value in schema.keys.items()
                           if value[0] != "table" or value[1].name}
                   for title, schema in schema_tables()}))


def cmd_params(args):
    from ..components import course
    from ..vehicles import vehicle
    chosen = vehicle(args.vehicle, course("flat"), model=args.model, wheel=args.wheel,
                     track=args.track)
    set_up = ({target for target, _, _ in chosen.targets}
              | {reference for reference, *_ in chosen.references})
    rows = [{"name": p.name, "value": p.default, "unit": p.unit, "lower": p.lower,
             "upper": p.upper, "doc": p.doc, "set_up_at_static": p.name in set_up}
            for p in chosen.model.parameters]
    if args.json:
        print(to_json({"vehicle": args.vehicle, "model": chosen.spec["model"],
                          "parameters": rows}))
        return
    print(f"{args.vehicle} MODEL {chosen.spec['model']}: {len(rows)} parameters (--set "
          "NAME=VALUE, SI units; * = found by the static set-up, a --set value is its start)")
    for r in rows:
        mark = "*" if r["set_up_at_static"] else " "
        print(f"{mark} {r['name']:24s} {r['value']:<12.6g} {r['unit']:10s} "
              f"[{r['lower']:g}, {r['upper']:g}]  {r['doc']}")


def cmd_courses(args):
    from ..components.terrain import COURSES, course, nrmm_roughness, rms_roughness
    rows = []
    for name in COURSES:
        profile = course(name)
        steps = np.diff(profile.x)
        spacing = float(np.median(steps))
        # Table 3.1's rms roughness is that of a random or periodic course (evenly spaced
        # points); an obstacle's (the half-rounds': R sqrt(2/3) over the base) is not listed
        even = bool(np.allclose(steps, spacing))
        rows.append({"name": name, "length_m": profile.length, "points": int(profile.x.size),
                     "spacing_m": spacing if even else None,
                     "rms_roughness_m": rms_roughness(profile.y) if even else None,
                     "rms_nrmm_m": nrmm_roughness(profile) if even else None,
                     "synthetic": profile.synthetic, "description": profile.description})
    report = {"courses": rows, "parametric": PARAMETRIC_HELP}
    if args.plot:
        from ..plot import course_spectra
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        report["figure"] = str(course_spectra(args.plot))
    if args.json:
        print(to_json(report))
        return
    print(f"{'course':16s} {'length m':>9s} {'spacing m':>10s} {'rms m':>7s} {'NRMM m':>7s}"
          "  origin")
    number = lambda value, form: "-" if value is None else format(value, form)
    for r in rows:
        origin = "SYNTHETIC" if r["synthetic"] else "as published"
        print(f"{r['name']:16s} {r['length_m']:9.2f} {number(r['spacing_m'], '10.4f'):>10s} "
              f"{number(r['rms_roughness_m'], '7.4f'):>7s} {number(r['rms_nrmm_m'], '7.4f'):>7s}"
              f"  {origin}: {r['description']}")
    print(f"rms: about the mean (Table 3.1); NRMM: wavelengths over 3 m removed first. "
          f"Parametric: {PARAMETRIC_HELP}.")
    if args.plot:
        print(f"figure: {report['figure']}")
