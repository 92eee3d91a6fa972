"""Bundled vehicles and the example layouts run, settle where the data say, and draw.

The default run: the M113A1 (config B) as MODEL I, II, III, III with shocks at every station and
III with hydrogas units at 1, 2, 5, and the SFAV and M923, each with its MODEL's wheel and track,
over a short window of the 6" obstacle. RIDSIM_FULL_MATRIX=1 runs the whole matrix of the issue
(every vehicle x MODEL x wheel model x track model: 972 models, hours compiled; `make matrix`
runs it with RIDSIM_COMPILE=0, on CasADi's virtual machine, in about 16 minutes on two cores)."""
import itertools
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.components import WHEEL_MODELS
from ridsim_sym.components.track import TRACK_MODELS
from ridsim_sym.vehicles import bundled
from ridsim_sym.vehicles.files import load
from models import example_files

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
sys.path.insert(0, str(EXAMPLES.parent / "scripts"))


@pytest.fixture(autouse=True)
def on_casadis_vm(monkeypatch):
    """Each layout here is a model of its own: on the VM a case costs about 2 s, compiled about a
    minute of gcc (the compiled path is exercised by the CLI tests and `make demo`)."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
SPEED = {"sfav": 20.0, "m923": 15.0}


def combos():
    if os.environ.get("RIDSIM_FULL_MATRIX") == "1":
        for name, path in bundled().items():
            spec = load(path)
            tracks = TRACK_MODELS if "track" in spec else ("none",)
            for model, wheel, track in itertools.product(spec["models"], WHEEL_MODELS, tracks):
                yield name, model, wheel, track
        return
    # the shock variants share III's code; III-hydrogas-125 has both hydrogas and bar stations
    for model in ("I", "II", "III", "III-shocks-all", "III-hydrogas-125"):
        yield "m113a1-B", model, None, None
    for name in ("sfav", "m923"):
        yield name, load(bundled()[name])["default_model"], None, None


@pytest.mark.parametrize("name, model, wheel, track", list(combos()))
def test_bundled_vehicle_crosses_its_course(name, model, wheel, track):
    speed = SPEED.get(name, 14.3)
    case = pipeline.prepare(name, "half-round-6in", model=model, wheel=wheel, track=track, speed_kmh=speed)
    result, settled, modes, metrics = pipeline.run(case, 0.6)
    assert settled.residual < 1e-6 and result.status == "ok"
    cg = pipeline._output(case, settled.q, "hull_cg_height")
    assert cg == pytest.approx(load(bundled()[name])["hull"]["cg_height"], abs=1e-9)
    assert np.all(np.isfinite(result.q)) and np.ptp(result["hull_acc_y"]) > 0.1   # it felt it
    assert modes.f_hz[0] > 0.5


def test_hydrogas_units_hold_the_vehicle_where_the_torsion_bars_did():
    """Sized from the bars they replace (eqs 5.52-5.53), the units settle the vehicle in the
    bars' static configuration; each carries the bar's static moment over its lever d_l
    (eq 5.52, the lever here by finite differences of the unit's length), and the replaced
    bars carry nothing."""
    bars = pipeline.prepare("m113a1-B", "flat", model="III")
    units = pipeline.prepare("m113a1-B", "flat", model="III-hydrogas-125")
    q_bars = pipeline.equilibrium(bars).q
    settled = pipeline.equilibrium(units)
    assert settled.residual < 1e-6
    np.testing.assert_allclose(settled.q, q_bars, atol=1e-7)
    names = units.model.coordinate_names
    for i in (1, 2, 3, 4, 5):
        moment = pipeline._output(bars, q_bars, f"torsion{i}_force")
        if i in (3, 4):
            assert pipeline._output(units, settled.q, f"torsion{i}_force") == pytest.approx(
                moment, rel=1e-6)
            continue
        step = np.zeros(len(names))
        step[names.index(f"theta_w{i}")] = 1e-6
        lever = (pipeline._output(units, settled.q + step, f"hydrogas{i}_length")
                 - pipeline._output(units, settled.q - step, f"hydrogas{i}_length")) / 2e-6
        assert 0.2 < lever < 0.3                                   # about S_a = 0.284 m
        assert pipeline._output(units, settled.q, f"hydrogas{i}_force") == pytest.approx(
            moment / lever, rel=1e-6)
        assert pipeline._output(units, settled.q, f"torsion{i}_force") == 0.0


@pytest.mark.parametrize("path", example_files("vehicle"), ids=lambda p: p.stem)
def test_example_layouts_assemble_settle_give_modes_and_run(path, tmp_path):
    """Layouts that exist only as files (no Python of their own)."""
    from ridsim_sym.plot import animate, mode_shapes
    case = pipeline.prepare(str(path), "half-round-6in", wheel="point", speed_kmh=10.0)
    result, settled, modes, _ = pipeline.run(case, 0.8)
    assert result.status == "ok" and settled.residual < 1e-6
    names = case.model.coordinate_names
    mechanical = len(names) - len(case.model.equations.first_order)   # a valve has no mode
    assert len(modes.f_hz) == mechanical and modes.f_hz[0] > 0.3
    if "y_0" in names:                                  # the suspended seat has its own mode
        assert "y_0" in modes.dominant
    figure = mode_shapes(case.vehicle, case.p, settled.q, modes, tmp_path / "modes.png")
    gif = animate(case.vehicle, result, case.course, case.p, tmp_path / "run.gif", fps=5)
    assert Path(figure).stat().st_size > 10_000 and Path(gif).stat().st_size > 10_000


def test_outline_puts_the_wheels_on_the_ground_at_rest():
    """The drawing's geometry is the model's: at static equilibrium each road wheel centre sits
    one radius up, less its contact deflection (a few cm)."""
    case = pipeline.prepare("m113a1-B", "flat", model="I", wheel="point", track="none")
    settled = pipeline.equilibrium(case)
    _, centers, radii = (np.array(v) for v in case.vehicle.outline(0.0, settled.q, case.p))
    sink = radii.ravel() - centers[1]
    assert np.all((sink > 0.005) & (sink < 0.05))


@pytest.mark.parametrize("config", ["A", "B"])
def test_model_i_and_ii_units_are_the_torsion_bar_on_its_arm_and_the_dotted_shock_curve(config):
    """Fig 3.15 (issue 18): MODEL I and II's A1 spring is MODEL III's torsion bar on its road arm
    seen at the wheel. The files hold what scripts/calibrate_m113a1.py derives from each config's
    MODEL III layout (so an edit of either shows here); the table does the bar's work, i.e. the
    area under it from zero force is s K_T phi^2 / 2 at each point (phi recovered from the wheel's
    rise on the arm), with one scale s = SPRING_EQUIVALENT (pinned); its jounce stop is the
    softer (the Fig 3.15 text) and the travel from zero force to it the text's 0.216 m within
    4 %. Fig 3.17: the vertical shock absorbers are the inclined curve lowered by 25 %."""
    from calibrate_m113a1 import SHOCK_VERTICAL, a1_spring, estimate
    spec = load(Path(bundled()[f"m113a1-{config}"]))
    scale = estimate(config, "SPRING_EQUIVALENT")
    assert scale == 1.006 and SHOCK_VERTICAL == 0.75
    derived = a1_spring(config, scale)
    arm = spec["models"]["III"]["stations"][0]
    R_a, K_T = arm["arm_length"], arm["torsion"]["k"]
    for model in ("I", "II"):
        for number, station in enumerate(spec["models"][model]["stations"], start=1):
            law = station["law"]
            d, force = np.array(law["spring"]["x"]), np.array(law["spring"]["y"])
            np.testing.assert_allclose(d, derived["x"], atol=1e-5)
            np.testing.assert_allclose(force, derived["y"], atol=0.1)
            assert law["upper_rate"] == round(derived["upper_rate"])
            assert law["lower_rate"] == round(derived["lower_rate"])
            if number in (1, 5):
                inclined = spec["models"]["III"]["stations"][number - 1]["shock"]["law"]["damper"]
                np.testing.assert_allclose(law["damper"]["x"], inclined["x"])
                np.testing.assert_allclose(law["damper"]["y"], 0.75 * np.array(inclined["y"]),
                                           atol=0.1)
    theta_0 = derived["theta_0"]
    phi = theta_0 - np.arcsin(np.sin(theta_0) - d / R_a)
    work = np.concatenate([[0.0], np.cumsum(np.diff(d) * (force[1:] + force[:-1]) / 2)])
    work -= np.interp(0.0, d, work)                              # from the zero-force position
    energy = scale * K_T * phi ** 2 / 2
    loaded = d > 0.02
    np.testing.assert_allclose(work[loaded], energy[loaded], rtol=3e-3)   # trapezoids
    assert derived["upper_rate"] < 0.7 * derived["lower_rate"]
    assert abs(derived["travel"] / 0.216 - 1) < 0.04        # B 0.220 m, A 0.223 m (laden)


@pytest.mark.parametrize("name, jounce", [("sfav", 0.15), ("m923", 0.10)])
def test_the_wheeled_vehicles_have_travel_limits_out_of_reach_at_rest(name, jounce):
    """SFAV_TRAVEL / M923_TRAVEL: every unit has a jounce stop `jounce` above its static
    deflection and a rebound stop at its free length (zero deflection), both out of reach at
    rest, so the static solution and the frequencies (Tables 6.2, 6.4) are those without
    stops; and each stop is the stiff one it says (13.5x the spring)."""
    case = pipeline.prepare(name, "flat")
    settled = pipeline.equilibrium(case)
    names = case.model.parameters.names
    for unit in [n[:-len("_upper_limit")] for n in names if n.endswith("_upper_limit")
                 and n.startswith("susp")]:
        static = pipeline._output(case, settled.q, f"{unit}_deflection")
        upper = case.p[names.index(f"{unit}_upper_limit")]
        assert upper - static == pytest.approx(jounce, abs=2e-3)
        assert case.p[names.index(f"{unit}_lower_limit")] == 0.0 < static
        assert case.p[names.index(f"{unit}_upper_rate")] == pytest.approx(
            13.5 * case.p[names.index(f"{unit}_k")], rel=1e-4)
    assert any(e["name"] == f"{name.upper()}_TRAVEL" for e in load(bundled()[name])["estimates"])


def test_the_jounce_stop_clearance_is_a_parameter_the_static_set_up_places_the_stop_by():
    """STOP_READING is sampled through <unit>_upper_clearance: the M113A1's MODEL III torsion
    stops sit the clearance above each arm's static rotation (26 deg as filed, 22 deg when it
    is set so), and the static solution itself does not move (the stop is out of reach at
    rest); the 6" run at 14.3 km/h is the calibrated one at 26 deg."""
    names_at = {}
    for clearance in (None, np.radians(22.0)):
        overrides = None if clearance is None else {
            f"torsion{i}_upper_clearance": clearance for i in range(1, 6)}
        case = pipeline.prepare("m113a1-B", "flat", model="III", overrides=overrides)
        settled = pipeline.equilibrium(case)
        names = case.model.parameters.names
        expected = np.radians(26.0) if clearance is None else clearance
        for i in range(1, 6):
            static = pipeline._output(case, settled.q, f"torsion{i}_deflection")
            upper = case.p[names.index(f"torsion{i}_upper_limit")]
            assert upper - static == pytest.approx(expected, abs=1e-6)   # (filed: 0.453786)
        names_at[clearance] = settled.q
    np.testing.assert_allclose(names_at[None], names_at[np.radians(22.0)], atol=1e-10)
    estimate = next(e for e in load(bundled()["m113a1-B"])["estimates"]
                    if e["name"] == "STOP_READING")
    assert estimate["parameters"] == "*_upper_clearance" and estimate["range"][1] == 1.0


def test_wheel_lift_off_is_an_output_and_the_animation_draws_it_red():
    """Over the triangular bump at 20 km/h the SFAV's wheels leave the ground (sec 6.4.1: it
    'frequently lost contact'): wheelN_contact is 0 exactly where the footprint force is 0, and
    the drawn wheel is red and filled then."""
    import matplotlib.pyplot as plt
    from ridsim_sym.plot.vehicle import _draw, _shape
    case = pipeline.prepare("sfav", "triangle-bump", speed_kmh=20.0)
    result = pipeline.run(case, 2.0)[0]
    for wheel in ("wheel1", "wheel2"):
        contact, force = result[f"{wheel}_contact"], result[f"{wheel}_force"]
        assert set(np.unique(contact)) == {0.0, 1.0}                 # it lifts off, and lands
        np.testing.assert_array_equal(contact == 0, force == 0)
    i = int(np.argmax(result["wheel1_contact"] == 0))
    fig, ax = plt.subplots()
    shape = _shape(case.vehicle.outline, result.t[i], result.q[i], case.p)
    artists = _draw(ax, *shape, False, 2, {"color": "C0"}, lifted={0})
    front, rear = artists[1], artists[2]
    assert front.get_fill() and front.get_facecolor()[0] > 0.8 and not rear.get_fill()
    plt.close(fig)


# MODEL I and II on the disclosed run (seat peak g, seat rms g, pitch rms rad/s^2; ride
# tolerance) as issue 18 left them: seat peaks -18 % and +22 % of the field, which no damping
# value both models share brings towards it together (its closing note)
RECORDED = {"I": (0.543, 0.195, 1.432), "II": (0.808, 0.206, 1.575)}


@pytest.mark.parametrize("model", ["I", "II", "III"])
def test_models_reproduce_the_disclosed_run(model):
    """The one disclosed transient (m113a1-B over the 6" half-round at 14.3 km/h, 2.5 s; field
    seat peak 0.660 g, seat rms 0.197 g, pitch rms 1.60 rad/s^2). MODEL III within 5 % on each
    (SHOCK_INCLINED's fit). MODEL I and II, with FRICTION_EQUIVALENT fitted to both (pinned):
    seat rms within 10 % of the field, and all three within 3 % of RECORDED, so a change that
    moves any of them fails here."""
    from ridsim_sym.validate import FIELD_6IN
    for config in ("A", "B"):
        spec = load(Path(bundled()[f"m113a1-{config}"]))
        friction = next(e["value"] for e in spec["estimates"] if e["name"] == "FRICTION_EQUIVALENT")
        assert friction == 900.0
        for station in spec["models"]["I"]["stations"] + spec["models"]["II"]["stations"]:
            assert station["law"]["friction"] == friction and "c" not in station["law"]
    case = pipeline.prepare("m113a1-B", "half-round-6in", model=model, speed_kmh=14.3)
    metrics = pipeline.run(case, 2.5)[3]
    if model == "III":
        for key, field in FIELD_6IN.items():
            assert abs(metrics[key] / field - 1) < 0.05, (key, metrics[key])
        return
    assert abs(metrics["seat_rms_g"] / FIELD_6IN["seat_rms_g"] - 1) < 0.10
    for key, recorded in zip(FIELD_6IN, RECORDED[model]):
        assert abs(metrics[key] / recorded - 1) < 0.03, (key, metrics[key])
