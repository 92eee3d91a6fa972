"""Track path geometry (thesis eqs 2.42-2.49): tangent spans and wraps of a belt around wheels.

The track is traversed counter-clockwise (X forward, Y up): along the ground from rear to front,
up the front feeler to the sprocket, back along the top, down the rear feeler. With the wheels
inside the loop, the belt's outward normal at every wheel lies to the right of the direction of
travel, so one formula gives every span: the tangent leaving circle 1 towards circle 2 touches
them at c + r n with n = d rotated clockwise by theta, d the unit vector from c1 to c2 and
cos(theta) = (r1 - r2) / |c2 - c1| (eqs 2.44-2.45; a point is a circle of radius 0, eq 2.47).
All functions take CasADi or numeric arguments, so the same code serves the symbolic model.

This is the geometric core of track models #1-#4; tension, sag and terrain-deflected spans are
still to come.
"""
from __future__ import annotations

import casadi as ca
import numpy as np


def belt_tangent(c1, r1, c2, r2):
    """Tangency points (T1 on circle 1, T2 on circle 2) of the span leaving circle 1 for circle 2,
    and the outward normal n shared by both."""
    d = c2 - c1
    length = ca.norm_2(d)
    theta = ca.acos((r1 - r2) / length)
    c, s = ca.cos(theta), ca.sin(theta)
    unit = d / length
    n = ca.vertcat(c * unit[0] + s * unit[1], -s * unit[0] + c * unit[1])   # clockwise by theta
    return c1 + r1 * n, c2 + r2 * n, n


def span_inclination(T1, T2):
    """Horizontal inclination of a span, counter-clockwise from +X (eq 2.45's ATAN3)."""
    return ca.atan2(T2[1] - T1[1], T2[0] - T1[0])


def belt_path(centers, radii):
    """Spans and wraps of a belt around circles given in counter-clockwise order.

    Returns (spans, wraps, length): spans[i] = (T1, T2, n) from circle i to circle i+1 (cyclic),
    wraps[i] = angle the belt turns through on circle i (between its arriving and leaving
    normals, counter-clockwise, in [0, 2 pi)), length = sum of span lengths + sum r_i wrap_i
    (eq 2.42).
    """
    count = len(centers)
    spans = [belt_tangent(centers[i], radii[i], centers[(i + 1) % count], radii[(i + 1) % count])
             for i in range(count)]
    wraps = []
    for i in range(count):
        arriving, leaving = spans[i - 1][2], spans[i][2]
        turn = ca.atan2(arriving[0] * leaving[1] - arriving[1] * leaving[0],
                        ca.dot(arriving, leaving))
        wraps.append(ca.if_else(turn < 0, turn + 2 * np.pi, turn))
    length = sum(ca.norm_2(T2 - T1) for T1, T2, _ in spans) + sum(
        r * w for r, w in zip(radii, wraps))
    return spans, wraps, length
