"""`fmu`: the vehicle on a course as an FMI 2.0 Functional Mock-up Unit (docs/fmu.md)."""
from __future__ import annotations

from .options import course_options, overrides, to_json, vehicle_options


def add(sub):
    fmu = sub.add_parser("fmu", help="the vehicle on a course as an FMI 2.0 FMU (Model "
                                     "Exchange; --cs: Co-Simulation too), for FMPy, Simulink, "
                                     "Dymola, OpenModelica")
    vehicle_options(fmu)
    course_options(fmu, "half-round-6in", 14.3, seed_help="the sample of a synthetic random "
                                                         "course (default 0)")
    fmu.add_argument("--out", dest="fmu", required=True, metavar="FILE.fmu",
                     help="the FMU to write (the speed, --speed, is its input's start value)")
    fmu.add_argument("--cs", action="store_true",
                     help="Co-Simulation too: fmi2DoStep integrates with its own adaptive "
                          "Dormand-Prince 5(4)")
    fmu.add_argument("--force", action="store_true", help="replace an existing FILE.fmu")


def cmd_fmu(args):
    from .. import pipeline
    from ..fmi import export_fmu, check_target
    check_target(args.fmu, args.force)                  # before the build
    case = pipeline.prepare(args.vehicle, args.course, args.model, args.wheel, args.track,
                            args.speed, overrides(args.set), seed=args.seed)
    written = export_fmu(case, args.fmu, cs=args.cs, force=args.force)
    if args.json:
        print(to_json(written))
        return
    print(f"{written['fmu']}: FMI 2.0 {' and '.join(written['kinds'])}, {written['states']} "
          f"states, {written['outputs']} outputs, {written['parameters']} parameters, input "
          f"speed (start {written['speed_m_s'] * 3.6:g} km/h), course {written['course']}")
