"""FMI 2.0 export: a vehicle on a course as a Functional Mock-up Unit (docs/fmu.md).

The FMU is the library's own model, not a re-derivation: the explicit ODE, its state Jacobian
and the named outputs that `simulate` integrates are generated as C by CasADi (core/compile.py
`generated_sources`, the same code as the model's cached library) and compiled with a thin FMI
2.0 wrapper (fmi2.c), the terrain kernels the code calls and the terrain table, which the FMU
fills from its resources/terrain.txt (the course's pieces, Profile.pieces). The installed
CasADi's own FMU export (DaeBuilder.export_fmu, 3.8) writes FMI 3.0 only, is marked
experimental and takes a DaeBuilder model, which has no place for the C kernels the contact
models call; hence the wrapper.

Variables: the states (coordinates q, rates `<q>_d`, the distance travelled), their
derivatives, the speed (an input, m/s), every named output, and every parameter but the speed
(tunable, with unit, start and range); the start values are the static equilibrium on flat
ground, with the set-up parameters it finds (pipeline.equilibrium). Co-Simulation (cs=True):
fmi2DoStep integrates with an adaptive Dormand-Prince 5(4) in the wrapper, relative tolerance
the parameter cs_rtol (the library's ride tolerance by default), steps at most cs_max_step (a
quarter of the course's shortest feature at the start speed, as simulate's bound).
"""
from __future__ import annotations

import hashlib
import sys
import tempfile
import time
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .. import __version__, pipeline
from ..components.hull import HULL_CONTACT_PARAMETERS
from ..core.compile import build_library, compiler, generated_sources
from ..errors import InputError
from ..io.files import written
from ..solvers.simulate import described

FMI2_C = Path(__file__).with_name("fmi2.c")
SPEED, DISTANCE = "speed", "distance"
CS_RTOL, CS_MAX_STEP = "cs_rtol", "cs_max_step"
FLAGS = ["-fvisibility=hidden", "-DCASADI_SYMBOL_EXPORT="]
# gcc's -O of the FMU's binary: 2 runs the M113A1's FMU about 20 % faster than 1, which builds
# it in under half the time (docs/fmu.md); an FMU is built once and run many times, so 2
OPT_LEVELS = (1, 2)
DEFAULT_OPT_LEVEL = 2


def platform_folder() -> tuple[str, str]:
    """The FMI 2.0 binaries folder and library suffix of this machine (64-bit Linux or macOS)."""
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    if sys.platform.startswith("linux"):
        return f"linux{bits}", ".so"
    if sys.platform == "darwin":
        return f"darwin{bits}", ".dylib"
    raise InputError(f"ridsim fmu builds binaries for Linux and macOS; this is {sys.platform} "
                     "(the FMU's sources/ can be compiled there by hand)")


def model_identifier(case) -> str:
    """A C identifier naming the FMU's library: the vehicle's name, MODEL and course."""
    spec = case.vehicle.spec
    text = f"ridsim_{spec['name']}_model{spec['model']}_{case.course.name}"
    return "".join(c if c.isalnum() else "_" for c in text)


def check_target(path, force=False):
    """InputError unless an FMU may be written at `path`: a name ending in .fmu, a place that
    can be written, and no file there unless `force` (an FMU is never replaced quietly)."""
    from ..io.archive import check_writable
    path = Path(path)
    check_writable(path, "--out")
    if path.suffix.lower() != ".fmu":
        raise InputError(f"--out {path}: an FMU's name ends in .fmu")
    if path.exists() and not force:
        raise InputError(f"--out {path} exists: give --force to replace it")


def export_fmu(case, path, cs=False, force=False, terrain_input=False,
               opt_level=DEFAULT_OPT_LEVEL) -> dict:
    """Write `case` (a pipeline.Case: vehicle, course, parameters, speed) as the FMU `path`
    (Model Exchange; with `cs` Co-Simulation too). With `terrain_input` the ground is no
    course but inputs, the elevation and slope under each contact (the linearisation's
    contacts, Model.inputs; fmi2.c's build_ground), each contact's abscissa an output
    `<name>_x`. `opt_level`: the C compiler's -O (OPT_LEVELS). Refuses to replace an existing
    file unless `force`. Returns what it wrote (the CLI's JSON)."""
    path = Path(path)
    check_target(path, force)
    if opt_level not in OPT_LEVELS:
        raise InputError(f"--opt-level takes {' or '.join(map(str, OPT_LEVELS))}, got "
                         f"{opt_level}")
    if compiler() is None:
        raise InputError("ridsim fmu compiles the model's C code: no working C compiler was "
                         "found (set CC, or unset RIDSIM_COMPILE=0)")
    folder, suffix = platform_folder()
    settled = pipeline.equilibrium(case)
    model = case.model
    names = model.parameters.names
    if "V" not in names or "X_cg0" not in names:
        raise InputError(f"{case.vehicle.name}: the FMU moves the hull by its speed V and start "
                         "X_cg0, which this model has not")
    speed = float(case.p[names.index("V")])
    equations = model.equations.with_input_positions() if terrain_input else model.equations
    terrain = [entry.name for entry in model.equations.model.inputs] if terrain_input else []
    if terrain_input and not terrain:
        raise InputError(f"{case.vehicle.name}: the model has no contacts to take the terrain "
                         "inputs")
    if terrain_input and np.ptp(case.course.y) > 0:
        raise InputError(f"--terrain-input: the ground is the inputs, not course "
                         f"{case.course.name}: give one or the other")
    sources = generated_sources([equations.ode_function(), equations.outputs_function(),
                                 equations.ode_jacobian()], "ridsim_fmu_model")
    if not any("ridsim_terrain_v1" in text for text in sources.values()):
        raise InputError("the model's code reads no run-time terrain (built on CasADi's "
                         "virtual machine?): the FMU needs the compiled kernels")
    from ..components.terrain import table_source
    identifier = model_identifier(case)
    variables = _variables(case, equations, terrain, settled.q, speed, cs)
    guid = "{" + str(uuid.UUID(hashlib.sha256(repr(variables).encode()).hexdigest()[:32])) + "}"
    sources.update({"terrain_table.c": table_source(), "fmi2.c": FMI2_C.read_text(),
                    "config.h": _config(case, equations, terrain, settled.q, speed, guid)})
    description = _model_description(case, identifier, guid, variables, cs, sorted(sources))
    table = _terrain_resource(case)
    with tempfile.TemporaryDirectory() as work:
        binary = Path(work) / f"{identifier}{suffix}"
        flags = [f"-O{opt_level}", *FLAGS,
                 *([] if sys.platform == "darwin" else ["-Wl,-Bsymbolic"])]
        try:
            build_library(binary, sources, flags)
        except RuntimeError as error:
            raise InputError(f"the FMU's C code did not compile: {error}") from None
        path.parent.mkdir(parents=True, exist_ok=True)
        with written(path) as scratch, zipfile.ZipFile(scratch, "w",
                                                       zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", description)
            archive.write(binary, f"binaries/{folder}/{identifier}{suffix}")
            if not terrain:
                archive.writestr("resources/terrain.txt", table)
            for name, text in sorted(sources.items()):
                archive.writestr(f"sources/{name}", text)
    return {"fmu": str(path), "fmi_version": "2.0", "model_identifier": identifier,
            "guid": guid, "kinds": ["ModelExchange"] + (["CoSimulation"] if cs else []),
            "states": 2 * model.n + 1, "outputs": len(equations.output_names),
            "parameters": len(names) - 1 + (2 if cs else 0),
            "inputs": [SPEED, *terrain, *(f"{name}_slope" for name in terrain)],
            "speed_m_s": speed, "course": case.course.name, "platform": folder}


def _variables(case, equations, terrain, q, speed, cs) -> list[dict]:
    """The FMU's variables in value-reference order (config.h's VR_* follow it)."""
    model = case.model
    info = described(model)
    info.update({o.name: (o.unit, o.doc) for o in equations.model.outputs.values()})
    rows = []
    coordinates = model.coordinate_names
    for name in coordinates:
        unit, doc = info.get(name, ("-", ""))
        rows.append(dict(name=name, kind="state", unit=unit, doc=doc,
                         start=float(q[coordinates.index(name)])))
    for name in coordinates:
        unit, doc = info.get(name, ("-", ""))
        rows.append(dict(name=f"{name}_d", kind="state", unit=_rate(unit), doc=f"rate of {name}",
                         start=0.0))
    rows.append(dict(name=DISTANCE, kind="state", unit="m", start=0.0,
                     doc="distance travelled (the hull's c.g. is at X_cg0 + distance)"))
    states = list(rows)
    for k, state in enumerate(states):
        rows.append(dict(name=f"der({state['name']})", kind="derivative",
                         unit=_rate(state["unit"]), doc=f"derivative of {state['name']}",
                         state=k))
    rows.append(dict(name=SPEED, kind="input", unit="m/s", start=speed,
                     doc="forward speed (the model's V)"))
    for name in terrain:
        rows.append(dict(name=name, kind="input", unit="m", start=0.0,
                         doc=f"the ground's elevation at {name}_x, the contact's abscissa "
                             "when it was set"))
    for name in terrain:
        rows.append(dict(name=f"{name}_slope", kind="input", unit="-", start=0.0,
                         doc=f"the ground's slope there: about the contact the ground is the "
                             f"plane of {name} and this, to halfway to the next contact"))
    for name in equations.output_names:
        unit, doc = info.get(name, ("-", ""))
        rows.append(dict(name=name, kind="output", unit=unit, doc=doc))
    p = case.p
    for index, parameter in enumerate(model.parameters):
        if parameter.name == "V":
            continue
        rows.append(dict(name=parameter.name, kind="parameter", unit=parameter.unit,
                         doc=parameter.doc, start=float(p[index]), lower=parameter.lower,
                         upper=parameter.upper, index=index))
    if cs:
        rows.append(dict(name=CS_RTOL, kind="parameter", unit="-", start=pipeline.RIDE_RTOL,
                         lower=1e-12, upper=1.0, index=None,
                         doc="Co-Simulation: the integrator's relative tolerance (absolute "
                             "cs_rtol / 100)"))
        max_step = pipeline.max_step(case) or 0.01
        rows.append(dict(name=CS_MAX_STEP, kind="parameter", unit="s", start=float(max_step),
                         lower=1e-9, upper=1e3, index=None,
                         doc="Co-Simulation: the integrator's longest step"))
    return rows


def _rate(unit: str) -> str:
    return "1/s" if unit in ("-", "") else f"{unit}/s"


def _c_list(kind, label, values) -> str:
    return f"static const {kind} {label}[{max(len(values), 1)}] = {{" + (
        ", ".join(values) if values else "0") + "};"


def _c_number(value: float) -> str:
    return repr(float(value)) if np.isfinite(value) else ("HUGE_VAL" if value > 0
                                                          else "-HUGE_VAL")


def _config(case, equations, terrain, q, speed, guid) -> str:
    model = case.model
    names = model.parameters.names
    n, n_p, n_y = model.n, len(names), len(equations.output_names)
    n_x = 2 * n + 1
    fmi_parameters = [k for k, name in enumerate(names) if name != "V"]
    x_start = [*map(float, q), *([0.0] * n), 0.0]
    vr_outputs = 2 * n_x + 1 + 2 * len(terrain)
    vr_parameters = vr_outputs + n_y
    return "\n".join([
        "/* written by ridsim_sym.fmi: this FMU's sizes, value references and start values */",
        f"#define GUID \"{guid}\"",
        f"#define N_Q {n}", f"#define N_P {n_p}", f"#define N_Y {n_y}",
        f"#define I_SPEED {names.index('V')}", f"#define I_XCG0 {names.index('X_cg0')}",
        "#define VR_STATES 0", f"#define VR_DERIVATIVES {n_x}", f"#define VR_SPEED {2 * n_x}",
        f"#define N_TERRAIN {len(terrain)}", f"#define VR_TERRAIN {2 * n_x + 1}",
        _c_list("int", "ANCHOR_OUTPUT",
                [str(equations.output_names.index(f"{name}_x")) for name in terrain]),
        f"#define VR_OUTPUTS {vr_outputs}", f"#define VR_PARAMETERS {vr_parameters}",
        f"#define VR_CS_RTOL {vr_parameters + len(fmi_parameters)}",
        f"#define VR_CS_MAX_STEP {vr_parameters + len(fmi_parameters) + 1}",
        f"#define SPEED_START {speed!r}",
        f"#define CS_RTOL_START {pipeline.RIDE_RTOL!r}",
        f"#define CS_MAX_STEP_START {float(pipeline.max_step(case) or 0.01)!r}",
        _c_list("double", "X_START", [repr(v) for v in x_start]),
        _c_list("double", "P_START", [repr(float(v)) for v in case.p]),
        _c_list("int", "PARAMETER_INDEX", [str(k) for k in fmi_parameters]),
        _c_list("char*", "PARAMETER_NAMES", [f"\"{names[k]}\"" for k in fmi_parameters]),
        _c_list("double", "PARAMETER_MIN", [_c_number(model.parameters[names[k]].lower)
                                            for k in fmi_parameters]),
        _c_list("double", "PARAMETER_MAX", [_c_number(model.parameters[names[k]].upper)
                                            for k in fmi_parameters]),
        _c_list("char*", "STATE_NAMES", [f"\"{name}\"" for name in model.coordinate_names]),
        _c_list("int", "FIRST_ORDER", ["1" if c.first_order else "0"
                                       for c in model.equations.model.coordinates]),
        *_set_up_tables(case),
        ""])


# the static solution's tolerances in C: the accelerations (m/s^2, rad/s^2) at rest, and the
# set-up's targets (pipeline.equilibrium's 1e-9 in the output's unit)
STATIC_TOL, SETUP_TOL = 1e-10, 1e-9


def _set_up_tables(case) -> list[str]:
    """config.h's description of pipeline.equilibrium for this vehicle: the parameters held at
    zero (the hull's terrain contacts), the targets and the references."""
    names = case.model.parameters.names
    outputs = case.model.output_names
    held = [names.index(n) for n in HULL_CONTACT_PARAMETERS if n in names]
    targets = case.vehicle.targets
    references = case.vehicle.references
    return [f"#define STATIC_TOL {STATIC_TOL!r}", f"#define SETUP_TOL {SETUP_TOL!r}",
            f"#define N_HELD {len(held)}", _c_list("int", "HELD", [str(k) for k in held]),
            f"#define N_TARGETS {len(targets)}",
            _c_list("int", "TARGET_PARAMETER", [str(names.index(p)) for p, _, _ in targets]),
            _c_list("int", "TARGET_OUTPUT", [str(outputs.index(o)) for _, o, _ in targets]),
            _c_list("double", "TARGET_VALUE", [repr(float(v)) for _, _, v in targets]),
            f"#define N_REFERENCES {len(references)}",
            _c_list("int", "REFERENCE_PARAMETER",
                    [str(names.index(p)) for p, _, _, _ in references]),
            _c_list("int", "REFERENCE_OUTPUT",
                    [str(outputs.index(o)) for _, o, _, _ in references]),
            _c_list("int", "REFERENCE_SWITCH",
                    [str(names.index(s)) if s else "-1" for _, _, s, _ in references]),
            _c_list("double", "REFERENCE_OFFSET",
                    [repr(0.0 if isinstance(o, str) else float(o)) for _, _, _, o in references]),
            _c_list("int", "REFERENCE_OFFSET_PARAMETER",     # an offset a parameter holds
                    [str(names.index(o)) if isinstance(o, str) else "-1"
                     for _, _, _, o in references])]


def _terrain_resource(case) -> str:
    """The course's pieces (terrain_pieces.c's table) as the FMU reads them."""
    starts, a, b, c = case.course.pieces()
    lines = [f"ridsim-terrain 1 {starts.size} {float(np.max(case.course.y))!r}"]
    lines += [f"{s!r} {u!r} {v!r} {w!r}" for s, u, v, w in
              zip(*(map(float, array) for array in (starts, a, b, c)))]
    return "\n".join(lines) + "\n"


def _attribute(value: float) -> str:
    return repr(float(value))


def _model_description(case, identifier, guid, variables, cs, files) -> str:
    spec = case.vehicle.spec
    units = sorted({row["unit"] for row in variables if row["unit"] not in ("-", "")})
    sources = "".join(f'<File name="{name}"/>' for name in files if name.endswith(".c"))
    kinds = [f'  <ModelExchange modelIdentifier="{identifier}" '
             'providesDirectionalDerivative="true" canGetAndSetFMUstate="false" '
             f'canSerializeFMUstate="false"><SourceFiles>{sources}</SourceFiles>'
             '</ModelExchange>']
    if cs:
        kinds.append(f'  <CoSimulation modelIdentifier="{identifier}" '
                     'providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize'
                     '="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false">'
                     f'<SourceFiles>{sources}</SourceFiles></CoSimulation>')
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    stop = _attribute(pipeline.crossing_time(case))
    description = (f"{spec['name']} MODEL {spec['model']} ({spec['wheel']}, track "
                   f"{spec['track']}) over {case.course.name}: ridsim_sym ride model")
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(identifier)} '
             f'guid="{guid}" description={quoteattr(description)} '
             f'generationTool="ridsim_sym {__version__}" generationDateAndTime="{stamp}" '
             'variableNamingConvention="flat" '
             f'numberOfEventIndicators="0">', *kinds, "  <UnitDefinitions>",
             *(f"    <Unit name={quoteattr(unit)}/>" for unit in units), "  </UnitDefinitions>",
             f'  <DefaultExperiment startTime="0" stopTime="{stop}" '
             f'tolerance="{pipeline.RIDE_RTOL!r}" stepSize="{1 / 150!r}"/>',
             "  <ModelVariables>"]
    for vr, row in enumerate(variables):
        lines.append(_scalar_variable(vr, row))
    lines.append("  </ModelVariables>")
    index = {row["name"]: k + 1 for k, row in enumerate(variables)}
    outputs = [k + 1 for k, row in enumerate(variables) if row["kind"] == "output"]
    derivatives = [k + 1 for k, row in enumerate(variables) if row["kind"] == "derivative"]
    lines += ["  <ModelStructure>", "    <Outputs>",
              *(f'      <Unknown index="{k}"/>' for k in outputs), "    </Outputs>",
              "    <Derivatives>"]
    n = case.model.n
    for k, position in enumerate(derivatives):
        if k < n and k in case.model.equations.first_order:
            depends = None      # a first-order state's rate: unstated
        elif k < n:             # der(q) = q_d
            depends = [index[f"{case.model.coordinate_names[k]}_d"]]
        elif k == 2 * n:        # der(distance) = speed
            depends = [index[SPEED]]
        else:
            depends = None      # the accelerations: every state and the speed
        attribute = f' dependencies="{" ".join(map(str, depends))}"' if depends else ""
        lines.append(f'      <Unknown index="{position}"{attribute}/>')
    lines += ["    </Derivatives>", "    <InitialUnknowns>",
              *(f'      <Unknown index="{k}"/>' for k in sorted(outputs + derivatives)),
              "    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


# each kind of variable's causality, variability and initial (FMI 2.0 sec 2.2.7)
CAUSALITY = {"state": 'causality="local" variability="continuous" initial="exact"',
             "derivative": 'causality="local" variability="continuous" initial="calculated"',
             "input": 'causality="input" variability="continuous"',
             "output": 'causality="output" variability="continuous" initial="calculated"',
             "parameter": 'causality="parameter" variability="tunable" initial="exact"'}


def _scalar_variable(vr, row) -> str:
    real = f' unit={quoteattr(row["unit"])}' if row["unit"] not in ("-", "") else ""
    if "state" in row:
        real += f' derivative="{row["state"] + 1}"'
    for key, field in (("min", "lower"), ("max", "upper")):
        if np.isfinite(row.get(field, np.nan)):
            real += f' {key}="{_attribute(row[field])}"'
    if "start" in row:
        real += f' start="{_attribute(row["start"])}"'
    return (f'    <ScalarVariable name={quoteattr(row["name"])} valueReference="{vr}" '
            f'{CAUSALITY[row["kind"]]} description={quoteattr(row["doc"] or row["name"])}>'
            f'<Real{real}/></ScalarVariable>')
