"""`ridsim fmu`: the vehicle as an FMI 2.0 FMU, checked in a real importer (FMPy, the test
extra): it validates, simulates as `ridsim simulate` does (Model Exchange under FMPy's CVODE, and
Co-Simulation with the FMU's own integrator), takes a parameter as `--set` does, drives with a
varying speed and an external terrain, and its directional derivatives are the derivatives."""
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.ride.metrics import trace_metrics

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
T_END = 2.5
DT = 1 / 150
METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2", "hull_peak_g")


def exported(folder, vehicle, *options):
    path = Path(folder) / f"{Path(vehicle).stem}.fmu"
    assert main(["fmu", str(vehicle), "--out", str(path), "-q", *options]) == 0
    return path


def library_metrics(vehicle, course="half-round-6in", overrides=None):
    case = pipeline.prepare(str(vehicle), course, speed_kmh=14.3, overrides=overrides)
    result, _, _, metrics = pipeline.run(case, T_END, rtol=1e-6)
    return metrics, list(result.outputs)


def fmu_metrics(path, names, **options):
    """The run's metrics from FMPy: Model Exchange under its CVODE unless fmi_type says
    CoSimulation (FMPy's own default for an FMU of both kinds)."""
    options.setdefault("fmi_type", "ModelExchange")
    if options["fmi_type"] == "ModelExchange":
        options.setdefault("relative_tolerance", 1e-6)
    r = simulate_fmu(str(path), stop_time=T_END, output_interval=DT, output=names, **options)
    return trace_metrics(r["time"], {n: r[n] for n in names}), r


def assert_agree(ours, theirs, within):
    for key in METRICS:
        if ours.get(key):
            assert theirs[key] == pytest.approx(ours[key], rel=within), key


@pytest.fixture(scope="module")
def two_axle(tmp_path_factory):
    return exported(tmp_path_factory.mktemp("fmu"), EXAMPLES / "two-axle.toml", "--cs")


@pytest.mark.parametrize("vehicle", ["m113a1-B", EXAMPLES / "wheeled-4axle.toml",
                                     EXAMPLES / "two-axle-semiactive.toml",
                                     EXAMPLES / "two-axle-active.toml"])
def test_the_fmu_validates_and_simulates_as_ridsim_simulate(tmp_path, vehicle):
    """Model Exchange under FMPy's CVODE and Co-Simulation with the FMU's own Dormand-Prince
    agree with `ridsim simulate` over the 6" obstacle at 14.3 km/h within 1 % on the seat's
    peak and rms, the pitch rms and the hull peak (measured: 1e-5 and 6e-4 on the M113A1);
    the controlled examples too (first-order states: valves, actuators, which the FMU's own
    static set-up settles by their rates). The M113A1's binary is built at -O1 (--opt-level 1:
    about 40 s instead of 90; the two-axle FMU below takes the default). (scripts/
    fmu_agreement.py runs tracked-6 too: its FMU is the M113A1's kind, at 70 s more.)"""
    path = exported(tmp_path, vehicle, "--cs",
                    *(["--opt-level", "1"] if vehicle == "m113a1-B" else []))
    assert validate_fmu(str(path)) == []
    ours, names = library_metrics(vehicle)
    assert_agree(ours, fmu_metrics(path, names)[0], 0.01)
    cs, _ = fmu_metrics(path, names, fmi_type="CoSimulation", start_values={"cs_rtol": 1e-6})
    assert_agree(ours, cs, 0.01)


def test_the_two_axle_fmu_in_both_kinds(two_axle):
    assert validate_fmu(str(two_axle)) == []
    ours, names = library_metrics(EXAMPLES / "two-axle.toml")
    assert_agree(ours, fmu_metrics(two_axle, names)[0], 0.01)
    cs, _ = fmu_metrics(two_axle, names, fmi_type="CoSimulation",
                        start_values={"cs_rtol": 1e-6})
    assert_agree(ours, cs, 0.01)


def test_a_parameter_set_through_fmi_changes_the_run_as_set_does(two_axle):
    """A spring rate set through FMI moves the static equilibrium: the FMU finds it again with
    the set-up (c.g. height target, stop references) as `--set` does, so the runs agree."""
    changed = {"susp1_k": 60000.0}
    base, names = library_metrics(EXAMPLES / "two-axle.toml")
    ours, _ = library_metrics(EXAMPLES / "two-axle.toml", overrides=changed)
    assert abs(ours["seat_peak_g"] / base["seat_peak_g"] - 1) > 0.1   # it matters
    theirs, _ = fmu_metrics(two_axle, names, start_values=changed)
    assert_agree(ours, theirs, 0.005)


def _instance(path, logger=None):
    description = read_model_description(str(path))
    model = FMU2Model(guid=description.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=description.modelExchange.modelIdentifier,
                      instanceName="check")
    if logger is None:
        model.instantiate()
    else:
        model.instantiate(callbacks=logger)
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    return model, {v.name: v.valueReference for v in description.modelVariables}, description


def test_directional_derivatives_are_the_derivatives(two_axle):
    """fmi2GetDirectionalDerivative of the derivatives by the states (exact Jacobian, central
    differences for the distance) and of an output by a parameter, against central
    differences of fmi2GetDerivatives and fmi2GetReal taken here."""
    model, vr, description = _instance(two_axle)
    model.exitInitializationMode()
    model.enterContinuousTimeMode()
    named = {v.name: v for v in description.modelVariables}
    derivatives = [vr[v.name] for v in description.modelVariables if v.derivative is not None]
    states = [vr[named[v.name].derivative.name] for v in description.modelVariables
              if v.derivative is not None]
    n = len(states)
    x0 = np.array(model.getReal(states)) + 0.01 * np.sin(np.arange(n))       # off rest
    model.setReal(states, list(x0))
    for j in range(n):
        seed = np.zeros(n)
        seed[j] = 1.0
        column = np.array(model.getDirectionalDerivative(derivatives, states, list(seed)))
        h = 1e-6
        model.setReal(states, list(x0 + h * seed))
        plus = np.array(model.getReal(derivatives))
        model.setReal(states, list(x0 - h * seed))
        minus = np.array(model.getReal(derivatives))
        model.setReal(states, list(x0))
        assert np.allclose(column, (plus - minus) / (2 * h), rtol=1e-5, atol=1e-4), j
    k = vr["susp1_k"]
    seat = vr["seat_acc_y"]
    value = model.getReal([k])[0]
    by_k = model.getDirectionalDerivative([seat], [k], [1.0])[0]
    h = 1e-4 * value
    model.setReal([k], [value + h])
    plus = model.getReal([seat])[0]
    model.setReal([k], [value - h])
    minus = model.getReal([seat])[0]
    assert by_k == pytest.approx((plus - minus) / (2 * h), rel=1e-5)
    assert abs(by_k) > 0
    model.terminate()
    model.freeInstance()


def test_the_speed_is_an_input_that_may_vary(two_axle):
    """A ramp from 0 to 8 m/s in Co-Simulation (FMPy sets the inputs before each step and holds
    them over it; the speed recorded at a step's end is the one held over it): the distance
    grows by the speed held over each step, and ends at the ramp's integral to within one
    step. Model Exchange: der(distance) is the speed."""
    signal = np.array([(0.0, 0.0), (2.0, 8.0)], dtype=[("time", float), ("speed", float)])
    r = simulate_fmu(str(two_axle), fmi_type="CoSimulation", stop_time=2.0,
                     output_interval=0.01, input=signal, output=["distance", "speed"])
    assert np.allclose(np.diff(r["distance"]), r["speed"][1:] * 0.01, atol=1e-9)
    assert r["distance"][-1] == pytest.approx(8.0, rel=0.01)      # 2 t^2 at t = 2 s
    model, vr, _ = _instance(two_axle)
    model.exitInitializationMode()
    model.setReal([vr["speed"]], [3.25])
    assert model.getReal([vr["der(distance)"]]) == [3.25]
    model.terminate()
    model.freeInstance()


def test_an_external_terrain_through_the_contact_inputs(tmp_path):
    """The wheeled example with no course, the ground under each wheel given as inputs
    (elevation and slope at each contact's abscissa, the FMU's <name>_x outputs), rides as
    `ridsim simulate` does over that ground, a gentle 10 m sine: within 2 % (measured 0.6 %:
    the planes about each contact are the sine to within its curvature over a step). In
    Co-Simulation, as an external terrain would drive it: FMPy's CVODE does not see a Model
    Exchange FMU's inputs change within its steps (up to 1/50 of the run), docs/fmu.md."""
    length, amplitude = 10.0, 0.05
    x = np.linspace(-20, 60, 4001)
    y = np.where((x > 0) & (x < 40), amplitude * np.sin(2 * np.pi * x / length), 0.0)
    course = tmp_path / "sine.csv"
    np.savetxt(course, np.column_stack([x, y]), delimiter=",", header="x,y", comments="")
    vehicle = EXAMPLES / "wheeled-4axle.toml"
    path = exported(tmp_path, vehicle, "--terrain-input", "--cs")
    assert validate_fmu(str(path)) == []
    case = pipeline.prepare(str(vehicle), str(course), speed_kmh=14.3)
    result, _, _, ours = pipeline.run(case, T_END, rtol=1e-6)
    names = list(result.outputs)
    inputs = [v.name for v in read_model_description(str(path)).modelVariables
              if v.causality == "input" and v.name.startswith("z_") and "slope" not in v.name]
    assert len(inputs) == 4
    fine = 5                  # communication steps of 1/750 s, the metrics' grid every fifth
    where = simulate_fmu(str(path), stop_time=T_END, output_interval=DT / fine,
                         output=[f"{name}_x" for name in inputs])    # on level ground
    signal = np.zeros(where["time"].size, dtype=[("time", float)] + [
        (name, float) for name in inputs] + [(f"{name}_slope", float) for name in inputs])
    signal["time"] = where["time"]
    for name in inputs:
        signal[name] = np.interp(where[f"{name}_x"], x, y)
        signal[f"{name}_slope"] = np.gradient(signal[name], where[f"{name}_x"])
    r = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=T_END,
                     output_interval=DT / fine, output=names, input=signal,
                     start_values={"cs_rtol": 1e-6})[::fine]
    theirs = trace_metrics(r["time"], {n: r[n] for n in names})
    assert ours["seat_peak_g"] > 0.05                            # the sine is felt
    assert_agree(ours, theirs, 0.02)


def _logged(messages):
    """FMI callbacks whose logger keeps the FMU's messages (formatted, as FMPy's own)."""
    from ctypes import byref

    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    def logger(environment, name, status, category, message):
        messages.append(message.decode())
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    addLoggerProxy(byref(callbacks))
    return callbacks


def test_a_parameter_outside_its_range_is_refused_and_said(two_axle):
    messages = []
    model, vr, _ = _instance(two_axle, _logged(messages))
    with pytest.raises(Exception):
        model.setReal([vr["m_h"]], [0.0])
    assert any("m_h = 0 is outside its range [1," in m for m in messages), messages


def test_a_failed_evaluation_says_where_and_returns_an_error(two_axle):
    messages = []
    model, vr, _ = _instance(two_axle, _logged(messages))
    model.exitInitializationMode()
    model.enterContinuousTimeMode()
    model.setTime(0.5)
    model.setReal([vr["y_h"]], [np.nan])
    with pytest.raises(Exception):
        model.getReal([vr["der(y_h_d)"]])
    assert any("no finite derivatives at t = 0.5 s" in m for m in messages), messages
    assert any("y_h = nan" in m for m in messages), messages


def test_a_vehicle_that_cannot_stand_for_the_parameters_set_is_an_error(two_axle):
    messages = []
    model, vr, _ = _instance(two_axle, _logged(messages))
    model.setReal([vr["susp1_k"], vr["susp2_k"]], [1e-3, 1e-3])
    with pytest.raises(Exception):
        model.exitInitializationMode()
    assert any("static equilibrium for the parameters set was not found" in m
               for m in messages), messages


@pytest.mark.parametrize("argv, fragment", [
    (["fmu", "m113a1-B", "--out", "x.txt"], "ends in .fmu"),
    (["fmu", "nope", "--out", "x.fmu"], "nope"),
    (["fmu", "m113a1-B", "--out", "x.fmu", "--speed", "-3"], "speed"),
    (["fmu", "m113a1-B"], "--out"),
    (["fmu", "m113a1-B", "--out", "x.fmu", "--terrain-input", "--course", "lete48"],
     "--terrain-input"),
    (["fmu", "m113a1-B", "--out", "x.fmu", "--set", "m_h=0", "-q"], "outside its valid range"),
    (["fmu", "m113a1-B", "--out", "x.fmu", "--opt-level", "3"], "--opt-level"),
])
def test_bad_arguments_get_one_line(capsys, tmp_path, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and fragment in err, err


def test_an_fmu_is_not_replaced_without_force(capsys, tmp_path):
    target = tmp_path / "kept.fmu"
    target.write_bytes(b"someone's FMU")
    assert main(["fmu", "m113a1-B", "--out", str(target)]) == 2
    assert "--force" in capsys.readouterr().err
    assert target.read_bytes() == b"someone's FMU"
