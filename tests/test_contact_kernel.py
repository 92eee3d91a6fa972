"""The contact kernel: filleted terrain, the contact forces against an independent numpy
derivation of the thesis's equations, their continuity over terrain vertices, and the
Jacobians the integrators use (each contact's own, chained by the kernel) against CasADi's AD of
the same graph."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym.components import WHEEL_MODELS, course
from ridsim_sym.components.terrain import FILLET, Profile
from ridsim_sym.components.wheels import (DAMPING_LAWS, RADIAL_KERNEL, ROAD_WHEEL, _ray_kernel,
                                          contact_function, ray_angles, ray_kernel_available,
                                          ray_values)
from ridsim_sym.core.model import differentiable_twin, given_jacobian, inlinable

R = 0.3048
K, C = ROAD_WHEEL["adaptive-spring"]


def surface(profile, x):
    return [np.array(v).ravel() for v in profile.surface(ca.DM(np.atleast_1d(x)[None, :]))]


@pytest.mark.parametrize("name", ["half-round-6in", "lete48", "sine"])
def test_filleted_terrain_is_the_polyline_away_from_its_vertices_and_c1_at_them(name):
    profile = course(name)
    x = np.linspace(profile.x[0] - 1, profile.x[-1] + 1, 40001)
    h, s, kappa = surface(profile, x)
    vertices = np.concatenate([profile.x])
    far = np.min(np.abs(x[:, None] - vertices[None, :]), axis=1) > FILLET
    np.testing.assert_allclose(h[far], np.interp(x[far], profile.x, profile.y), atol=1e-12)
    # slope and curvature are the derivatives of height and slope (central differences)
    e = 1e-7
    hp, sp, _ = surface(profile, x + e)
    hm, sm, _ = surface(profile, x - e)
    smooth = np.abs(kappa) * e < 1e-3 * (1 + np.abs(s))
    np.testing.assert_allclose((hp - hm)[smooth] / (2 * e), s[smooth], atol=1e-6)
    # the slope is continuous: no step larger than curvature times the spacing allows
    fine = np.linspace(-0.05, 0.4, 450001)
    _, s_fine, k_fine = surface(profile, fine)
    bound = np.maximum(np.abs(k_fine[1:]), np.abs(k_fine[:-1])) * np.diff(fine)
    assert np.all(np.abs(np.diff(s_fine)) <= bound * (1 + 1e-6) + 1e-12)


needs_compiler = pytest.mark.skipif(not ray_kernel_available(), reason="no C compiler")


@needs_compiler
@pytest.mark.parametrize("name", ["half-round-6in", "lete48", "sine", "dense"])
def test_c_ray_kernel_gives_casadis_rays(name):
    """The C kernel (one search, then a walk along the sorted rays) against CasADi's look-up
    ray by ray: centres before, on and after the course, on a profile denser than the rays
    (the walk crosses many pieces between two rays), a negative radius (rays unsorted) and NaN."""
    if name == "dense":
        x = np.linspace(0, 3, 20001)
        profile = Profile("dense", x, 0.05 * np.sin(40 * x) * np.sin(3 * x), 1e-3)
    else:
        profile = course(name)
    psi = ray_angles(2.0, 88.0)
    kernel = _ray_kernel(psi)
    profile.install()
    rng = np.random.default_rng(3)
    cases = [([rng.uniform(profile.x[0] - 1.5, profile.x[-1] + 1.5), rng.uniform(0, 0.5)],
              rng.normal(size=2), rng.uniform(0.1, 0.6)) for _ in range(200)]
    cases += [([profile.x[0], 0.2], [3.0, 0.1], -0.3), ([float(profile.x[-1]), 0.2], [1, 0], 0.3)]
    for center, velocity, radius in cases:
        ours = [np.array(v) for v in kernel(center, velocity, radius)]
        theirs = [np.array(v) for v in ray_values(profile, ca.DM(center), ca.DM(velocity),
                                                  radius, 2.0, 88.0, kernel=False)]
        for a, b in zip(ours, theirs):     # the reference's G + x s / 2 form rounds a little
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * (1 + np.abs(b).max()))
    nan = [np.array(v) for v in kernel([np.nan, 0.2], [1, 0], 0.3)]
    assert all(np.isnan(v).all() for v in nan[:4])


@needs_compiler
@pytest.mark.parametrize("law", DAMPING_LAWS)
@pytest.mark.parametrize("kind", ["ideal-spring", "adaptive-spring"])
@pytest.mark.parametrize("name", ["half-round-6in", "lete48"])
def test_c_radial_kernel_gives_the_casadi_formulas(kind, name, law):
    """rim_radial.c, what the right-hand side calls, against the CasADi formulas on CasADi's
    rays (the differentiable twin) at random centres: pressed in, touching at one ray, lifted
    clear (no ray inside: the patch-end formulas' degenerate branch) and off the course's ends.
    All six outputs, the patch angles included, for both damping laws."""
    profile = course(name)
    f = contact_function(kind, profile, 2.0, law)
    twin = differentiable_twin(f)
    rng = np.random.default_rng(5)
    pressed = 0
    for _ in range(300):
        X = rng.uniform(profile.x[0] - 1.0, profile.x[-1] + 1.0)
        Y = float(surface(profile, X)[0][0]) + R - rng.uniform(-0.05, 0.08)
        V = rng.normal(size=2) * [4, 0.4]
        ours = np.array([float(v) for v in f([X, Y], V, K, C, R)])
        theirs = np.array([float(v) for v in twin([X, Y], V, K, C, R)])
        np.testing.assert_allclose(ours, theirs, rtol=1e-11, atol=1e-9)
        pressed += ours[5] == 1
    assert 100 < pressed < 300


def reference_adaptive_spring(profile, X, Y, Vx, Vy, kind="adaptive-spring", step_deg=2.0,
                              law="patch-deflection"):
    """Eqs 2.24, 2.28-2.30 and 4.2-4.5 written again in numpy, ray by ray, on the same surface
    (heights and slopes from profile.surface); the patch ends by the circle-chord
    intersection (eqs 2.37-2.38), their rate by central differences of the same construction.
    The damping's rate: the chord patch's deflection rate R sin(a) a', or (terrain-midpoint)
    eq 2.29's (Vx tan g - Vy) cos g, g the slope under the chord's mid-point."""
    psi = np.radians(step_deg) * np.arange(-45, 46)

    def geometry(X, Y):
        x = X + R * np.sin(psi)
        h, s, _ = surface(profile, x)
        y = h - (Y - R * np.cos(psi))
        if y.max() < 0:
            return None
        ends = []
        for order in (np.arange(psi.size), np.arange(psi.size)[::-1]):
            inside = order[y[order] >= 0]
            last = np.flatnonzero(np.isin(order, inside)).max()
            k = order[last]
            if last == psi.size - 1 or y[order[last + 1]] >= 0:
                ends.append(psi[k])
                continue
            j = order[last + 1]
            A = np.array([x[k] - X, h[k] - Y])
            d = np.array([x[j] - x[k], h[j] - h[k]])
            a, b, c = d @ d, 2 * d @ A, A @ A - R ** 2
            t = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
            point = A + t * d
            ends.append(np.arctan2(point[0], -point[1]))
        front, rear = ends
        return front, rear, y, s

    front, rear, y, s = geometry(X, Y)
    alpha, mid = 0.5 * (front - rear), 0.5 * (front + rear)
    elastic = 2 * K * R * (np.sin(alpha) - alpha * np.cos(alpha))
    if kind == "adaptive-spring":
        gamma = np.arctan(s)
        actual = np.minimum(np.maximum(y, 0) * np.cos(gamma)
                            / np.maximum(np.cos(psi - gamma), 0.1), R)
        ideal = R - R * np.cos(alpha) / np.cos(psi - mid)
        inside = (psi >= rear) & (psi <= front)
        elastic += K * np.radians(step_deg) * np.sum(((actual - ideal) * np.cos(psi - mid))[inside])
    if law == "terrain-midpoint":
        x_mid = X + 0.5 * R * (np.sin(front) + np.sin(rear))
        gamma = np.arctan(surface(profile, x_mid)[1][0])
        rate = (Vx * np.tan(gamma) - Vy) * np.cos(gamma)
    else:
        dt = 1e-7
        later, earlier = geometry(X + Vx * dt, Y + Vy * dt), geometry(X - Vx * dt, Y - Vy * dt)
        alpha_rate = (0.5 * (later[0] - later[1]) - 0.5 * (earlier[0] - earlier[1])) / (2 * dt)
        rate = R * np.sin(alpha) * alpha_rate
    force = max(elastic + C * rate, 0.0)
    return np.array([-force * np.sin(mid), force * np.cos(mid)])


@pytest.mark.parametrize("kind", ["ideal-spring", "adaptive-spring"])
@pytest.mark.parametrize("name, points", [
    ("half-round-6in", [(-0.33, R - 0.012), (-0.2, R - 0.004), (0.0, 0.08 + R - 0.01),
                        (0.15, 0.1524 + R - 0.015), (0.33, 0.05 + R - 0.01)]),
    ("lete48", [(5.17, None), (12.4, None), (33.01, None)]),
])
@pytest.mark.parametrize("law", DAMPING_LAWS)
def test_continuous_spring_forces_equal_an_independent_derivation(kind, name, points, law):
    profile = course(name)
    f = contact_function(kind, profile, 2.0, law)
    for X, Y in points:
        if Y is None:                                   # 15 mm into the terrain under the centre
            Y = float(surface(profile, X)[0][0]) + R - 0.015
        ours = np.array([float(v) for v in f([X, Y], [4.0, 0.05], K, C, R)[:2]])
        theirs = reference_adaptive_spring(profile, X, Y, 4.0, 0.05, kind, law=law)
        # the damping term's rate: central differences of 1e-7 s in the reference
        np.testing.assert_allclose(ours, theirs, rtol=1e-7, atol=1e-3)


@pytest.mark.parametrize("kind", ["ideal-spring", "adaptive-spring"])
def test_the_two_damping_laws_agree_on_a_straight_patch(kind):
    """On one straight stretch (flat ground, and a 1:4 ramp with the patch wholly on it) the
    chord patch's deflection rate is eq 2.29's terrain-imposed rate: both laws give one force,
    C (Vx sin g - Vy cos g) above the elastic one along the patch's normal."""
    ramp = Profile("ramp", np.array([-5.0, 0.0, 5.0]), np.array([0.0, 0.0, 1.25]), 0.01)
    for profile, X, Y in ((course("flat"), 2.0, R - 0.02), (ramp, 2.5, 0.625 + R / np.cos(
            np.arctan(0.25)) - 0.02)):
        elastic = np.array([float(v) for v in contact_function(kind, profile)(
            [X, Y], [0.0, 0.0], K, C, R)[:2]])
        gamma = np.arctan(float(surface(profile, X)[1][0]))
        for V in ([4.0, 0.0], [8.0, -0.3], [1.0, 0.6]):
            rate = V[0] * np.sin(gamma) - V[1] * np.cos(gamma)
            expected = elastic + C * rate * np.array([-np.sin(gamma), np.cos(gamma)])
            for law in DAMPING_LAWS:
                force = np.array([float(v) for v in contact_function(kind, profile, 2.0, law)(
                    [X, Y], V, K, C, R)[:2]])
                np.testing.assert_allclose(force, expected, rtol=1e-6, atol=1e-6 * C)


def test_where_a_second_patch_appears_only_the_chord_rate_law_jumps_with_speed():
    """A wheel on flat ground rolling (no vertical motion) up to the 6" half-round, at a fixed
    height, in 0.1 mm steps: where its rim first touches the obstacle ahead, the chord from the
    ground patch's rear to the obstacle's contact jumps, and the new front end then moves along
    the rim at a rate without bound (a grazing circle-line intersection). The chord-rate law's
    damping C R sin(a) a' there is hundreds of kN, in proportion to the speed. Eq 2.29's rate at
    the patch's mid-point, still over the flat ground between the patches, stays Xdot sin 0 -
    0 = 0: that law's force does what the elastic force does at any speed (the adaptive
    correction's own step where a patch appears, about 1 kN here, is the rays' resolution)."""
    profile = course("half-round-6in")
    Y = R - 0.0254
    xs = np.arange(-0.25, -0.15, 1e-4)         # the obstacle begins at x = 0
    jumps = {}
    for law in DAMPING_LAWS:
        f = contact_function("adaptive-spring", profile, 2.0, law).map(xs.size)
        for speed in (0.0, 4.0, 8.0):
            fy = np.array(f(np.vstack([xs, Y * np.ones(xs.size)]),
                            np.vstack([speed * np.ones(xs.size), np.zeros(xs.size)]),
                            K, C, R)[1]).ravel()
            jumps[law, speed] = np.abs(np.diff(fy)).max()
    elastic = jumps["terrain-midpoint", 0.0]
    assert 100 < elastic < 2e3 and jumps["patch-deflection", 0.0] == elastic
    assert jumps["terrain-midpoint", 4.0] == elastic == jumps["terrain-midpoint", 8.0]
    assert jumps["patch-deflection", 4.0] > 1e5
    assert jumps["patch-deflection", 8.0] == pytest.approx(2 * jumps["patch-deflection", 4.0],
                                                           rel=0.02)


@pytest.mark.parametrize("kind, law", [(k, "patch-deflection") for k in WHEEL_MODELS
                                        if k != "point"]
                         + [(k, "terrain-midpoint") for k in RADIAL_KERNEL])
@pytest.mark.parametrize("name", ["half-round-6in", "lete48"])
def test_each_contacts_own_jacobian_equals_casadis_ad_of_its_graph(kind, name, law):
    profile = course(name)
    f = contact_function(kind, profile, 2.0, law)
    rows, cols, value_and_jacobian = given_jacobian(f)
    assert rows == (0, 1) and cols == (0, 1)
    center, velocity = ca.SX.sym("c", 2), ca.SX.sym("v", 2)
    out = inlinable(f)(center, velocity, K, C, R)
    ad = ca.Function("ad", [center, velocity], [ca.jacobian(ca.vertcat(out[0], out[1]),
                                                            ca.vertcat(center, velocity))])
    rng = np.random.default_rng(1)
    x0 = {"half-round-6in": -0.4, "lete48": 10.0}[name]
    checked = 0
    for X in x0 + rng.uniform(0, 0.9, 40):
        Y = float(surface(profile, X)[0][0]) + R - rng.uniform(0.0, 0.03)
        V = [rng.uniform(1, 8), rng.uniform(-0.5, 0.5)]
        D = np.array(value_and_jacobian([X, Y], V, K, C, R)[-1])
        reference = np.array(ad([X, Y], V))
        np.testing.assert_allclose(D, reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())
        checked += np.abs(reference).max() > 0
    assert checked > 30                                  # in contact, not trivially zero


@pytest.mark.parametrize("name, x_range", [("half-round-6in", (-0.45, 0.45)),
                                           ("lete48", (20.0, 20.9))])
def test_adaptive_spring_force_has_no_jump_at_the_terrain_vertices(name, x_range):
    """The wheel slides through the terrain at a fixed height in 0.1 mm steps. A jump shows as a
    second difference of the order of the jump; a continuous force with kinks (a ray entering
    the terrain, the patch end crossing a ray) as one of the order of the kink times the step.
    Without the fillet, eq 4.4's slope of the segment under each rim point jumped by 13 N on
    the half-round and up to 300 N on LETE48. What remains is the rays' own resolution: a
    terrain point can press into the rim between two rays (2 deg apart) before a ray sees it,
    at most R (1 - cos 1 deg) deep, so contact can begin with the force of that depth,
    2 K R (sin 1 deg - 1 deg cos 1 deg), 1.2 N for these constants (eq 2.24): the bound is
    that or 1 N, whichever is larger (LETE48's sample at 20.80 m begins so, with 1.15 N)."""
    profile = course(name)
    xs = np.arange(*x_range, 1e-4)
    height = float(np.max(surface(profile, xs)[0]))
    Y = height + R - 0.01
    values = contact_function("adaptive-spring", profile).map(xs.size)(
        np.vstack([xs, Y * np.ones(xs.size)]), np.zeros((2, xs.size)), K, C, R)
    fy = np.array(values[1]).ravel()
    assert fy.max() > 1e3                                        # in contact throughout most
    second = np.abs(np.diff(fy, 2))
    half_ray = np.radians(1.0)
    onset = 2 * K * R * (np.sin(half_ray) - half_ray * np.cos(half_ray))
    assert second.max() < max(1.0, onset), xs[np.argmax(second) + 1]


def test_a_sharp_polyline_with_a_vanishing_fillet_is_the_thesis_polyline():
    half_round = course("half-round-6in")
    sharp = Profile("sharp", half_round.x, half_round.y, half_round.feature_length, fillet=1e-9)
    x = np.linspace(-0.2, 0.5, 7001)
    h, s, _ = surface(sharp, x)
    slopes = np.diff(half_round.y) / np.diff(half_round.x)
    # a vertex rounded over +-delta rises by turn * delta / 4 at most
    rounding = np.abs(np.diff(np.concatenate([[0], slopes, [0]]))).max() * 1e-9 / 4
    np.testing.assert_allclose(h, np.interp(x, half_round.x, half_round.y), atol=rounding + 1e-15)
    segment = np.clip(np.searchsorted(half_round.x, x) - 1, 0, half_round.x.size - 2)
    inside = (x > half_round.x[0]) & (x < half_round.x[-1])
    near_vertex = np.min(np.abs(x[:, None] - half_round.x[None, :]), axis=1) < 1e-8
    np.testing.assert_allclose(s[inside & ~near_vertex], slopes[segment][inside & ~near_vertex],
                               rtol=1e-9, atol=1e-9)
