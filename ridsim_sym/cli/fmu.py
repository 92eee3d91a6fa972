"""`fmu`: the vehicle on a course as an FMI 2.0 Functional Mock-up Unit (docs/fmu.md)."""
from __future__ import annotations

from ..errors import InputError
from ..fmi import DEFAULT_OPT_LEVEL, OPT_LEVELS
from .options import course_options, overrides, to_json, vehicle_options

DEFAULT_COURSE = "half-round-6in"


def add(sub):
    fmu = sub.add_parser("fmu", help="the vehicle on a course as an FMI 2.0 FMU (Model "
                                     "Exchange; --cs: Co-Simulation too), for FMPy, Simulink, "
                                     "Dymola, OpenModelica")
    vehicle_options(fmu)
    course_options(fmu, None, 14.3, seed_help="the sample of a synthetic random course "
                                               "(default 0)")
    fmu.add_argument("--out", dest="fmu", required=True, metavar="FILE.fmu",
                     help=f"the FMU to write (default course {DEFAULT_COURSE}; the speed, "
                          "--speed, is its input's start value)")
    fmu.add_argument("--cs", action="store_true",
                     help="Co-Simulation too: fmi2DoStep integrates with its own adaptive "
                          "Dormand-Prince 5(4)")
    fmu.add_argument("--terrain-input", action="store_true",
                     help="no course: the ground's elevation and slope under each contact are "
                          "inputs (an external terrain, a shaker rig); each contact's abscissa "
                          "is an output, <name>_x")
    fmu.add_argument("--opt-level", type=int, choices=OPT_LEVELS, default=DEFAULT_OPT_LEVEL,
                     help="the C compiler's optimisation of the FMU's binary: 2 (default) runs "
                          "about 20 %% faster, 1 builds in under half the time")
    fmu.add_argument("--force", action="store_true", help="replace an existing FILE.fmu")


def cmd_fmu(args):
    from .. import pipeline
    from ..fmi import check_target, export_fmu
    check_target(args.fmu, args.force)                  # before the build
    if args.terrain_input and args.course is not None:
        raise InputError("--terrain-input: the ground is the inputs, not a course: give "
                         "--course or --terrain-input")
    course = "flat" if args.terrain_input else args.course or DEFAULT_COURSE
    case = pipeline.prepare(args.vehicle, course, args.model, args.wheel, args.track,
                            args.speed, overrides(args.set), seed=args.seed)
    written = export_fmu(case, args.fmu, cs=args.cs, force=args.force,
                         terrain_input=args.terrain_input, opt_level=args.opt_level)
    if args.json:
        print(to_json(written))
        return
    inputs = len(written["inputs"])
    print(f"{written['fmu']}: FMI 2.0 {' and '.join(written['kinds'])}, {written['states']} "
          f"states, {written['outputs']} outputs, {written['parameters']} parameters, {inputs} "
          f"input{'s' if inputs > 1 else ''} (the speed's start {written['speed_m_s'] * 3.6:g} "
          f"km/h), course {written['course']}")
