"""Track models 1-4: terrain-deflected spans, strand laws, loads, continuity and conservation."""
import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from ridsim_sym.components import Hull, UnitLaw, VerticalStation, course
from ridsim_sym.components.track import (CATENARY_TABLE, SAG_STEP, StrandLaw, Track, TrackData,
                                         belt_tangent, deflected_span, loop_function,
                                         quadratic_strand, taut_path_excess)
from ridsim_sym.core import Model
from ridsim_sym.core.compile import compiler
from ridsim_sym.core.model import differentiable_twin, given_jacobian
from ridsim_sym.solvers import build, simulate

R6 = 0.1524
W, K_TR = 670.0, 304_147.0


def num(v):
    return np.array(ca.DM(v)).ravel()


def m113a1_tops():
    """Idler top A and sprocket top B of the unladen M113A1 (Table 3.4), hull level."""
    B, A, _ = belt_tangent(ca.DM([1.981, -0.406]), 0.2438, ca.DM([-2.005, -0.531]), 0.2222)
    return A, B


# -- spans deflected by the terrain (eqs 2.50-2.56) -----------------------------------------------

@pytest.mark.parametrize("half_span", [0.3, 0.5])
def test_span_over_a_half_round_is_within_one_percent_of_the_taut_string(half_span):
    """Ends on the ground either side of the 6" half-round: the taut string is two tangents and
    the arc between them, 2 sqrt(D^2 - r^2) + r (pi - 2 acos(r / D)). The thesis's construction
    (lines to the peak, raised onto the terrain) can only be longer; the peak it finds is the
    obstacle's top within the chord's sample spacing."""
    terrain = course("half-round-6in")
    P, Q = ca.DM([R6 - half_span, 0.0]), ca.DM([R6 + half_span, 0.0])
    samples = 16
    span = deflected_span(P, Q, terrain.height, samples)
    length, deflection, peak = num(span.length), num(span.deflection), num(span.peak)
    taut = 2 * np.sqrt(half_span ** 2 - R6 ** 2) + R6 * (np.pi - 2 * np.arccos(R6 / half_span))
    assert taut * (1 - 1e-9) <= length[0] <= taut * 1.01
    spacing = 2 * half_span / (samples + 1)
    polygon = R6 * (1 - np.cos(np.radians(1.0)))       # the course is a 2-degree polygon
    assert R6 - np.sqrt(R6 ** 2 - (spacing / 2) ** 2) + polygon + 1e-6 >= R6 - deflection[0] >= 0
    assert abs(peak[0] - R6) <= spacing / 2 + 1e-12


def test_span_above_the_terrain_is_the_chord():
    terrain = course("half-round-6in")
    P, Q = ca.DM([-1.0, 0.5]), ca.DM([1.5, 0.3])
    span = deflected_span(P, Q, terrain.height)
    length, deflection = num(span.length), num(span.deflection)
    leaving_P, leaving_Q, middle = num(span.leaving_P), num(span.leaving_Q), num(span.middle)
    chord = num(Q) - num(P)
    assert length[0] == pytest.approx(np.linalg.norm(chord), rel=1e-12)
    assert deflection[0] == 0
    assert leaving_P == pytest.approx(chord / np.linalg.norm(chord))
    assert leaving_Q == pytest.approx(-chord / np.linalg.norm(chord))
    assert middle == pytest.approx(0.5 * (num(P) + num(Q)))


# -- the upper strand (secs 4.2.2.1, App. I.2) ----------------------------------------------------

def test_quadratic_strand_against_the_level_parabola():
    """Level supports d apart, sag S: slopes -+4S/d, horizontal tension w L / (8 S / d) (eq 4.17)
    and the arc length of y = 4 S x (x - d) / d^2 by quadrature."""
    d, S = 4.0, 0.13
    arc, T_A, T_B, tan_A, tan_B = (float(v) for v in
                                   quadratic_strand(ca.DM([0, 0]), ca.DM([d, 0]), S, W))
    exact_arc = quad(lambda x: np.sqrt(1 + (4 * S * (2 * x - d) / d ** 2) ** 2), 0, d)[0]
    assert arc == pytest.approx(exact_arc, rel=1e-12)
    assert (tan_A, tan_B) == pytest.approx((-4 * S / d, 4 * S / d), rel=1e-12)
    horizontal = W * arc / (8 * S / d)
    assert T_A == pytest.approx(T_B, rel=1e-12)
    assert T_A == pytest.approx(horizontal * np.sqrt(1 + (4 * S / d) ** 2), rel=1e-12)


def test_sag_law_rises_with_decreasing_sag_and_sprocket_side_is_tighter():
    """Fig 4.4: T_avg grows as the sag shrinks; T_B (sprocket, the higher support) > T_A."""
    A, B = m113a1_tops()
    states = np.array([[float(v) for v in quadratic_strand(A, B, s, W)[:3]]
                       for s in SAG_STEP * np.arange(1, 12)])
    average = 0.5 * (states[:, 1] + states[:, 2])
    assert np.all(np.diff(average) < 0)
    assert np.all(np.diff(states[:, 0]) > 0)                     # slacker strand is longer
    assert np.all(states[:, 2] > states[:, 1])


def test_point_of_stretching_quadratic_and_catenary():
    """Independent closed form for the quadratic: a shallow parabola has L = d + 8 S^2 / (3 d)
    and T = w d^2 / (8 S), so dT/dL = K_tr at S^3 = 3 w d^3 / (128 K_tr). The thesis's stepped
    search (0.0254 m) must land within one step of it. Its stated values (Fig 4.6, App. I.2:
    T1 = 10.5 kN quadratic, 12.5 kN catenary) are not reproduced by the data it gives: with
    w = 670 N/m, d = 3.988 m, K_tr = 304 147 N/m the closed form gives 8.97 kN. The catenary's
    point is a row of Table I.1 (the 3rd: T = 10.05 a w); both laws agree that the catenary
    point lies higher."""
    A, B = m113a1_tops()
    quadratic = StrandLaw.quadratic(A, B, W, K_TR, 10_000.0)
    d = quadratic.span
    S_closed = (3 * W * d ** 3 / (128 * K_TR)) ** (1 / 3)
    assert abs(quadratic.S1 - S_closed) < SAG_STEP
    assert quadratic.T1 == pytest.approx(W * d ** 2 / (8 * S_closed), rel=0.05)
    catenary = StrandLaw.catenary(A, B, W, K_TR, 10_000.0)
    assert catenary.T1 == pytest.approx(10.05 * 0.5 * d * W, rel=1e-12)
    assert catenary.T1 > quadratic.T1
    assert quadratic.T1 == pytest.approx(10_500, rel=0.2)
    assert catenary.T1 == pytest.approx(12_500, rel=0.1)


def test_catenary_table_is_the_nondimensional_catenary():
    """Table I.1 rows: T / (a w) = cosh X / X and l / a = sinh X / X with X = a / c (eq I.22),
    to the printed precision."""
    X = CATENARY_TABLE[:, 2]
    assert CATENARY_TABLE[:, 0] == pytest.approx(np.cosh(X) / X, rel=6e-3)
    assert CATENARY_TABLE[:, 1] == pytest.approx(np.sinh(X) / X, rel=2e-3)


@pytest.mark.parametrize("law_of", [StrandLaw.quadratic, StrandLaw.catenary])
@pytest.mark.parametrize("pretension", [7_500.0, 10_000.0, 12_500.0])
def test_strand_law_starts_at_the_pretension_and_stretches_at_K_tr(law_of, pretension):
    """The initial setting gives T0 (slack or pre-stretched, configs C, B, D); the law is
    continuous at the point of stretching and has slope K_tr short of it (eqs 4.21-4.22)."""
    A, B = m113a1_tops()
    law = law_of(A, B, W, K_TR, pretension)
    tension = lambda L: float(law.tension(A, B, L)[0])
    assert tension(law.L_h0) == pytest.approx(pretension, rel=1e-9)
    assert tension(law.L_h1 + 1e-9) == pytest.approx(tension(law.L_h1 - 1e-9), rel=1e-5)
    assert (tension(law.L_h1 - 2e-3) - tension(law.L_h1 - 1e-3)) / 1e-3 == pytest.approx(K_TR)
    assert (pretension > law.T1) == (law.L_h0 < law.L_h1)


# -- the loop on the M113A1 -----------------------------------------------------------------------

def m113a1_loop_centers(wheel_y=0.3048 - 0.02, wheel1=None, shift=0.0):
    """Centres in loop order (idler, road wheels 5..1, sprocket), c.g. 0.928 m up, level,
    everything moved forward by `shift`."""
    a = [1.327, 0.654, 0.004, -0.679, -1.347]
    wheels = [[x, wheel_y] for x in a]
    if wheel1 is not None:
        wheels[0] = list(wheel1)
    centers = np.array([[-2.005, 0.928 - 0.531], *reversed(wheels), [1.981, 0.928 - 0.406]])
    centers[:, 0] += shift
    return centers


def m113a1_loop(terrain, wheel_y=0.3048 - 0.02, wheel1=None, shift=0.0):
    centers = m113a1_loop_centers(wheel_y, wheel1, shift)
    radii = [0.2222] + [0.3048] * 5 + [0.2438]
    values = loop_function(terrain, 5)(ca.DM(centers).T, ca.DM(radii))
    return float(values[0]), np.array(values[2])


def test_flat_ground_loads_follow_the_feeler_geometry():
    """On flat ground the bottom run lies on the ground: a middle wheel takes no track load,
    the front wheel takes T (cos e - 1, sin e) with e the inclination of the outer tangent to
    wheel and sprocket (closed form atan2(dy, dx) + asin((r1 - r2) / L), eq 2.14), and the
    loads on the five road wheels and two hull wheels sum to zero (internal forces)."""
    wheel_y = 0.3048 - 0.02
    _, pulls = m113a1_loop(course("flat"), wheel_y)
    assert pulls[:, 3] == pytest.approx([0, 0], abs=1e-12)                # road wheel 3
    dx, dy = 1.981 - 1.327, 0.928 - 0.406 - wheel_y
    e = np.arctan2(dy, dx) + np.arcsin((0.3048 - 0.2438) / np.hypot(dx, dy))
    assert pulls[:, 5] == pytest.approx([np.cos(e) - 1, np.sin(e)], abs=1e-12)
    assert pulls.sum(axis=1) == pytest.approx([0, 0], abs=1e-12)


def test_loop_length_and_loads_are_continuous_as_the_vehicle_meets_the_obstacle():
    """The whole layout moved over the 6" half-round at a fixed height, so the front feeler and
    then road wheel 1 (pressed 2 cm into the ground) reach it. The loop length and the front
    wheel's track load change fast where a span end climbs the obstacle's vertical flank, but
    they are continuous: refining the step tenfold around the largest change shrinks it at least
    threefold (a jump would stay)."""
    terrain = course("half-round-6in")

    def largest_changes(shifts):
        results = [m113a1_loop(terrain, shift=s) for s in shifts]
        L = np.array([r[0] for r in results])
        pulls = np.array([r[1][:, 5] for r in results])
        return np.abs(np.diff(L)), np.linalg.norm(np.diff(pulls, axis=0), axis=1)

    coarse = np.arange(-2.4, -0.9, 0.002)
    dL, dpull = largest_changes(coarse)
    assert dL.max() > 1e-3                                     # the obstacle is felt
    for changes in (dL, dpull):
        worst = coarse[np.argmax(changes)]
        fine = largest_changes(np.arange(worst - 0.002, worst + 0.004, 0.0002))
        refined = fine[0] if changes is dL else fine[1]
        assert refined.max() < changes.max() / 3


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("bridging", [False, True])
def test_loop_on_the_c_surface_equals_the_look_up_and_so_does_its_jacobian(bridging):
    """The loop the integrators run (terrain from the C surface, its Jacobian by the chain
    rule through placeholder heights) against the look-up version and CasADi's AD of it, with
    wheels on, in and above the 6" half-round."""
    terrain = course("half-round-6in")
    f = loop_function(terrain, 5, bridging=bridging)
    twin = differentiable_twin(f)
    rows, cols, value_and_jacobian = given_jacobian(f)
    C, R = ca.SX.sym("C", 2, 7), ca.SX.sym("R", 7)
    out = twin(C, R)
    ad = ca.Function("ad", [C, R], [ca.jacobian(ca.vertcat(*[ca.vec(o) for o in out]),
                                                ca.vec(C))])
    radii = [0.2222] + [0.3048] * 5 + [0.2438]
    rng = np.random.default_rng(2)
    for shift in np.linspace(-1.6, 1.6, 12):
        loop = m113a1_loop_centers(wheel1=[1.327, 0.3048 + rng.uniform(-0.03, 0.18)],
                                   shift=shift)
        loop[1:6, 1] += rng.uniform(-0.02, 0.02, 5)
        centers = ca.DM(loop).T
        ours, theirs = f(centers, radii), twin(centers, radii)
        for a, b in zip(ours, theirs):
            np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-12)
        D = np.array(value_and_jacobian(centers, radii)[-1])
        reference = np.array(ad(centers, radii))
        assert np.isfinite(reference).all()
        np.testing.assert_allclose(D, reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("road_wheels", [5, 6])
@pytest.mark.parametrize("bridging", [False, True])
def test_c_loop_equals_the_formulas_and_so_does_its_jacobian(road_wheels, bridging):
    """track_loop.c against the CasADi formulas it replaces (the loop on the C surface, its
    Jacobian by the chain rule through placeholder heights), values and Jacobian to 1e-11,
    in the formulas' sparsity: on flat ground (every span on the ground), over the 6" and 8"
    half-rounds (feelers and spans lifted, wheels in and above them) and along LETE48, the
    M113A1's layout and a six-wheel one."""
    from ridsim_sym.components.terrain import run_time_surface
    from ridsim_sym.components.track import _loop_kernel, _loop_on_kernel
    n = road_wheels + 2
    C, R = ca.SX.sym("C", 2, n), ca.SX.sym("R", n)
    rng = np.random.default_rng(road_wheels)
    radii = [0.2222] + [0.3048] * road_wheels + [0.2438]
    for name, shifts in (("flat", [0.0]), ("half-round-6in", np.linspace(-1.6, 1.6, 9)),
                         ("half-round-8in", np.linspace(-1.6, 1.6, 9)),
                         ("lete48", np.linspace(5.0, 60.0, 9))):
        course(name).install()
        fast, D = _loop_on_kernel(C, R, run_time_surface(), 16, bridging)
        formulas = ca.Function("formulas", [C, R], [*fast, D])
        values = _loop_kernel(n, 16, bridging)
        with_jacobian = _loop_kernel(n, 16, bridging, D.sparsity())
        assert values is not None and with_jacobian is not None
        for shift in shifts:
            # the M113A1's stations, or six 0.62 m apart (no two wheels overlap: the belt
            # of overlapping wheels is not defined, and both give NaN)
            front, rear, idler, sprocket = ((1.327, -1.347, -2.005, 1.981) if road_wheels == 5
                                            else (1.4, -1.7, -2.4, 2.05))
            xs = np.linspace(front, rear, road_wheels) + shift
            wheels = np.column_stack([xs, 0.3048 - 0.02 + (shift != 0) * rng.uniform(
                -0.03, 0.15, road_wheels)])
            loop = np.array([[idler + shift, 0.397], *wheels[::-1], [sprocket + shift, 0.522]])
            centers = ca.DM(loop).T
            reference = formulas(centers, radii)
            for ours in (values(centers, radii), with_jacobian(centers, radii)):
                for a, b in zip(ours, reference):
                    assert a.sparsity() == b.sparsity()
                    scale = max(1.0, float(np.abs(np.array(b)).max()))
                    np.testing.assert_allclose(np.array(a), np.array(b), rtol=0,
                                               atol=1e-11 * scale)
            assert len(reference) == 12 and float(ca.mmax(ca.fabs(reference[-1]))) > 0


@pytest.mark.parametrize("height", [-1.0, 10.0])
def test_loop_is_finite_for_a_wheel_deep_in_or_far_above_the_terrain(height):
    L, pulls = m113a1_loop(course("half-round-6in"), wheel1=(0.1, height))
    assert np.isfinite(L) and np.all(np.isfinite(pulls))


# -- conservation and the vehicle ---------------------------------------------------------------

def lifted_track_model(rests_on_wheels=False):
    """Hull with two sprung road wheels, sprocket and idler, track model 1, all 2 m above flat
    ground, no gravity and no damping: an isolated elastic system. With `rests_on_wheels` the
    wheels stand 0.2 m higher, their tops above the span from sprocket to idler, and the belt
    runs over them."""
    m = Model("track_in_the_air")
    hull = Hull(m, 3000.0, 5000.0, y_cg0=3.0, x_cg0=0.0)
    rest = 3.0 - (0.4 if rests_on_wheels else 0.6)
    wheels = [VerticalStation(hull, i, a, -0.3, rest, 100.0, UnitLaw(k=1.0e5)).wheels[0]
              for i, a in ((1, 0.8), (2, -0.8))]
    Track(m, "1", (hull.point(1.9, -0.4), 0.24), (hull.point(-1.9, -0.5), 0.22),
          [(w.center, 0.3) for w in wheels], course("flat"),
          TrackData(rests_on_wheels=rests_on_wheels))
    return m


@pytest.mark.parametrize("rests_on_wheels", [False, True])
def test_track_model_1_off_the_ground_conserves_energy(rests_on_wheels):
    """Belt stretched 5 mm beyond L0 (T = T0 + K_tr max(L - L0, 0) is a potential); the wheels
    start displaced. IDAS at rtol 1e-9 keeps the energy to 1e-6 of its swing. Over wheels that
    lift the strand the loop is L + lift and the strand's pull acts at the taut path's points,
    so it stays a potential. (On CasADi's VM: a model of its own, whose compile would cost ten
    times its run.)"""
    model = build(lifted_track_model(rests_on_wheels), compile_c=False)
    names = model.parameters.names
    q0 = np.array([0.0, 0.0, -0.03, 0.02])
    loop = model.output_names.index("track_loop_length")
    outputs = model.functions["outputs"]
    p = model.p({"g": 0.0})
    p[names.index("L0_track")] = float(outputs(0, q0, 0 * q0, 0 * q0, p)[loop]) - 0.005
    result = simulate(model, p, q0, 1.0, rtol=1e-9, atol=1e-11, dt_out=0.005)
    assert result["track_tension"].max() > 10_000 + 0.004 * K_TR      # the belt is stretched
    energy = model.functions["energy"]
    E = np.array([float(energy(t, q, qd, p)) for t, q, qd in zip(result.t, result.q, result.qd)])
    potential = np.array([float(energy(t, q, 0 * qd, p))
                          for t, q, qd in zip(result.t, result.q, result.qd)])
    assert np.ptp(result["y_w1"]) > 0.01
    assert np.ptp(E) < 1e-6 * np.max(E - potential)        # drift against the kinetic swing
    if rests_on_wheels:
        assert result["track_strand_lift"].min() > 0.01    # the belt runs over the wheels
    else:
        assert "track_strand_lift" not in model.output_names


def test_strand_lift_is_the_taut_path_over_the_points_that_rise_above_the_span():
    """The lift (the upper hull's length from B to A minus |AB|) against closed forms: one point
    at height d over the middle of a 2 m span, 2 sqrt(1 + d^2) - 2, and its gradient, the unit
    pulls of the two chords; a point below the span, or under the chords of a higher one, is
    not on the path and takes no force; the lift is the same turned and moved, so its gradient
    sums to zero (the strand's forces balance)."""
    lift = taut_path_excess(3)
    for d in (0.05, 0.3):
        value, gradient = (np.array(v) for v in lift(np.array([[2.0, 1.0, 0.0], [0.0, d, 0.0]])))
        chord = np.hypot(1.0, d)
        assert value == pytest.approx(2 * chord - 2, rel=1e-14)
        assert gradient[:, 1] == pytest.approx([0.0, 2 * d / chord], rel=1e-12)
        assert gradient[:, 0] == pytest.approx([1 / chord - 1, -d / chord], rel=1e-12)
    value, gradient = (np.array(v) for v in lift(np.array([[2.0, 1.0, 0.0], [0.0, -0.1, 0.0]])))
    assert value == 0 and not gradient.any()
    five = taut_path_excess(5)
    points = np.array([[4.0, 3.0, 2.0, 1.0, 0.0], [0.0, 0.2, 0.5, 0.2, 0.0]])
    value, gradient = (np.array(v) for v in five(points))
    assert value == pytest.approx(2 * np.hypot(2.0, 0.5) - 4, rel=1e-14)
    assert not gradient[:, [1, 3]].any()                    # under the chords to the top
    turn = 0.4
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    moved = rotation @ points + np.array([[3.0], [-1.0]])
    assert float(five(moved)[0]) == pytest.approx(value.item(), rel=1e-12)
    assert np.abs(gradient.sum(axis=1)).max() < 1e-14
    # a point joining the path does so collinear with its neighbours: no jump in the lift
    below, above = points.copy(), points.copy()           # point 1 on the chord from B to the top
    below[1, 1] = above[1, 1] = 0.25
    below[1, 1] -= 1e-9
    above[1, 1] += 1e-9
    assert abs(float(five(above)[0]) - float(five(below)[0])) < 1e-8


def test_vehicle_track_model_4_springs_are_linear_between_wheels():
    """Model 4 on flat ground: with the road wheels lined up there is no track load; a wheel
    displaced by dy feels k_t dy from each neighbour spring (eq I.26)."""
    m = Model("vehdyn")
    hull = Hull(m, 3000.0, 5000.0, y_cg0=3.0, x_cg0=0.0)
    wheels = [VerticalStation(hull, i, a, -0.3, 3.0 - 0.6, 100.0, UnitLaw(k=1.0e5)).wheels[0]
              for i, a in ((1, 0.7), (2, 0.0), (3, -0.7))]
    Track(m, "4", (hull.point(1.9, -0.4), 0.24), (hull.point(-1.9, -0.5), 0.22),
          [(w.center, 0.3) for w in wheels], course("flat"), TrackData())
    model = build(m, compile_c=False)          # two evaluations: not worth a compile
    p = model.p()
    index = model.output_names.index
    outputs = model.functions["outputs"]
    y = lambda q: np.array(outputs(0, q, 0 * q, 0 * q, p)).ravel()
    level = y(np.zeros(5))
    assert level[index("track_Fy_wheel2")] == 0
    dy = 0.01
    moved = y(np.array([0, 0, 0, dy, 0]))
    k = TrackData().wheel_spring
    assert moved[index("track_Fy_wheel2")] == pytest.approx(-2 * k * dy)
    assert moved[index("track_Fy_wheel1")] == pytest.approx(k * dy)


@pytest.mark.parametrize("track", ["1", "2", "3", "4"])
def test_every_track_model_carries_the_m113_over_the_obstacle(track, monkeypatch):
    """1 s of the 6" run at 14.3 km/h with the track fitted: the static state holds the initial
    setting (T0 = 10 kN), the obstacle under the front feeler and wheel 1 stretches the belt
    (models 1-3) or loads the front feeler spring (model 4). At rest the track loads on the seven
    wheels cancel (models 1, 4); with the improved bridging (2, 3) a middle wheel is held up."""
    from ridsim_sym import pipeline
    monkeypatch.setenv("RIDSIM_COMPILE", "0")       # a model per track model: the VM, no gcc
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="I", wheel="point", track=track,
                            speed_kmh=14.3)
    result, settled, _, metrics = pipeline.run(case, 1.0)
    assert settled.residual < 1e-6 and result.status == "ok"
    names = ["sprocket", *(f"wheel{i}" for i in range(1, 6)), "idler"]
    total_y = sum(result[f"track_Fy_{name}"] for name in names)[0]
    if track in ("1", "4"):
        assert abs(total_y) < 1e-6 * 10_000
    else:       # the ground carries the bridging support of the wheels it lies under
        assert result["track_Fy_wheel3"][0] > 100
    if track == "4":
        assert result["track_front_feeler_tension"].max() > 1_000
    else:
        assert result["track_tension"][0] == pytest.approx(10_000, rel=1e-6)
        assert result["track_tension"].max() > 15_000
    assert 0.1 < metrics["seat_peak_g"] < 5.0


def test_improved_bridging_supports_a_middle_wheel_on_flat_ground():
    """Sec 4.2.2.3: with the bottom run on the ground, the spans either side of a road wheel
    pull it along the tangents from their middle points (Fig 2.17). Road wheel 3 pressed 2 cm
    in: its upward pull per unit tension is the sum of sin(e) of the two tangents, each from the
    ground point half-way to the neighbour, e = asin(R / r) - atan(h / dx) with r, h, dx the
    distance, height and run from the wheel centre to that point (closed form)."""
    wheel_y = 0.3048 - 0.02
    m113 = lambda bridging: loop_function(course("flat"), 5, bridging=bridging)
    a = [1.327, 0.654, 0.004, -0.679, -1.347]
    centers = ca.DM([[-2.005, 0.928 - 0.531], *[[x, wheel_y] for x in reversed(a)],
                     [1.981, 0.928 - 0.406]]).T
    radii = ca.DM([0.2222] + [0.3048] * 5 + [0.2438])
    plain, bridged = (np.array(m113(b)(centers, radii)[2])[:, 3] for b in (False, True))
    assert plain == pytest.approx([0, 0], abs=1e-12)
    expected = 0.0
    for neighbour in (a[1], a[3]):
        dx, h = abs(neighbour - a[2]) / 2, wheel_y
        r = np.hypot(dx, h)
        expected += np.sin(np.arcsin(0.3048 / r) - np.arctan2(h, dx))
    assert bridged[1] == pytest.approx(expected, rel=1e-9)
    assert 0.01 < bridged[1] < 0.2                            # "a little support"


def test_only_hull_wheels_outside_the_road_wheels_can_touch_the_terrain():
    from ridsim_sym.components.track import touches_terrain
    road = [1.327, 0.654, 0.004, -0.679, -1.347]
    assert touches_terrain(1.981, road) and touches_terrain(-2.005, road)   # sprocket, idler
    assert not touches_terrain(0.3, road)                                   # a support roller


def test_m113a1_strand_over_the_road_wheels_stretches_the_belt_by_their_lift(tmp_path):
    """`[track] rests_on_wheels`: at rest the M113A1's road wheel tops lie below the span from
    sprocket to idler, so the static state and the modes are the file's to the bit; with road
    wheel 3 swung up into the strand (its arm 0.6 rad up, the belt stretched: L_h below L_h1)
    the belt takes up the path's lift: its tension exceeds the file's by K_tr times the lift."""
    from ridsim_sym import pipeline
    from ridsim_sym.vehicles import vehicle_path
    overlay = tmp_path / "strand.toml"
    overlay.write_text(f'extends = "{vehicle_path("m113a1-B")}"\nname = "strand"\n'
                       '[track]\nrests_on_wheels = true\n')
    cases = [pipeline.prepare(str(v), "flat", compile_c=False) for v in ("m113a1-B", overlay)]
    (file_q, file_f), (strand_q, strand_f) = [
        (pipeline.equilibrium(c).q, pipeline.modes(c)[1].f_hz) for c in cases]
    assert np.array_equal(file_q, strand_q) and np.array_equal(file_f, strand_f)
    q = file_q.copy()
    q[cases[0].model.coordinate_names.index("theta_w3")] -= 0.6         # the arm swung up

    def outputs(case):
        values = case.model.functions["outputs"](0, q, 0 * q, 0 * q, case.p)
        return dict(zip(case.model.output_names, np.array(values).ravel()))
    file, strand = outputs(cases[0]), outputs(cases[1])
    law = cases[1].vehicle.spec["track_spec"]["strand_law"]["point_of_stretching"]
    assert strand["track_hanging_length"] < law["L_h1_m"]               # stretched
    assert strand["track_strand_lift"] > 0.003
    assert strand["track_tension"] - file["track_tension"] == pytest.approx(
        K_TR * strand["track_strand_lift"], rel=1e-9)


@pytest.mark.parametrize("law_of, within", [(StrandLaw.quadratic, 0.12),
                                             (StrandLaw.catenary, 0.30)])
def test_a_strand_lying_on_supports_is_the_free_strand_with_its_weight_scaled(law_of, within):
    """The premise of TrackData.strand_supports: a parabolic strand of horizontal tension H is
    longer than its chords by w^2 sum l_i^3 / (24 H^2), so at one tension its slack, and the
    inverse of its stiffness dT/dL_h, go as w^2 times the spans' cubes. At 4 kN, where both
    strands are slack (the lighter one's point of stretching is lower: 4.9 kN against 8.9 kN),
    a strand with its weight scaled by s = 0.405 (lying on road wheels 3 and 4) is 1/s^2 = 6.1
    times as stiff, within what each law departs from a parabola: 12 % for the quadratic law
    (eq 4.18 fits its sag through three points), 30 % for the catenary (Table I.1 interpolated
    linearly, so its slope is a chord's)."""
    A, B = m113a1_tops()
    stiffness = []
    for scale in (1.0, 0.405):
        law = law_of(A, B, W * scale, K_TR, 4000.0)
        assert law.L_h0 > law.L_h1                     # slack
        tension = lambda L: float(law.tension(A, B, L)[0])
        step = 1e-5
        stiffness.append((tension(law.L_h0 - step) - tension(law.L_h0 + step)) / (2 * step))
    assert stiffness[1] / stiffness[0] == pytest.approx(1 / 0.405 ** 2, rel=within)


def test_m113a1_strand_supports_carry_its_weight_and_keep_the_frequencies(tmp_path):
    """The M113A1's strand on road wheels 3 and 4 (Fig 4.5). Slack (pre-tension 3 kN), the
    sprocket and idler carry the end spans' weight and the two wheels the rest: together the
    strand's weight as without supports, within 6 % of it (without the wheels' share 60 %
    would be missing; the scaled weight's end loads, w s L_h, differ from the end spans' half
    lengths by 2 %, and the settled state moves with the loads). At config C's 7.5 kN the supported
    strand is stretched (its point of stretching is lower), and the undamped frequencies
    (Table 5.3's secant) move by under 1 %."""
    from ridsim_sym import pipeline
    from ridsim_sym.vehicles import vehicle_path

    def vehicle(text, name):
        path = tmp_path / f"{name}.toml"
        path.write_text(f'extends = "{vehicle_path("m113a1-C")}"\nname = "{name}"\n[track]\n'
                        + text)
        return pipeline.prepare(str(path), "flat", compile_c=False)

    def loads(case):
        q = pipeline.equilibrium(case).q
        values = case.model.functions["outputs"](0, q, 0 * q, 0 * q, case.p)
        out = dict(zip(case.model.output_names, np.array(values).ravel()))
        return {n: out[f"track_Fy_{n}"] for n in ("sprocket", "idler", "wheel3", "wheel4")}
    free, supported = (loads(vehicle(f"pretension = 4000.0\n{text}", name)) for name, text in
                       (("free", ""), ("supported", "strand_supports = [3, 4]\n")))
    strand = W * vehicle("", "plain").vehicle.spec["track_spec"]["strand_law"]["span_d_m"]
    assert -sum(supported[n] - free[n] for n in ("wheel3", "wheel4")) > 0.5 * strand
    assert abs(sum(supported[n] - free[n] for n in supported)) < 0.06 * strand
    frequencies = [pipeline.modes(vehicle(text, name), stiffness="secant")[1].f_hz
                   for name, text in (("c", ""), ("c_supported", "strand_supports = [3, 4]\n"))]
    assert np.max(np.abs(frequencies[1] / frequencies[0] - 1)) < 0.01


@pytest.mark.parametrize("track", ["1", "4"])
def test_track_models_without_a_hanging_strand_take_no_supports(tmp_path, track):
    """Model 1's belt has no sag and model 4 no belt: strand_supports changes neither, and
    rests_on_wheels not model 4, so one vehicle file with both runs every MODEL and track
    model (`validate`, the bands' forms). Their static states and frequencies are the file's
    to the bit (at rest no wheel rises above AB, so model 1's lift is 0 there too)."""
    from ridsim_sym import pipeline
    from ridsim_sym.vehicles import vehicle_path
    overlay = tmp_path / "both.toml"
    overlay.write_text(f'extends = "{vehicle_path("m113a1-C")}"\nname = "both"\n[track]\n'
                       'strand_supports = [3, 4]\nrests_on_wheels = true\n')
    states = []
    for vehicle in ("m113a1-C", overlay):
        case = pipeline.prepare(str(vehicle), "flat", track=track, compile_c=False)
        states.append((pipeline.equilibrium(case).q, pipeline.modes(case)[1].f_hz))
    assert np.array_equal(states[0][0], states[1][0])
    assert np.array_equal(states[0][1], states[1][1])
