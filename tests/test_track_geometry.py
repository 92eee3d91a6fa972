"""Track path geometry against closed forms, an independent convex hull and the thesis's data."""
import casadi as ca
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from ridsim_sym.components.track import belt_path, belt_tangent, span_inclination


def num(v):
    return np.array(ca.DM(v)).ravel()


def test_tangent_points_are_perpendicular_to_both_radii():
    c1, c2 = ca.DM([0.3, 0.1]), ca.DM([-1.2, 0.6])
    T1, T2, n = belt_tangent(c1, 0.31, c2, 0.22)
    span = num(T2) - num(T1)
    assert np.dot(num(T1) - num(c1), span) == pytest.approx(0, abs=1e-12)
    assert np.dot(num(T2) - num(c2), span) == pytest.approx(0, abs=1e-12)
    assert np.linalg.norm(num(T1) - num(c1)) == pytest.approx(0.31, rel=1e-12)
    assert np.linalg.norm(num(T2) - num(c2)) == pytest.approx(0.22, rel=1e-12)


def test_tangent_from_a_point_to_a_circle_eq_2_47():
    P, c = ca.DM([0.0, 0.0]), ca.DM([1.0, 0.5])
    T1, T2, _ = belt_tangent(P, 0.0, c, 0.3)
    assert num(T1) == pytest.approx(num(P))
    along = num(T2) - num(P)
    assert np.dot(num(T2) - num(c), along) == pytest.approx(0, abs=1e-12)
    assert np.linalg.norm(along) == pytest.approx(np.sqrt(1.25 - 0.09), rel=1e-12)


@pytest.mark.parametrize("r1, r2, L", [(0.3, 0.3, 2.0), (0.5, 0.2, 1.5), (0.2, 0.45, 3.0)])
def test_open_belt_length_equals_the_closed_form(r1, r2, L):
    """Belt around two pulleys: 2 sqrt(L^2 - (r1 - r2)^2) + pi (r1 + r2) + 2 (r1 - r2) asin((r1 - r2)/L)."""
    _, wraps, length = belt_path([ca.DM([L, 0.0]), ca.DM([0.0, 0.0])], [r1, r2])
    expected = (2 * np.sqrt(L ** 2 - (r1 - r2) ** 2) + np.pi * (r1 + r2)
                + 2 * (r1 - r2) * np.arcsin((r1 - r2) / L))
    assert float(length) == pytest.approx(expected, rel=1e-12)
    assert float(sum(wraps)) == pytest.approx(2 * np.pi, rel=1e-12)


def m113a1_unladen_static(deflection=0.0254):
    """Sprocket, road wheels 1-5 on flat ground, idler (Table 3.4, unladen), counter-clockwise
    from the rear road wheel: wheels, then sprocket, then idler."""
    h_cg, R_w = 0.928, 0.3048
    a = [1.327, 0.654, 0.004, -0.679, -1.347]
    road = [(a_i, R_w - deflection) for a_i in reversed(a)]            # rear to front
    sprocket, idler = (1.981, h_cg - 0.406), (-2.005, h_cg - 0.531)
    centers = [*road, sprocket, idler]
    radii = [R_w] * 5 + [0.2438, 0.2222]
    return centers, radii


def test_m113a1_flat_ground_track_length_equals_the_convex_hull_perimeter():
    centers, radii = m113a1_unladen_static()
    _, _, length = belt_path([ca.DM(c) for c in centers], radii)
    angles = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    rim = np.vstack([np.c_[cx + r * np.cos(angles), cy + r * np.sin(angles)]
                     for (cx, cy), r in zip(centers, radii)])
    hull = ConvexHull(rim)
    assert float(length) == pytest.approx(hull.area, rel=1e-6)   # 2-D "area" is the perimeter
    assert 9.0 < float(length) < 11.0


def test_m113a1_feeler_inclinations_against_table_3_4():
    """The thesis specifies the feeler inclinations (21.5° front, 15.0° rear) as inputs for the
    static track loads (eq 2.68). From Table 3.4's geometry with undeflected road wheels the rear
    feeler comes out at 15.1°, but the front one at 23.5°, 2° steeper (25.4° with the road
    wheels at their 0.0254 m reference deflection): the published front angle is not the static
    geometry's. Track models must take the feeler angles from the geometry, not from the table."""
    centers, radii = m113a1_unladen_static(deflection=0.0)
    spans, _, _ = belt_path([ca.DM(c) for c in centers], radii)
    front = np.degrees(float(span_inclination(*spans[4][:2])))        # road wheel 1 -> sprocket
    rear = -np.degrees(float(span_inclination(*spans[6][:2])))        # idler -> road wheel 5
    # independent: the outer tangent of two circles leaves at atan2(dy, dx) + asin((r1 - r2)/L)
    (x1, y1), (x2, y2), r1, r2 = centers[4], centers[5], radii[4], radii[5]
    L = np.hypot(x2 - x1, y2 - y1)
    closed_form = np.degrees(np.arctan2(y2 - y1, x2 - x1) + np.arcsin((r1 - r2) / L))
    assert front == pytest.approx(closed_form, abs=1e-9)
    assert rear == pytest.approx(15.0, abs=0.3)
    assert front - 21.5 > 1.5                      # the published front angle is not geometric
