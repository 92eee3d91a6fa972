"""The six wheel models and the shared rim-sampling kernel against closed forms and exact geometry."""
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ridsim_sym.components import WHEEL_MODELS, course, wheel_contact
from ridsim_sym.components.terrain import Profile, random_profile, rms_roughness
from ridsim_sym.core import Model
from ridsim_sym.errors import InputError

R = 0.3048
P, DELTA = 15_568.0, 0.0254           # Table 4.3 static load and deflection
STEP = np.radians(2.0)


def contact_function(kind, profile):
    m = Model("wheel")
    X, Y = ca.SX.sym("X"), ca.SX.sym("Y")
    c = wheel_contact(m, "w", kind, ca.vertcat(X, Y), R, profile)
    outs = m.resolve(c.force_x, c.force_y, c.rear, c.front)
    f = ca.Function("f", [X, Y, m.parameters.symbols], outs)
    p = m.parameters.values()
    return lambda x, y: [float(v) for v in f(x, y, p)]


def flat_closed_form(kind, delta):
    psi = STEP * np.arange(-45, 46)
    gaps = R * (np.cos(psi) - 1) + delta                     # vertical penetration per ray
    if kind in ("point", "tread-band"):
        return 612_913.0 * delta
    if kind == "fixed-footprint":                            # eqs I.8-I.9, |psi| <= 30°
        inside = np.abs(psi) <= np.radians(30.0) + 1e-12
        return 46_673.0 * np.clip(gaps[inside], 0, None).sum()
    if kind == "adaptive-footprint":                         # eqs I.14-I.16: sum K y/cos * cos
        inside = np.abs(psi) < np.radians(90.0) - 1e-9
        return 38_469.0 * np.clip(gaps[inside], 0, None).sum()
    alpha = np.arccos((R - delta) / R)                       # eqs 2.24-2.25
    return 2 * 1_121_256.0 * R * (np.sin(alpha) - alpha * np.cos(alpha))


@pytest.mark.parametrize("kind", WHEEL_MODELS)
@pytest.mark.parametrize("delta", [0.005, 0.0254, 0.06])
def test_flat_ground_force_equals_the_closed_form(kind, delta):
    fx, fy = contact_function(kind, course("flat"))(2.0, R - delta)[:2]
    tolerance = 1e-9 if kind.endswith("spring") else 1e-12   # exact crossings on a straight patch
    assert fy == pytest.approx(flat_closed_form(kind, delta), rel=tolerance)
    assert abs(fx) < 1e-9 * fy


def test_continuous_spring_gives_the_static_load_of_table_4_3():
    for kind in ("ideal-spring", "adaptive-spring"):
        fy = contact_function(kind, course("flat"))(2.0, R - DELTA)[1]
        assert fy == pytest.approx(P, rel=2e-6)              # K_rw = 1 121 256 N/m/rad (rounded)


def test_table_4_3_footprint_constants_and_their_inconsistency():
    """The published per-segment rates follow eqs I.10-I.12 and I.18 as printed: fixed footprint
    over all 31 segments of the ±30° footprint (8 of them not in contact, negative deflections),
    adaptive footprint without the cos of eq I.14. With the force laws of eqs I.8-I.9 and
    I.14-I.15 the static load at 0.0254 m is therefore not 15 568 N."""
    psi = STEP * np.arange(-15, 16)
    gaps = R * (np.cos(psi) - 1) + DELTA
    assert P / gaps.sum() == pytest.approx(46_673.0, rel=1e-4)
    assert 5_000.0 / psi.size == pytest.approx(161.0, rel=3e-3)
    rays = STEP * np.arange(-44, 45)
    radial = (R * (np.cos(rays) - 1) + DELTA) / np.cos(rays)
    assert P / radial[radial > 0].sum() == pytest.approx(38_469.0, rel=1e-4)
    assert 5_000.0 / np.cos(rays[radial > 0]).sum() == pytest.approx(223.0, rel=2e-3)
    fixed = contact_function("fixed-footprint", course("flat"))(2.0, R - DELTA)[1]
    adaptive = contact_function("adaptive-footprint", course("flat"))(2.0, R - DELTA)[1]
    assert fixed == pytest.approx(46_673.0 * gaps[gaps > 0].sum(), rel=1e-12)
    assert fixed / P == pytest.approx(1.19, abs=0.005)       # 18 566 N: 19 % above P
    in_contact = radial > 0
    assert adaptive == pytest.approx(38_469.0 * (radial * np.cos(rays))[in_contact].sum(),
                                     rel=1e-12)
    assert adaptive / P == pytest.approx(0.983, abs=0.001)   # 15 302 N: 1.7 % below P


def exact_crossings(X, Y, radius=0.1524):
    """Angles (from the downward vertical, CCW +) of the wheel circle's intersections with the
    terrain made of y = 0 and the half-round of radius r centred at (r, 0)."""
    angles = []
    if Y < R:                                                      # circle-line
        a = np.arccos(Y / R)
        for sign in (-1, 1):
            x = X + R * np.sin(sign * a)
            if not (0.0 < x < 2 * radius):
                angles.append(sign * a)
    d = np.hypot(X - radius, Y)                                    # circle-circle
    if abs(R - radius) < d < R + radius:
        a = (R ** 2 - radius ** 2 + d ** 2) / (2 * d)
        h = np.sqrt(R ** 2 - a ** 2)
        ex, ey = (radius - X) / d, (0 - Y) / d
        for sign in (-1, 1):
            px, py = X + a * ex - sign * h * ey, Y + a * ey + sign * h * ex
            if py >= 0:
                angles.append(np.arctan2(px - X, -(py - Y)))
    return min(angles), max(angles)


@pytest.mark.parametrize("X, Y, where", [
    (-0.35, R - 0.01, "before the obstacle, on flat ground"),
    (-0.15, R - 0.005, "climbing: flat ground behind, obstacle ahead"),
    (0.1524, 0.1524 + R - 0.02, "on top of the obstacle"),
    (0.45, R - 0.004, "leaving: obstacle behind, flat ahead"),
    (0.80, R - 0.01, "after the obstacle"),
])
def test_contact_points_agree_with_exact_circle_geometry(X, Y, where):
    evaluate = contact_function("ideal-spring", course("half-round-6in"))
    rear, front = evaluate(X, Y)[2:]
    exact_rear, exact_front = exact_crossings(X, Y)
    resolution = np.radians(1.0)     # half a 2° ray step, on a polygon of 2° facets
    assert rear == pytest.approx(exact_rear, abs=resolution), where
    assert front == pytest.approx(exact_front, abs=resolution), where


def test_adaptive_spring_reduces_to_the_idealised_one_on_a_flat_patch():
    ramp = Profile("ramp", [-5.0, 5.0], [-0.5, 0.5], feature_length=10.0)   # straight, sloped
    ideal = contact_function("ideal-spring", ramp)(0.3, 0.03 + R - 0.02)
    adaptive = contact_function("adaptive-spring", ramp)(0.3, 0.03 + R - 0.02)
    np.testing.assert_allclose(adaptive[:2], ideal[:2], rtol=1e-9)
    assert ideal[0] < 0 < ideal[1]                       # normal to the up-slope: pushes back


@pytest.mark.parametrize("kind", WHEEL_MODELS)
def test_forces_are_continuous_across_the_obstacle(kind):
    """Sliding the wheel through the 6" half-round in 0.5 mm steps. Bound: the stiffest model's
    load change over the steepest facet a step can cross (K (slope dx) for point contact) —
    except the idealised spring, whose chord jumps when a second patch appears (eq 2.24's first
    and last contact points; asserted separately)."""
    evaluate = contact_function(kind, course("half-round-6in"))
    xs = np.arange(-0.6, 0.9, 0.0005)
    fy = np.array([evaluate(x, R - 0.012)[1] for x in xs])
    jumps = np.abs(np.diff(fy))
    if kind == "ideal-spring":
        assert jumps.max() > 2e4                          # the chord's jump, documented
        on_flat = xs < -0.25
        assert jumps[on_flat[:-1]].max() < 1.0
    else:
        assert jumps.max() < 8_000.0


@pytest.mark.parametrize("kind", WHEEL_MODELS)
def test_forces_are_finite_far_above_and_deep_into_the_terrain(kind):
    evaluate = contact_function(kind, course("half-round-6in"))
    assert evaluate(0.1, 5.0)[:2] == [0.0, 0.0]
    deep = evaluate(0.1, -1.0)[:2]
    assert np.all(np.isfinite(deep)) and deep[1] > 0


def test_synthetic_random_courses_match_their_published_roughness():
    for name, rms, length in (("lete48", 0.059, 70.0), ("belgian-pave", 0.012, 243.0)):
        profile = course(name)
        assert profile.synthetic and "SYNTHETIC" in profile.description
        assert rms_roughness(profile.y) == pytest.approx(rms, rel=1e-9)
        assert profile.length == pytest.approx(length, abs=0.31)
        assert np.allclose(np.diff(profile.x), 0.3048)


def test_rms_roughness_is_table_3_1s():
    """Table 3.1 lists 0.048 m for the sine course of about 0.14 m peak to peak: the rms about
    the mean (0.0495 m), not about the troughs (0.086 m); its half-rounds' 0.124 and 0.166 m
    are the rms height over the base, R sqrt(2/3)."""
    assert rms_roughness(course("sine").y) == pytest.approx(0.048, rel=0.04)
    for name, listed in (("half-round-6in", 0.124), ("half-round-8in", 0.166)):
        profile = course(name)
        radius = profile.y.max()
        x = np.linspace(0, 2 * radius, 200001)
        base = np.interp(x, profile.x, profile.y)
        assert np.sqrt(np.mean(base ** 2)) == pytest.approx(listed, rel=0.01)


@pytest.mark.parametrize("waviness", [1.5, 2.0, 3.0])
def test_random_profile_has_the_stated_spectrum_and_rms(waviness):
    import scipy.signal
    profile = random_profile("w", 400.0, 0.1, rms=0.03, waviness=waviness, seed=5)
    assert rms_roughness(profile.y) == pytest.approx(0.03, rel=1e-12)
    n, G = scipy.signal.welch(profile.y, fs=1 / 0.1, nperseg=1024)
    band = (n > 0.05) & (n < 3.0)
    slope = np.polyfit(np.log(n[band]), np.log(G[band]), 1)[0]
    assert slope == pytest.approx(-waviness, abs=0.15)


def test_random_courses_are_seeded_samples():
    a, b = course("lete48", seed=1), course("lete48", seed=1)
    assert np.array_equal(a.y, b.y) and "seed 1" in a.description
    other = course("lete48", seed=2)
    assert not np.allclose(a.y, other.y)
    assert rms_roughness(other.y) == pytest.approx(rms_roughness(a.y), rel=1e-12)
    assert np.array_equal(course("lete48").y, course("lete48", seed=0).y)
    with pytest.raises(InputError, match="only the synthetic random courses"):
        course("half-round-6in", seed=1)


def test_iso_8608_profile_has_the_class_psd():
    profile = random_profile("c", 400.0, 0.05, iso_class="C", seed=3)
    import scipy.signal
    n, G = scipy.signal.welch(profile.y, fs=1 / 0.05, nperseg=2048)
    band = (n > 0.2) & (n < 2.0)
    expected = 256e-6 * (n[band] / 0.1) ** -2               # one-sided Gd, m^3
    ratio = np.exp(np.mean(np.log(G[band] / expected)))
    assert 0.7 < ratio < 1.4


@pytest.mark.parametrize("kind", WHEEL_MODELS)
def test_every_wheel_model_crosses_the_obstacle_on_the_m113(kind, monkeypatch):
    """0.5 s of the 6" run at 14.3 km/h: the front road wheel meets the obstacle at ~0.25 s.
    Point contact follows the profile under the centre and adds the fore-aft force F tan(gamma)
    of eq I.1: on the half-round's near-vertical flank (tan gamma up to 57) the wheel is thrown
    into its jounce stop and the hull pitches violently. The thesis reports point contact's
    obstacle response "significantly high"; here it is several times that of the other models
    (2.3 g in this window, against the field's 0.66 g over the whole run; above 5 g while the
    A1 units' friction damper was read as viscous, whose force grew with that impact's speed)."""
    from ridsim_sym import pipeline
    monkeypatch.setenv("RIDSIM_COMPILE", "0")       # a model per wheel model: the VM, no gcc
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="I", wheel=kind, track="none",
                            speed_kmh=14.3)
    result, settled, _, metrics = pipeline.run(case, 0.5)
    assert settled.residual < 1e-6 and result.status == "ok"
    impact = result.t > 0.2
    assert result["wheel1_Fy"][impact].max() > 2 * result["wheel1_Fy"][0]   # it hit the obstacle
    if kind == "point":
        assert metrics["seat_peak_g"] > 3 * 0.660
    else:
        assert 0.1 < metrics["seat_peak_g"] < 5.0


def test_contact_points_for_the_track_lie_on_the_rim_and_on_flat_ground():
    m = Model("wheel")
    X, Y = ca.SX.sym("X"), ca.SX.sym("Y")
    c = wheel_contact(m, "w", "ideal-spring", ca.vertcat(X, Y), R, course("flat"))
    points = ca.Function("p", [X, Y, m.parameters.symbols], m.resolve(*c.contact_points))
    rear, front = (np.array(v).ravel() for v in points(1.0, R - DELTA, m.parameters.values()))
    half_chord = np.sqrt(R ** 2 - (R - DELTA) ** 2)
    np.testing.assert_allclose(rear, [1.0 - half_chord, 0.0], atol=1e-12)
    np.testing.assert_allclose(front, [1.0 + half_chord, 0.0], atol=1e-12)


CALIBRATED_CORNER_WAVELENGTH = 7.38       # m: docs/calibration_courses.md


def test_random_course_spectra_are_the_calibrated_ones():
    """Pinned: ISO 8608's waviness and the corner wavelength that scripts/calibrate_courses.py
    fitted (docs/calibration_courses.md); a change that moves them must recalibrate."""
    from ridsim_sym.components.terrain import CORNER_WAVELENGTH, RANDOM_COURSES
    assert CORNER_WAVELENGTH == CALIBRATED_CORNER_WAVELENGTH
    for spec in RANDOM_COURSES.values():
        assert spec["waviness"] == 2.0 and spec["corner_wavelength"] == CORNER_WAVELENGTH


def test_the_corner_rolls_the_spectrum_off_below_it():
    import scipy.signal
    long_waves = random_profile("c", 600.0, 0.1, rms=0.03, corner_wavelength=10.0, seed=2)
    n, G = scipy.signal.welch(long_waves.y, fs=10.0, nperseg=4096)
    below, above = (n > 0.01) & (n < 0.03), (n > 0.3) & (n < 3.0)
    # Gd = C / (n^2 + n_c^2): flat well below n_c = 0.1, n^-2 well above
    assert np.polyfit(np.log(n[below]), np.log(G[below]), 1)[0] == pytest.approx(0.0, abs=0.5)
    assert np.polyfit(np.log(n[above]), np.log(G[above]), 1)[0] == pytest.approx(-2.0, abs=0.3)


def test_a_wheel_override_converts_the_files_contact_constant_to_the_same_static_deflection(
        tmp_path):
    """The trap of a --wheel override: a file's contact_stiffness (in its own model's unit) was
    replaced by the M113A1's Table 4.3 constant. Now it is converted: tread band keeps the
    point model's N/m; the radial spring and the footprints take the constant that gives the
    same static deflection, so the vehicle stands at the same height on every model."""
    from ridsim_sym import pipeline
    from ridsim_sym.components.wheels import equivalent_contact, static_deflection
    path = tmp_path / "truck.toml"
    path.write_text('extends = "' + str(Path("examples/two-axle.toml").resolve()) + '"\n'
                    'name = "truck"\n[[models.I.stations]]\ntype = "vertical"\na = 1.2\n'
                    'b = -0.4\nwheel_mass = 60.0\ncontact_stiffness = 9.0e5\n'
                    'law = { k = 60000.0, c = 4000.0 }\n[[models.I.stations]]\n'
                    'type = "vertical"\na = -1.3\nb = -0.4\nwheel_mass = 60.0\n'
                    'contact_stiffness = 9.0e5\nlaw = { k = 60000.0, c = 4000.0 }\n')
    heights = {}
    for wheel in ("point", "tread-band", "adaptive-spring", "adaptive-footprint"):
        case = pipeline.prepare(str(path), "flat", wheel=wheel, compile_c=False)
        K = case.p[case.model.parameters.names.index("K_wheel1")]
        if wheel in ("point", "tread-band"):
            assert K == pytest.approx(9.0e5)                     # N/m stays N/m
        else:
            assert K != pytest.approx(9.0e5, rel=0.05)            # another unit: converted
        heights[wheel] = float(pipeline.equilibrium(case).q[0])
    assert max(heights.values()) - min(heights.values()) < 1e-3, heights
    # the conversion itself: the same deflection under the same load
    K, C = equivalent_contact("point", 9.0e5, 4.0e3, "adaptive-spring", 0.5, 2.0e4)
    assert static_deflection("adaptive-spring", K, 0.5, 2.0e4) == pytest.approx(2.0e4 / 9.0e5)
    assert C == pytest.approx(4.0e3)


def test_a_hull_wheels_contact_circle_is_its_wrap_radius_plus_the_tracks_face_depth():
    """face_depth: a sprocket whose pitch circle stands d/2 above flat ground, with the track's
    face d outside it, carries the contact model's force of a d/2 deflection; without the
    depth it carries nothing. R_sprocket stays the wrap radius."""
    R, depth = 0.2438, 0.035
    forces = {}
    for face in (None, depth):
        m = Model("sprocket")
        X, Y = ca.SX.sym("X"), ca.SX.sym("Y")
        c = wheel_contact(m, "sprocket", "point", ca.vertcat(X, Y), R, course("flat"),
                          stiffness=1.0e6, damping=0.0, face_depth=face)
        f = ca.Function("f", [X, Y, m.parameters.symbols], m.resolve(c.force_y))
        forces[face] = float(f(0.0, R + depth / 2, m.parameters.values()))
        assert m.parameters["R_sprocket"].default == R
    assert forces[None] == 0.0
    assert forces[depth] == pytest.approx(1.0e6 * depth / 2, rel=1e-9)
