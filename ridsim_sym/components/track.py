"""Track (thesis secs 2.4.2, 4.2.2, App. I.2): belt path geometry and the four track models.

Geometry. The belt is traversed counter-clockwise (X forward, Y up): along the ground from rear
to front, up the front feeler to the sprocket, back along the top, down the rear feeler. With
the wheels inside the loop, the belt's outward normal at every wheel lies to the right of the
direction of travel, so one formula gives every span: the tangent leaving circle 1 towards
circle 2 touches them at c + r n with n = d rotated clockwise by theta, d the unit vector from
c1 to c2 and cos(theta) = (r1 - r2) / |c2 - c1| (eqs 2.44-2.45; a point is a circle of radius 0,
eq 2.47). The loop length is spans + wraps (eqs 2.42, 2.48). The spans below the wheels (front
feeler, between road wheels, rear feeler) meet the terrain:
  * a span end on a wheel pressed into the terrain is lifted vertically onto the terrain: the
    track lies on the ground under a loaded wheel (the pad's compression is the wheel model's
    business), so on flat ground the bottom run is the ground between the contact patches; the
    end moves continuously from the rim tangency point towards the patch edge P1/P2 as the wheel
    sinks in (the thesis switches between the two points, eqs 2.46, 4.19);
  * a span pushed up by the terrain follows eqs 2.50-2.56: M points along the chord, the
    terrain above the chord deflects it (2.52), straight lines from both ends to the point of
    largest perpendicular deflection (2.53-2.54) raised onto the terrain where it is higher
    (2.55), and the length of that polyline (2.56). With no terrain above the chord the lines
    are the chord itself, so the construction is continuous in the wheel positions.
A road wheel's wrap angle is signed: a wheel lifted above the line of its neighbours (the
thesis's state (c), eq 4.20) stays threaded with a negative wrap, which keeps the loop length
exact to second order in that wheel's offset (equal radii: the triangle excess) but pulls the
wheel towards the belt by about 2 T theta instead of releasing it — a simplification of ours.

Models (CLI names 1-4):
  1  pre-tension + belt extensibility, T = T0 + K_tr max(L - L0, 0) over the whole loop (eq
     2.41). A potential: tension times the loop length's gradient is the force on every wheel
     centre (eqs 2.11-2.19 are its components), and T0 L + K_tr max(L - L0, 0)^2 / 2 its energy.
  2  1 + track sag: the upper strand hangs between sprocket and idler as the quadratic through
     A, B and the sag point D (eqs 4.7-4.17); its tension follows the hanging length
     L_h = L_h0 - (L - L0) through the pre-computed sag law S_T(L_h) (eq 4.18) while slack, and
     the belt stretches (K_tr) beyond the point of stretching L_h1, T1 where dT/dL = K_tr
     (eqs 4.21-4.26). The lower run carries T_tr = (T_A + T_B) / 2; sprocket and idler take the
     upper strand's own tension vectors (eq 4.27); the spans below pull their wheels along the
     tangents from their middle points while they lie on the ground (improved bridging,
     sec 4.2.2.3).
  3  2 with the ideal catenary of Table I.1 for the slack strand (eqs I.22-I.25).
  4  VEHDYN II: vertical springs between adjacent road wheels and feeler springs normal to the
     feeler at its largest terrain deflection, no overall tension (eqs I.26-I.30, Table 4.8).
The point of stretching is found as the thesis does (sag grown in steps of 0.0254 m, or the rows
of Table I.1, and the slope of consecutive points compared with K_tr): it is the first point,
from taut to slack, whose slope to the next slacker point is at most K_tr.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..core import never_inlined
from ..core.compile import compiler
from .terrain import run_time_surface, terrain_kernel, terrain_key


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


def belt_path(centers, radii, signed=None):
    """Spans and wraps of a belt around circles given in counter-clockwise order.

    Returns (spans, wraps, length): spans[i] = (T1, T2, n) from circle i to circle i+1 (cyclic),
    wraps[i] = angle the belt turns through on circle i (between its arriving and leaving
    normals, counter-clockwise, in [0, 2 pi); in (-pi, pi] where signed[i], for road wheels that
    may sit inside the loop), length = sum of span lengths + sum r_i wrap_i (eq 2.42).
    """
    count = len(centers)
    signed = signed or [False] * count
    spans = [belt_tangent(centers[i], radii[i], centers[(i + 1) % count], radii[(i + 1) % count])
             for i in range(count)]
    wraps = [_turn(spans[i - 1][2], spans[i][2], signed[i]) for i in range(count)]
    length = sum(ca.norm_2(T2 - T1) for T1, T2, _ in spans) + sum(
        r * w for r, w in zip(radii, wraps))
    return spans, wraps, length


def _turn(arriving, leaving, signed):
    turn = ca.atan2(arriving[0] * leaving[1] - arriving[1] * leaving[0], ca.dot(arriving, leaving))
    return turn if signed else ca.if_else(turn < 0, turn + 2 * np.pi, turn)


def deflected_span(P, Q, height, samples=16):
    """A straight span from P to Q pushed up by the terrain whose elevation is `height(x)`
    (eqs 2.50-2.56).

    Returns a DeflectedSpan: the length of the deflected polyline, the largest perpendicular
    deflection h (eq 2.53, 0 when the terrain stays below the chord), the point of largest
    deflection on the track (on the chord when h = 0), the end pieces' directions and the
    track's middle point.
    """
    u = ca.DM(np.arange(1, samples + 1)[None, :] / (samples + 1))
    x = P[0] + u * (Q[0] - P[0])
    chord = P[1] + u * (Q[1] - P[1])
    ground = height(x)
    cos_phi = ca.fabs(Q[0] - P[0]) / ca.fmax(ca.norm_2(Q - P), 1e-12)
    normal = (ground - chord) * cos_phi                                             # eq 2.53
    deflection = ca.fmax(ca.mmax(normal), 0)
    # the last sample of largest deflection, as a one-hot row (no sequential scan)
    position = ca.DM(np.arange(samples)[None, :])
    last = ca.mmax(ca.if_else(normal >= ca.mmax(normal), position, -1))
    here = ca.if_else(position == last, 1, 0)
    u_peak = ca.sum2(here * u)
    y_peak = ca.sum2(here * ca.fmax(ground, chord))
    # two lines from the ends through the peak (eq 2.54), raised onto the terrain (eq 2.55)
    left = P[1] + (y_peak - P[1]) * u / u_peak
    right = y_peak + (Q[1] - y_peak) * (u - u_peak) / (1 - u_peak)
    track = ca.fmax(ground, ca.if_else(u <= u_peak, left, right))
    xs = ca.horzcat(P[0], x, Q[0])
    ys = ca.horzcat(P[1], track, Q[1])
    pieces = ca.sqrt(ca.diff(xs, 1, 1) ** 2 + ca.diff(ys, 1, 1) ** 2)
    length = ca.sum2(pieces)                                                          # eq 2.56
    # unit vectors of the end pieces, pointing into the span (eq 2.57's inclinations)
    leaving_P = ca.vertcat(xs[1] - xs[0], ys[1] - ys[0]) / pieces[0]
    leaving_Q = ca.vertcat(xs[-2] - xs[-1], ys[-2] - ys[-1]) / pieces[-1]
    x_mid = 0.5 * (P[0] + Q[0])
    line_mid = ca.if_else(u_peak >= 0.5, P[1] + (y_peak - P[1]) * 0.5 / u_peak,
                          y_peak + (Q[1] - y_peak) * (0.5 - u_peak) / (1 - u_peak))
    middle = ca.vertcat(x_mid, ca.fmax(height(x_mid), line_mid))
    return DeflectedSpan(length, deflection, ca.vertcat(P[0] + u_peak * (Q[0] - P[0]), y_peak),
                         leaving_P, leaving_Q, middle)


@dataclass
class DeflectedSpan:
    length: ca.SX
    deflection: ca.SX          # largest perpendicular deflection h (eq 2.53), >= 0
    peak: ca.SX                # the track's point of largest deflection
    leaving_P: ca.SX           # unit vectors of the end pieces, pointing into the span
    leaving_Q: ca.SX
    middle: ca.SX              # the track's point half-way along the span


BRIDGING_DEFLECTION = 0.005   # m: terrain deflection over which the improved bridging hands over


def _bridged(center, radius, middle, end_piece, deflection, middle_is_ahead):
    """Pull direction at a span end with the improved bridging of sec 4.2.2.3: along the tangent
    from the span's middle point onto the wheel (Fig 2.17, eq 2.47) while the span lies on the
    ground or runs free (then it is the span's own tangent), handing over to the deflected end
    piece (eq 2.57) as the terrain lifts the span by up to BRIDGING_DEFLECTION. The belt runs
    counter-clockwise: from the wheel to a middle ahead of it, or from a middle behind it."""
    if middle_is_ahead:
        touch, _, _ = belt_tangent(center, radius, middle, 0)
    else:
        _, touch, _ = belt_tangent(middle, 0, center, radius)
    towards = (middle - touch) / ca.norm_2(middle - touch)
    weight = ca.fmin(deflection / BRIDGING_DEFLECTION, 1)
    blend = (1 - weight) * towards + weight * end_piece
    return blend / ca.norm_2(blend)


def _lifted(point, height):
    """A span end under the terrain surface, raised vertically onto it."""
    return ca.vertcat(point[0], ca.fmax(point[1], height(point[0])))


_LOOPS: dict = {}


def loop_function(terrain, road_wheels: int, samples: int = 16, bridging=False) -> ca.Function:
    """(centers 2 x (N + 2), radii) -> loop length L, upper strand d, the pull of unit tension on
    every wheel (2 x (N + 2)) and per feeler (front, rear) its largest terrain deflection, its
    two ends and the deflected point.

    Centres in loop order: idler, road wheels N..1, sprocket. A wheel's pull is the sum of the
    unit vectors of the span ends that leave it (eqs 2.14, 2.18): the thesis's track load per
    unit tension. Off the terrain it is exactly -dL/d(centre), so model 1 is then a potential;
    on the terrain it is the thesis's load, which a loaded wheel passes through its patch to the
    ground. With `bridging` the pulls of the spans below follow sec 4.2.2.3 (see _bridged). One
    never-inlined Function per (N, samples, bridging): its derivatives are generated once (as for
    the wheel contacts). With a C compiler it reads the installed course (components/terrain.py),
    one Function for every course, its values and Jacobian the C loop (track_loop.c: the same
    arithmetic; these formulas stay its differentiable twin); this installs `terrain`. Without
    one, a Function per course."""
    # the C loop where a compiler works (RIDSIM_COMPILE may turn it off after the course's
    # table is loaded: the formulas on the C surface then serve, under a name of their own)
    kernel = compiler() is not None
    key = (terrain_key(terrain), road_wheels, samples, bridging, kernel)
    terrain.install()                # what it is asked for is what a numeric call reads
    if key not in _LOOPS:
        n = road_wheels + 2
        C, R = ca.SX.sym("centers", 2, n), ca.SX.sym("radii", n)
        names = ["L", "d", "pull"] + [f"{side}_{item}" for side in ("front", "rear")
                                      for item in ("deflection", "P", "Q", "peak")]
        name = (f"track_loop_{key[0]}_{road_wheels}_{samples}"
                f"{'_bridged' if bridging else ''}")
        outputs = _loop(C, R, terrain.height, samples, bridging)
        surface = run_time_surface()
        if surface is None:
            _LOOPS[key] = never_inlined(name, [C, R], outputs, ["centers", "radii"], names)
            return _LOOPS[key]
        fast, D = _loop_on_kernel(C, R, surface, samples, bridging)
        kernels = ([_loop_kernel(n, samples, bridging, D.sparsity() if jacobian else None)
                    for jacobian in (False, True)] if kernel else [None])
        if None not in kernels:
            fast, (*values, D) = kernels[0](C, R), kernels[1](C, R)
        else:
            values = fast
        function = never_inlined(name + ("_formulas" if None in kernels else ""), [C, R], fast,
                                 ["centers", "radii"], names,
                                 jacobian=(range(len(fast)), (0,), [*values, D]),
                                 differentiable=outputs)
        if kernel and None in kernels:
            # the kernel's build failed (a warning said so): the formulas serve this model and
            # are not kept (the next model tries the kernel again)
            return function
        _LOOPS[key] = function
    return _LOOPS[key]


_LOOP_C = Path(__file__).with_name("track_loop.c")


def _loop_kernel(n, samples, bridging, jacobian_sparsity=None) -> ca.Function | None:
    """The C belt loop (track_loop.c) of n wheels on the installed course: (centers, radii) ->
    _loop's outputs, and with `jacobian_sparsity` (the formulas' D's) D as well (None without a
    working C compiler)."""
    def sparsity(label, sp):
        entries = [sp.size1(), sp.size2(), *sp.colind(), *sp.row()]
        return (f"static const casadi_int {label}[{len(entries)}] = "
                f"{{{', '.join(map(str, entries))}}};")

    defines = [f"#define N_WHEELS {n}", f"#define SAMPLES {samples}",
               f"#define BRIDGING {int(bridging)}",
               f"#define BRIDGING_DEFLECTION {BRIDGING_DEFLECTION!r}",
               f"#define WITH_JACOBIAN {int(jacobian_sparsity is not None)}",
               sparsity("SPARSITY_PULL", ca.Sparsity.dense(2, n)),
               sparsity("SPARSITY_RADII", ca.Sparsity.dense(n, 1))]
    if jacobian_sparsity is not None:
        defines.append(sparsity("SPARSITY_D", jacobian_sparsity))
    prefix = f"track_loop_{n}_{samples}{'_bridged' if bridging else ''}" + \
        ("_jacobian" if jacobian_sparsity is not None else "")
    kernels = terrain_kernel(prefix, ["LOOP"], defines, [_LOOP_C])
    return None if kernels is None else kernels[0]


def _loop_on_kernel(C, R, surface, samples, bridging):
    """loop_function's outputs with the terrain from the C surface, and their Jacobian D by
    the centres C. The loop is written on placeholder heights h_i at its look-up points x_i(C)
    (no look-up point depends on a height), so D = d out/dC + d out/dh diag(slope) dx/dC, and
    each point is looked up once, for its height and slope together (CasADi cannot
    differentiate the C surface; the look-up version is the twin it differentiates:
    sensitivities)."""
    points, heights = [], []

    def placeholder(x):
        h = ca.SX.sym(f"h{len(heights)}", x.shape)
        points.append(ca.vec(x))
        heights.append(ca.vec(h))
        return h

    outputs = _loop(C, R, placeholder, samples, bridging)
    x, h = ca.vertcat(*points), ca.vertcat(*heights)
    assert not ca.depends_on(x, h), "a look-up point of the loop depends on a height"
    slope = ca.SX.sym("slope", h.shape)
    stacked = ca.vertcat(*[ca.vec(o) for o in outputs])
    D = (ca.jacobian(stacked, ca.vec(C))
         + ca.mtimes([ca.jacobian(stacked, h), ca.diag(slope), ca.jacobian(x, ca.vec(C))]))
    looked_up = [surface(x[i]) for i in range(x.numel())]
    values = [ca.vertcat(*[v[k] for v in looked_up]) for k in (0, 1)]
    *fast, D = ca.substitute([*outputs, D], [h, slope], values)
    return fast, D


def _loop(C, R, height, samples, bridging) -> list:
    """loop_function's outputs for centres C and radii R over the terrain `height(x)`."""
    n = C.shape[1]
    centers = [C[:, i] for i in range(n)]
    radii = [R[i] for i in range(n)]
    signed = [False] + [True] * (n - 2) + [False]
    spans, wraps, _ = belt_path(centers, radii, signed)
    length = sum(r * w for r, w in zip(radii, wraps))
    pulls = [ca.SX.zeros(2) for _ in range(n)]
    feelers = {}
    for i, (T1, T2, _n) in enumerate(spans[:-1]):                  # the spans below
        P, Q = _lifted(T1, height), _lifted(T2, height)
        span = deflected_span(P, Q, height, samples)
        length += span.length
        if bridging:
            pulls[i] += _bridged(centers[i], radii[i], span.middle, span.leaving_P,
                                 span.deflection, True)
            pulls[i + 1] += _bridged(centers[i + 1], radii[i + 1], span.middle,
                                     span.leaving_Q, span.deflection, False)
        else:
            pulls[i] += span.leaving_P
            pulls[i + 1] += span.leaving_Q
        if i in (0, n - 2):
            feelers["rear" if i == 0 else "front"] = (span.deflection, P, Q, span.peak)
    T1, T2, _n = spans[-1]
    top = ca.norm_2(T2 - T1)
    pulls[n - 1] += (T2 - T1) / top
    pulls[0] += (T1 - T2) / top
    outputs = [length + top, top, ca.horzcat(*pulls)]
    for side in ("front", "rear"):
        outputs += list(feelers[side])
    return outputs


# -- tension laws of the upper strand (models 2 and 3) ------------------------------------------

SAG_STEP = 0.0254        # m: the thesis grows the sag in steps of 1 in (sec 4.2.2.1)

# Table I.1 (McCullough et al.): ideal catenary, columns T/(a w), l/a, a/c; a = half the span,
# l = half the hanging length, c = T0 / w.
CATENARY_TABLE = np.array([
    [1000.00, 1.0000001, 0.001], [100.01, 1.00002, 0.01], [10.05, 1.002, 0.10],
    [3.48, 1.015, 0.30], [2.26, 1.042, 0.50], [1.976, 1.061, 0.60], [1.793, 1.084, 0.70],
    [1.672, 1.110, 0.80], [1.592, 1.141, 0.90], [1.54, 1.175, 1.00], [1.52, 1.214, 1.10],
    [1.51, 1.260, 1.20], [1.52, 1.306, 1.30], [1.54, 1.360, 1.40]])


def quadratic_strand(A, B, sag, weight, hanging_length=None):
    """The upper strand as the quadratic through A (idler top, rear), B (sprocket top) and the
    sag point D (eqs 4.7-4.9), in coordinates relative to A. Returns (arc length (eq 4.10),
    T_A, T_B, tan theta_A, tan theta_B) with the horizontal tension w L_h / (tan B - tan A)
    (eq 4.17, L_h = the arc length unless given) and T = T0 / cos theta (eq 4.16)."""
    span = B - A
    d = ca.norm_2(span)
    theta = ca.atan2(span[1], span[0])
    XD = 0.5 * d * ca.cos(theta) + sag * ca.sin(theta)                              # eq 4.8
    YD = 0.5 * d * ca.sin(theta) - sag * ca.cos(theta)
    XB, YB = span[0], span[1]
    half = (YB - YD) / (XB - XD)
    a2 = (half - YD / XD) / XB                                                       # eq 4.9
    a1 = half - a2 * (XB + XD)
    tan_A, tan_B = a1, a1 + 2 * a2 * XB                                              # eq 4.13
    primitive = lambda u: (u * ca.sqrt(1 + u ** 2) + ca.asinh(u)) / (4 * a2)
    arc = primitive(tan_B) - primitive(tan_A)
    length = arc if hanging_length is None else hanging_length
    horizontal = weight * length / (tan_B - tan_A)                                   # eq 4.17
    return (arc, horizontal * ca.sqrt(1 + tan_A ** 2), horizontal * ca.sqrt(1 + tan_B ** 2),
            tan_A, tan_B)


def stretching_point(lengths, tensions, stiffness):
    """Index of the first point (ordered from taut to slack) whose slope |dT/dL| to the next
    slacker point is at most K_tr (secs 4.2.2.1, App. I.2)."""
    slopes = np.abs(np.diff(tensions) / np.diff(lengths))
    below = np.flatnonzero(slopes <= stiffness)
    if below.size == 0:
        raise ValueError("the strand never becomes softer than the belt: no point of stretching")
    return int(below[0])


@dataclass
class StrandLaw:
    """Pre-computed tension law of the slack upper strand (prior to simulation, sec 4.2.2.4 a).

    kind "2" (quadratic sag) or "3" (catenary); L_h1, T1: point of stretching; L_h0: hanging
    length of the initial setting T0 (L_h1 - (T0 - T1) / K_tr when T0 > T1: pre-stretched);
    sag_fit: b0, b1, b2 of S_T = b0 + b1 L_h + b2 L_h^2 (eq 4.18, model 2 only)."""

    kind: str
    weight: float
    stiffness: float
    span: float
    L_h1: float
    T1: float
    L_h0: float
    S1: float = 0.0
    sag_fit: tuple = ()

    @classmethod
    def quadratic(cls, A, B, weight, stiffness, pretension):
        A, B = ca.DM(A), ca.DM(B)
        sags = SAG_STEP * np.arange(1, 200)
        states = np.array([[float(v) for v in quadratic_strand(A, B, s, weight)[:3]] for s in sags])
        lengths, tensions = states[:, 0], 0.5 * (states[:, 1] + states[:, 2])
        k = stretching_point(lengths, tensions, stiffness)
        S1 = sags[k]
        fit_sags = np.array([S1, 2 * S1, 3 * S1])              # the thesis's three points
        fit_lengths = np.array([float(quadratic_strand(A, B, s, weight)[0]) for s in fit_sags])
        b2, b1, b0 = np.polyfit(fit_lengths, fit_sags, 2)
        law = cls("2", weight, stiffness, float(ca.norm_2(B - A)), fit_lengths[0],
                  tensions[k], 0.0, S1, (b0, b1, b2))
        law.L_h0 = law._initial_length(pretension, A, B, fit_lengths[-1])
        return law

    @classmethod
    def catenary(cls, A, B, weight, stiffness, pretension):
        span = float(ca.norm_2(ca.DM(B) - ca.DM(A)))
        a = span / 2
        tensions, lengths = a * weight * CATENARY_TABLE[:, 0], span * CATENARY_TABLE[:, 1]
        k = stretching_point(lengths, tensions, stiffness)
        law = cls("3", weight, stiffness, span, lengths[k], tensions[k], 0.0)
        law.L_h0 = law._initial_length(pretension, A, B, lengths[-1])
        return law

    def _initial_length(self, pretension, A, B, slack_end):
        if pretension >= self.T1:
            return self.L_h1 - (pretension - self.T1) / self.stiffness
        from scipy.optimize import brentq
        tension = lambda L: float(self.slack_tension(ca.DM(A), ca.DM(B), L)[0]) - pretension
        return brentq(tension, self.L_h1, slack_end, xtol=1e-12)

    def sag(self, hanging_length):
        b0, b1, b2 = self.sag_fit
        return b0 + b1 * hanging_length + b2 * hanging_length ** 2                  # eq 4.18

    def slack_tension(self, A, B, hanging_length):
        """(T_tr, unit pull on the idler at A, unit pull on the sprocket at B, sag) of the slack
        strand at its current A, B (world frame: gravity is -Y)."""
        span = B - A
        along = span / ca.norm_2(span)
        if self.kind == "2":
            sag = ca.fmax(self.sag(hanging_length), 1e-4)
            _, T_A, T_B, tan_A, tan_B = quadratic_strand(A, B, sag, self.weight, hanging_length)
            pull_A = ca.vertcat(1, tan_A) / ca.sqrt(1 + tan_A ** 2)
            pull_B = -ca.vertcat(1, tan_B) / ca.sqrt(1 + tan_B ** 2)
            return 0.5 * (T_A + T_B), T_A * pull_A, T_B * pull_B, sag
        ratio = hanging_length / self.span                                             # l / a
        table = CATENARY_TABLE
        T = 0.5 * self.span * self.weight * _interpolant("catenary_T", table[:, 1], table[:, 0])(ratio)
        a_over_c = _interpolant("catenary_a_c", table[:, 1], table[:, 2])(ratio)
        delta = ca.atan(ratio * a_over_c)                                # eq I.25: tan = l / c
        rotate = lambda v, angle: ca.vertcat(ca.cos(angle) * v[0] - ca.sin(angle) * v[1],
                                             ca.sin(angle) * v[0] + ca.cos(angle) * v[1])
        c = 1 / a_over_c                                                 # c / a
        sag = 0.5 * self.span * (ca.cosh(a_over_c) - 1) * c              # catenary dip at mid-span
        return T, T * rotate(along, -delta), T * rotate(-along, delta), sag    # eq I.24

    def tension(self, A, B, hanging_length):
        """(T_tr, force on the idler, force on the sprocket, sag): slack law beyond the point of
        stretching, belt extensibility T1 + K_tr (L_h1 - L_h) short of it (eqs 4.21-4.22)."""
        T_slack, on_idler, on_sprocket, sag = self.slack_tension(A, B, hanging_length)
        slack = hanging_length > self.L_h1
        T_stretched = self.T1 + self.stiffness * (self.L_h1 - hanging_length)
        along = (B - A) / ca.norm_2(B - A)
        T = ca.if_else(slack, T_slack, T_stretched)
        return (T, ca.if_else(slack, on_idler, T * along), ca.if_else(slack, on_sprocket, -T * along),
                ca.if_else(slack, sag, 0))

    def spec(self) -> dict:
        return {"kind": {"2": "quadratic sag", "3": "ideal catenary"}[self.kind],
                "point_of_stretching": {"L_h1_m": float(self.L_h1), "T1_N": float(self.T1),
                                        "S_T1_m": float(self.S1)},
                "initial_hanging_length_m": float(self.L_h0), "span_d_m": float(self.span),
                "sag_fit_b": [float(b) for b in self.sag_fit]}


def _sine(unit, v):
    """|sin| of the angle between a unit vector and v."""
    return ca.fabs(unit[0] * v[1] - unit[1] * v[0]) / ca.fmax(ca.norm_2(v), 1e-12)


_TABLES: dict = {}


def _interpolant(name, x, y):
    if name not in _TABLES:
        _TABLES[name] = ca.interpolant(name, "linear", [x], y)
    return _TABLES[name]


def touches_terrain(x, road_wheel_xs) -> bool:
    """Sec 6.2: a hull wheel between the frontmost and rearmost road wheels (a support roller)
    can never reach the terrain and is left out of the contact computation."""
    return x > max(road_wheel_xs) or x < min(road_wheel_xs)


# -- the track component -------------------------------------------------------------------------

TRACK_MODELS = ("1", "2", "3", "4", "none")


def taut_path_excess(n: int) -> ca.Function:
    """(points 2 x n, from the sprocket's top B through the road wheels' tops to the idler's top
    A) -> (the upper hull's length from B to A minus |AB|, its gradient 2 x n). The hull is the
    taut path a string from B to A takes over the points that rise above it; a point is on it
    when it lies on or above every chord from a point before it to one after it, and the
    length sums the chords between consecutive hull points. Which points are on the hull is
    constant almost everywhere, so the gradient is the hull's: a point joins it collinear with
    its neighbours, so length and gradient are continuous."""
    key = f"strand_lift_{n}"
    if key in _TABLES:
        return _TABLES[key]
    P = ca.SX.sym("P", 2, n)
    B, A = P[:, 0], P[:, n - 1]
    along = (B - A) / ca.norm_2(B - A)
    normal = ca.vertcat(-along[1], along[0])
    s = [ca.dot(P[:, j] - A, along) for j in range(n)]
    h = [ca.dot(P[:, j] - A, normal) for j in range(n)]
    on = [ca.SX(1) for _ in range(n)]                 # B and A are always on it
    for j in range(1, n - 1):
        for i in range(j):
            for k in range(j + 1, n):
                chord = h[i] + (h[k] - h[i]) * (s[j] - s[i]) / (s[k] - s[i])
                on[j] = on[j] * ca.if_else(h[j] >= chord, 1, 0)
    length = 0
    for i in range(n - 1):
        for k in range(i + 1, n):
            between = 1
            for j in range(i + 1, k):
                between = between * (1 - on[j])
            length = length + on[i] * on[k] * between * ca.norm_2(P[:, k] - P[:, i])
    excess = length - ca.norm_2(B - A)
    _TABLES[key] = ca.Function(key, [P], [excess, ca.jacobian(excess, ca.vec(P)).reshape((2, n))],
                               ["points"], ["excess", "gradient"])
    return _TABLES[key]


@dataclass
class TrackData:
    """Belt and set-up data (M113A1 Diehl 213G defaults: secs 3.2, 4.2.2, Table 4.8)."""

    weight: float = 670.0                # w, N/m
    stiffness: float = 304_147.0         # K_tr, N/m
    pretension: float = 10_000.0         # T0, N (initial setting on flat ground)
    feeler_spring: float = 105_071.0     # model 4, front and rear feelers, N/m
    wheel_spring: float = 65_670.0       # model 4, between road wheels, N/m
    samples: int = 16                    # chord points per span below the wheels (eq 2.50)
    rests_on_wheels: bool = False        # the upper strand rides over road wheels that rise into it
    strand_supports: tuple = ()          # road wheels (1 = front) the slack strand lies on at rest


class Track:
    """One side's track around sprocket, road wheels (front to rear) and idler, by model `kind`.

    Every wheel is (center, radius) with symbolic centres. Pass only the road wheels the track
    confines: the others take no track load (Fig 6.2c). Support rollers under the upper strand
    are not modelled (the M113A1 has none); with TrackData.rests_on_wheels (models 1-3) the
    strand runs over the road wheels that rise above the span from sprocket to idler, their
    lift taking up belt length (the loop is L + lift in model 1, the hanging length L_h - lift
    in models 2 and 3) and the tension pulling the taut path's points towards each other; with
    TrackData.strand_supports (models 2 and 3) the slack strand lies on those road wheels at
    rest (Fig 4.5), its free spans shorter (_strand_supports). Models 1-3 need the loop length
    at the initial setting: parameter `L0_track`, which the vehicle lists in `references` so that the
    static solution sets it to the loop length it finds (the thesis's "initial value at t = 0").
    """

    def __init__(self, model, kind, sprocket, idler, road_wheels, terrain, data: TrackData):
        if kind not in TRACK_MODELS or kind == "none":
            raise ValueError(f"track model {kind!r}")
        self.model, self.kind, self.data, self.terrain = model, kind, data, terrain
        self.names = ["sprocket"] + [f"wheel{i}" for i in range(1, len(road_wheels) + 1)] + ["idler"]
        wheels = [sprocket, *road_wheels, idler]                      # front to rear
        self.centers = [c for c, _ in wheels]
        self.radii = [r for _, r in wheels]
        forces = self._models_4() if kind == "4" else self._models_1_to_3()
        for name, center, force in zip(self.names, self.centers, forces):
            model.point_force(f"track_{name}", center, force)
            model.output(f"track_Fx_{name}", force[0], "N", f"track load on {name}, fore-aft")
            model.output(f"track_Fy_{name}", force[1], "N", f"track load on {name}, vertical")

    def spec(self) -> dict:
        """JSON-able description for the archive: the model, its data and set-up results."""
        from dataclasses import asdict
        law = getattr(self, "law", None)
        return {"model": self.kind, "data": asdict(self.data), "wheels": self.names,
                "strand_law": law.spec() if law else None}

    def _loop(self):
        """Loop Function values, and the pull of unit tension on each wheel in the
        front-to-rear order of self.centers."""
        n = len(self.centers)
        order = [n - 1, *range(n - 2, 0, -1), 0]                   # idler, wheels N..1, sprocket
        function = loop_function(self.terrain, n - 2, self.data.samples,
                                 bridging=self.kind in ("2", "3"))
        values = self.model.call(function, ca.horzcat(*[self.centers[i] for i in order]),
                                 ca.vertcat(*[self.radii[i] for i in order]))
        pulls = [None] * n
        for column, wheel in enumerate(order):
            pulls[wheel] = values[2][:, column]
        return values, pulls

    def _strand_lift(self, A, B, up):
        """(lift, (points, gradient)) of the upper strand over the road wheels' tops (their
        points furthest along the span's outward normal `up`): points 2 x (N + 2) are B, the
        tops and A in the order of self.centers, gradient d(lift)/d(points); or (0, None) when
        the strand does not rest on the wheels (TrackData.rests_on_wheels). The thesis's strand
        (sec 4.2.2.1) hangs from A to B whatever lies beneath; its Fig 4.5 measured it resting
        on wheels 3 and 4."""
        if not self.data.rests_on_wheels:
            return ca.SX(0), None
        points = ca.horzcat(B, *[c + r * up for c, r in zip(self.centers[1:-1],
                                                             self.radii[1:-1])], A)
        lift, gradient = taut_path_excess(points.shape[1])(points)
        return lift, (points, gradient)

    def _strand_supports(self):
        """(weight scale, {road wheel: the strand weight it carries, N}) of the slack strand
        lying on the road wheels TrackData.strand_supports at rest, from the free spans l_i
        between the idler's top, those wheels' centres and the sprocket's top, hull level;
        (1, {}) with none. A parabolic strand of horizontal tension H over spans l_i is longer
        than its chords by w^2 sum l_i^3 / (24 H^2), so the supported strand's tension against
        its slack is the free strand's (one span l) with its weight scaled by
        sqrt(sum l_i^3 / l^3): the thesis's strand law (sec 4.2.2.1) serves it as it stands
        (the set-up finds the hanging length at the pre-tension, so the chords' dip to the
        supports is in it). Each supported wheel takes the weight between its spans'
        mid-points. The supports stay where they are at rest: a wheel's jounce does not move
        them, nor lift the strand off a wheel or onto another (rests_on_wheels takes the
        wheels that rise above AB)."""
        if not self.data.strand_supports:
            return 1.0, {}
        m = self.model
        B, A, _ = belt_tangent(self.centers[0], self.radii[0], self.centers[-1], self.radii[-1])
        wheels = sorted(self.data.strand_supports, reverse=True)            # rear to front
        level = ca.Function("supports", [m.time, m.q, m.parameters.symbols],
                            [ca.vertcat(A[0], *[self.centers[i][0] for i in wheels], B[0])])
        xs = np.array(level(0, 0, m.parameters.values())).ravel()
        spans = np.diff(xs)
        scale = float(np.sqrt(np.sum(spans ** 3) / (xs[-1] - xs[0]) ** 3))
        return scale, {wheel: self.data.weight * 0.5 * (spans[k] + spans[k + 1])
                       for k, wheel in enumerate(wheels)}

    def _level_tops(self):
        """Idler and sprocket tops A, B with the hull level (q = 0, t = 0, default parameters):
        the upper strand's set-up geometry (sec 4.2.2.4 a)."""
        m = self.model
        B, A, _ = belt_tangent(self.centers[0], self.radii[0], self.centers[-1], self.radii[-1])
        level = ca.Function("tops", [m.time, m.q, m.parameters.symbols], [A, B])
        A0, B0 = level(0, 0, m.parameters.values())
        return A0, B0

    def _models_1_to_3(self):
        m, data = self.model, self.data
        values, pulls = self._loop()
        L, top = values[0], values[1]
        self.L0 = m.parameter("L0_track", 0.0, "m", 0.0, 1e3,
                              "loop length at the initial setting (set by the static solution)")
        K = m.parameter("K_tr", data.stiffness, "N/m", 0.0, 1e9, "track belt longitudinal stiffness")
        # Set-up switch: 1 holds the belt at its initial setting (tension T0, hanging length
        # L_h0) while the static solution finds the loop length there (L0_track); 0 is the
        # track model proper, which then starts from that very state.
        setup = m.parameter("track_setup", 0.0, "-", 0.0, 1.0,
                            "1 while setting up: tension held at the pre-tension")
        B, A, up = belt_tangent(self.centers[0], self.radii[0], self.centers[-1], self.radii[-1])
        lift, over = self._strand_lift(A, B, up)
        if self.kind == "1":
            T0 = m.parameter("T0_track", data.pretension, "N", 0.0, 1e6, "track pre-tension")
            stretch = (1 - setup) * ca.if_else(L + lift - self.L0 > 1e-9, L + lift - self.L0, 0)
            tension = T0 + K * stretch                                                # eq 2.41
            hanging, sag = top, ca.SX(0)
            m.element("track_energy", L + lift, tension,
                      energy=T0 * (L + lift) + 0.5 * K * stretch ** 2,
                      applies_force=False, in_secant=False)
            on_sprocket = on_idler = ca.SX.zeros(2)
            supported = {}                     # model 1's belt has no sag to lie on anything
        else:
            law_of = StrandLaw.quadratic if self.kind == "2" else StrandLaw.catenary
            weight_scale, supported = self._strand_supports()
            self.law = law_of(*self._level_tops(), data.weight * weight_scale, data.stiffness,
                              data.pretension)
            hanging = self.law.L_h0 - (1 - setup) * (L - self.L0 + lift)           # eqs 4.24-4.26
            tension, pull_idler, pull_sprocket, sag = self.law.tension(A, B, hanging)
            along = (B - A) / ca.norm_2(B - A)
            # the loop's gradient pulls sprocket and idler along AB with T_tr; the strand's own
            # tension vectors replace that pull (eq 4.27)
            on_idler, on_sprocket = pull_idler - tension * along, pull_sprocket + tension * along
        forces = [tension * pull for pull in pulls]                             # eqs 2.14, 2.18
        forces[0] = forces[0] + on_sprocket
        forces[-1] = forces[-1] + on_idler
        # the supports carry the strand's weight while it hangs slack; stretched, the thesis's
        # strand is straight and weightless (eqs 4.21-4.22) on its supports too
        for wheel, weight in supported.items():
            carried = ca.if_else(hanging > self.law.L_h1, weight, 0)
            forces[wheel] = forces[wheel] - ca.vertcat(0, carried)
        if over is not None:
            # the strand runs over the wheels that lift it, not along AB: its tension pulls
            # every point of the taut path towards its neighbours, -T grad(lift) (the AB span's
            # own pull, which the loop's gradient and the strand's vectors carry, cancels in
            # it), applied at the points themselves so that its work is exactly -T d(lift)
            points, gradient = over
            for i, name in enumerate(self.names):
                m.point_force(f"track_strand_{name}", points[:, i],
                              -(1 - setup) * tension * gradient[:, i])
            m.output("track_strand_lift", lift, "m", "how much longer the upper strand's path "
                     "over the road wheels that rise into it is than AB")
        m.output("track_tension", tension, "N", "overall track tension T_tr")
        m.output("track_loop_length", L, "m", "total track length around the wheels")
        m.output("track_hanging_length", hanging, "m", "upper strand length L_h")
        m.output("track_sag", sag, "m", "upper strand sag S_T (0 when stretched)")
        return forces

    def _models_4(self):
        """VEHDYN II (eqs I.26-I.30): vertical springs between adjacent road wheels, and a spring
        normal to each feeler at its largest terrain deflection, whose force the feeler carries
        as a tension T = k delta / (sin A1 + sin A2) to the hull wheel and the end road wheel."""
        m, data = self.model, self.data
        n = len(self.centers)
        forces = [ca.SX.zeros(2) for _ in range(n)]
        k_w = m.parameter("k_track_wheels", data.wheel_spring, "N/m", 0.0, 1e9,
                          "model 4: spring between adjacent road wheels (Table 4.8)")
        k_f = m.parameter("k_track_feeler", data.feeler_spring, "N/m", 0.0, 1e9,
                          "model 4: feeler spring (Table 4.8)")
        for i in range(1, n - 2):                                                    # eq I.26
            gap = self.centers[i][1] - self.centers[i + 1][1]
            forces[i] = forces[i] - ca.vertcat(0, k_w * gap)
            forces[i + 1] = forces[i + 1] + ca.vertcat(0, k_w * gap)
            # applied with the other track loads; declared for the energy, and kept out of the
            # secant matrix as every track load is (eq 2.80 has none: Table 4.9's track 4)
            m.element(f"track_spring{i}", gap, k_w * gap, energy=0.5 * k_w * gap ** 2,
                      applies_force=False, in_secant=False)
        values, _ = self._loop()
        front, rear = values[3:7], values[7:11]
        for (deflection, P, Q, peak), ends in ((front, (1, 0)), (rear, (n - 1, n - 2))):
            to_P, to_Q = peak - P, peak - Q
            chord = (Q - P) / ca.norm_2(Q - P)
            sines = _sine(chord, to_P) + _sine(chord, to_Q)
            tension = ca.if_else(deflection > 1e-9, k_f * deflection / ca.fmax(sines, 1e-12), 0)
            for end, towards in zip(ends, (to_P, to_Q)):       # P's wheel first (eqs I.27-I.30)
                forces[end] = forces[end] + tension * towards / ca.fmax(ca.norm_2(towards), 1e-12)
            side = "front" if ends[1] == 0 else "rear"
            m.output(f"track_{side}_feeler_tension", tension, "N", f"model 4: {side} feeler tension")
            m.output(f"track_{side}_feeler_deflection", deflection, "m",
                     f"model 4: {side} feeler's largest terrain deflection")
        return forces
