"""`sensitivities`: derivatives of a run's ride metrics with respect to parameters."""
from __future__ import annotations

import math

from ..errors import InputError
from .options import course_options, overrides, to_json, vehicle_options


def add(sub):
    sens = sub.add_parser("sensitivities", help="derivatives of a run's ride metrics with "
                                                 "respect to parameters")
    vehicle_options(sens)
    sens.add_argument("--param", action="append", required=True,
                      help="parameter to differentiate by (repeat for more)")
    course_options(sens, "half-round-6in", 14.3)
    sens.add_argument("--t-end", type=float, default=2.5, help="seconds simulated")
    sens.add_argument("--method", default="fd", choices=["fd", "ad"],
                      help="central finite differences (default) or AD through IDAS")


def cmd_sensitivities(args):
    from .. import pipeline
    from ..sensitivities import metric_sensitivities
    if not (math.isfinite(args.t_end) and args.t_end > 0):
        raise InputError(f"--t-end must be a positive number of seconds, got {args.t_end}")
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, overrides(args.set))
    for name in args.param:
        case.model.parameters[name]                       # a typo: one line, exit 2
    gradients, metrics = metric_sensitivities(case, args.param, args.t_end, args.method)
    if args.json:
        print(to_json({"vehicle": args.vehicle, "course": case.course.name,
                          "speed_kmh": args.speed, "method": args.method, "metrics": metrics,
                          "gradients": gradients}))
        return
    print(f"{args.vehicle} over {case.course.name} at {args.speed:g} km/h "
          f"({args.method}): d metric / d parameter")
    print(f"{'metric':20s}{'value':>12s}" + "".join(f"{name:>16s}" for name in args.param))
    for metric, row in gradients.items():
        print(f"{metric:20s}{metrics[metric]:12.4g}"
              + "".join(f"{row[name]:16.4g}" for name in args.param))
