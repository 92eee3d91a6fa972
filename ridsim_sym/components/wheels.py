"""Wheel/track-terrain contact: one rim-sampling kernel and the six wheel models of the thesis.

RimSampler (shared by every model and by the track): rays from the wheel centre every
`segment_deg` (2° by default, the thesis's segmentation angle) over the lower rim, psi from -90°
(rear) to +90° (front), measured from the downward vertical, counter-clockwise positive. For each
ray: the rim point (X + R sin psi, Y - R cos psi), the terrain height under it (all rays of a
wheel in one call of a C kernel, rim_rays.c; CasADi's look-up without a compiler), and the
vertical penetration y_k = Y_p - (Y - R cos psi) (> 0 inside the terrain).
The rear and front contact points P1, P2 are found at ray resolution and refined by the exact
circle-line intersection (eqs 2.37-2.38) with the terrain chord between the two rays that
bracket each crossing, so the patch is exact on straight terrain and moves continuously with the
wheel (an integrator needs forces continuous in the state). The two continuous radial springs,
the fidelity models, also have the whole contact in one C call, values and Jacobian
(rim_radial.c); the CasADi formulas below stay as their differentiable twin and the path
without a compiler.

Models (Table 4.3 constants; CLI names in brackets):
  point contact [point]             eqs I.1-I.3: vertical spring/dashpot under the centre
  rigid tread band [tread-band]     eqs I.4-I.6: point contact on the profile the rim rolls on
  fixed footprint [fixed-footprint] eqs I.7-I.13: vertical springs over a footprint of length R
  adaptive footprint [adaptive-footprint] eqs I.14-I.20: radial springs over the lower rim
  idealised continuous radial spring [ideal-spring] eqs 2.20-2.32: F = 2 K R (sin a - a cos a)
                                    normal to the chord P1P2, a = half the patch angle
  adaptive continuous spring [adaptive-spring] eqs 4.2-4.6: the idealised force corrected by
                                    the difference between actual and idealised radial
                                    deflections of the rays inside the patch

The radial springs' damping (eqs 2.28-2.30: F = elastic + C_rw r_w along the footprint force)
takes the rate r_w by one of two laws (DAMPING_LAWS; the vehicle file's [contact] damping_law):
  patch-deflection (the default)  the exact rate of the chord patch's normal deflection
                                  R (1 - cos a), R sin a times the half-angle's rate;
  terrain-midpoint                eq 2.29 as written: the terrain-imposed rate at the patch's
                                  mid-point, r_w = Xdot sin g - Ydot cos g, g the terrain's slope
                                  angle under the chord P1P2's mid-point (eq 2.28).
On a straight patch the two agree. They part where the patch is not one straight stretch: when a
wheel on the ground first grazes an obstacle ahead, the chord's front end jumps onto it and then
runs along the rim at a rate without bound (a grazing circle-line intersection), so the first
law's damping C R sin a a' spikes (hundreds of kN for a moment on the 6" half-round at 4-8 m/s,
in proportion to the speed), where the second's mid-point still lies over the ground between
the two patches (tests/test_contact_kernel.py; docs/speed_trends.md measures both on the runs).

The variational models (point, tread band, fixed footprint) are force elements (virtual work
gives their fore-aft components, F tan(gamma)); the other three apply the thesis's force
formulas at the wheel centre. Every model declares one stiffness entry for the secant
("iterative stiffness") matrix: its elastic vertical force over the centre's vertical deflection
(eqs 2.83, I.21).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..core import Model, never_inlined
from ..core.compile import compiler
from ..errors import InputError
from .terrain import Profile, c_array, terrain_kernel, terrain_key

# Table 4.3: (stiffness, damping) for road wheel/track; hull wheels per model below.
ROAD_WHEEL = {
    "point": (612_913.0, 5_000.0), "tread-band": (612_913.0, 5_000.0),
    "fixed-footprint": (46_673.0, 161.0), "adaptive-footprint": (38_469.0, 223.0),
    "ideal-spring": (1_121_256.0, 5_000.0), "adaptive-spring": (1_121_256.0, 5_000.0),
}
SPROCKET = {
    "point": (1.0e6, 5_000.0), "tread-band": (1.0e6, 5_000.0),
    "fixed-footprint": (59_860.0, 161.0), "adaptive-footprint": (55_834.0, 192.0),
    "ideal-spring": (1_634_508.0, 5_000.0), "adaptive-spring": (1_634_508.0, 5_000.0),
}
IDLER = {
    "point": (1.0e6, 5_000.0), "tread-band": (1.0e6, 5_000.0),
    "fixed-footprint": (55_644.0, 161.0), "adaptive-footprint": (53_167.0, 192.0),
    "ideal-spring": (1_559_657.0, 5_000.0), "adaptive-spring": (1_559_657.0, 5_000.0),
}
MODELS = tuple(ROAD_WHEEL)
DAMPING_LAWS = ("patch-deflection", "terrain-midpoint")    # the radial springs' r_w (eq 2.29)
# the models whose values the right-hand side takes from a C kernel of their own (rim_radial.c)
RADIAL_KERNEL = ("ideal-spring", "adaptive-spring")
UNITS = {"point": "N/m", "tread-band": "N/m", "fixed-footprint": "N/m per segment",
         "adaptive-footprint": "N/m per segment", "ideal-spring": "N/m/rad",
         "adaptive-spring": "N/m/rad"}


def flat_ground_force(kind, R, delta, segment_deg=2.0):
    """Vertical force per unit of the model's constant K (Table 4.3's units, UNITS) of a wheel
    pressed `delta` into flat ground (numpy; the static patch of Appendix I): point and tread
    band delta (eq I.2); the continuous radial springs 2 R (sin a - a cos a), cos a = 1 -
    delta / R (eq 2.24); the footprints the sum over their rays of the rim's vertical
    penetration delta - R (1 - cos psi) (eqs I.9, I.15: a radial spring's force K y / cos psi
    seen vertically is K y), within +-30 deg (fixed, L = R) or +-88 deg (adaptive)."""
    delta = float(delta)
    if kind in ("point", "tread-band"):
        return delta
    if kind in ("ideal-spring", "adaptive-spring"):
        a = float(np.arccos(np.clip(1.0 - delta / R, -1.0, 1.0)))
        return 2.0 * R * (np.sin(a) - a * np.cos(a))
    psi = ray_angles(segment_deg, ray_reach_deg(kind, segment_deg))
    return float(np.sum(np.maximum(delta - R * (1.0 - np.cos(psi)), 0.0)))


def static_deflection(kind, K, R, load, segment_deg=2.0) -> float:
    """The wheel's deflection on flat ground under `load` (N) with constant K of `kind`."""
    import scipy.optimize
    weight = lambda delta: K * flat_ground_force(kind, R, delta, segment_deg) - load
    if weight(R) < 0:
        raise InputError(f"a {kind} wheel of constant {K:g} {UNITS[kind]} and radius {R:g} m "
                         f"sinks more than its radius under {load:.0f} N: the constant is "
                         "far too small for its unit")
    return float(scipy.optimize.brentq(weight, 1e-12, R))


def equivalent_contact(kind_from, K_from, C_from, kind_to, R, load, segment_deg=2.0):
    """(K, C) of wheel model `kind_to` equivalent to (K_from, C_from) of `kind_from` (either C
    may be None: it stays None): the same static deflection under `load` on flat ground (the way
    Table 4.3's constants were made, each from one static load and deflection, eqs I.3, I.10,
    I.18, 2.26), and the same damping of the centre's vertical motion there (a footprint's
    per-segment rate times the segments in the static patch, eqs I.13, I.20; the point and the
    radial springs damp the centre's deflection rate itself). With the model's own force laws:
    from the point model's Table 4.3 rate, 1 121 257 N/m/rad for the radial springs (the table:
    1 121 256) and 39 137 N/m per segment for both footprints (the table: 46 673 for the fixed
    one, whose static patch the thesis counts differently, and 38 469 for the adaptive one,
    which eq I.18 sizes on the radial deflections while its force acts on the vertical ones)."""
    if kind_from == kind_to:
        return float(K_from), C_from
    delta = static_deflection(kind_from, K_from, R, load, segment_deg)
    K_to = load / flat_ground_force(kind_to, R, delta, segment_deg)
    if C_from is None:
        return float(K_to), None
    return float(K_to), float(C_from * _damped_rays(kind_from, R, delta, segment_deg)
                              / _damped_rays(kind_to, R, delta, segment_deg))


def _damped_rays(kind, R, delta, segment_deg):
    """How many of the model's dampers the centre's vertical rate works on at deflection delta
    (1 for the point and the radial springs)."""
    if kind not in ("fixed-footprint", "adaptive-footprint"):
        return 1.0
    psi = ray_angles(segment_deg, ray_reach_deg(kind, segment_deg))
    return float(np.count_nonzero(delta - R * (1.0 - np.cos(psi)) > 0))


def ray_reach_deg(kind, segment_deg=2.0) -> float:
    """How far the rays reach from the downward vertical: +-30 degrees for the fixed footprint
    (eq I.7, L = R), one segment short of +-90 for the adaptive footprint (its ray springs divide
    by cos psi, eq I.15), +-90 for the others."""
    if kind == "fixed-footprint":
        return float(np.degrees(np.arcsin(0.5)))
    return 90.0 - segment_deg if kind == "adaptive-footprint" else 90.0


class RimSampler:
    """Rays over the lower rim of one wheel; see the module docstring.

    Per ray k: rim abscissa x_k, terrain height h_k, slope s_k and curvature (one look-up),
    vertical penetration y_k and its rate s_k Xdot - Ydot (the terrain is fixed in time; the ray
    angles are constants, so their sines and cosines are too). `rows` are those per-ray values
    (x, h, s, y, y rate) as 1 x n rows: the contact models are formulas over them, written on
    symbols so that their Jacobian chains through the rays' own derivatives (contact_function);
    `ray_values` gives the rows themselves (the C kernel, or a Function mapped over the rays).
    The searches along the rim are masked reductions over the rows.
    """

    def __init__(self, center, velocity, radius, rows, segment_deg=2.0, half_range_deg=90.0):
        self.psi = ray_angles(segment_deg, half_range_deg)
        self.sin, self.cos = np.sin(self.psi)[None, :], np.cos(self.psi)[None, :]
        self.step = np.radians(segment_deg)
        self.center, self.velocity, self.radius = center, velocity, radius
        n = self.psi.size
        self.x, self.height, self.slope, self.y, self.y_rate = rows
        self.in_contact = ca.mmax(self.y) >= 0
        self.front, self.front_rate = self._crossing(list(range(n)))
        self.rear, self.rear_rate = self._crossing(list(reversed(range(n))))
        self.half_angle = 0.5 * (self.front - self.rear)          # alpha: half the patch angle
        self.half_angle_rate = 0.5 * (self.front_rate - self.rear_rate)
        self.mid = 0.5 * (self.front + self.rear)                 # ray normal to the chord P1P2

    def _crossing(self, order):
        """(angle, its rate) where the rim leaves the terrain, scanning in `order`: between the
        last ray inside the terrain and the ray after it, the circle-line intersection (eqs
        2.37-2.38) with the terrain chord through their terrain points (exact on a straight
        stretch). The inside terrain point lies within the circle, so exactly one root lies on
        the chord. If the patch reaches the end of the range, the inside ray's angle stands
        (rate 0). The last inside ray is found by a max over masked ray positions and its values
        picked by one-hot sums: elementwise operations on the ray rows, no sequential scan."""
        n = len(order)
        position = ca.DM(np.arange(n)[None, :])
        y = self.y[order]
        last = ca.mmax(ca.if_else(y >= 0, position, -1))
        here = ca.if_else(position == last, 1, 0)
        nxt = ca.if_else(position == last + 1, 1, 0)
        pick = lambda row, mask: ca.sum2(mask * row)
        inside = ca.vertcat(pick(self.x[order], here), pick(self.height[order], here))
        outside = ca.vertcat(pick(self.x[order], nxt), pick(self.height[order], nxt))
        # the terrain points move with the centre's Xdot along the terrain (slope s)
        inside_rate = self.velocity[0] * ca.vertcat(1, pick(self.slope[order], here))
        outside_rate = self.velocity[0] * ca.vertcat(1, pick(self.slope[order], nxt))
        psi_in = pick(ca.DM(self.psi[order][None, :]), here)
        has_out = ca.logic_and(last < n - 1, pick(y, nxt) < 0)
        angle, rate = _CHORD_CROSSING(self.center, inside, outside, self.radius, self.velocity,
                                      inside_rate, outside_rate)
        return ca.if_else(has_out, angle, psi_in), ca.if_else(has_out, rate, 0)


def _chord_crossing() -> ca.Function:
    """(C, P_in, P_out, R, and the rates of C, P_in, P_out) -> (psi, psi rate) of the point where
    the chord P_in P_out leaves the circle of radius R about C; the rate in closed form (one
    forward derivative of these few operations)."""
    C, P_in, P_out = ca.SX.sym("C", 2), ca.SX.sym("P_in", 2), ca.SX.sym("P_out", 2)
    R = ca.SX.sym("R")
    rates = [ca.SX.sym(f"{name}_rate", 2) for name in ("C", "P_in", "P_out")]
    A = P_in - C
    d = P_out - P_in
    a, b, c = ca.dot(d, d), 2 * ca.dot(d, A), ca.dot(A, A) - R ** 2
    # floor the discriminant above zero: out of contact it is exactly 0 (no chord), and the
    # derivative of sqrt there is infinite; times the masked-out branch's 0 it made NaN
    # Jacobians for a hull wheel in the air
    s = (-b + ca.sqrt(ca.fmax(b * b - 4 * a * c, 1e-30))) / (2 * ca.fmax(a, 1e-300))
    point = A + s * d
    psi = ca.atan2(point[0], -point[1])
    rate = ca.jtimes(psi, ca.vertcat(C, P_in, P_out), ca.vertcat(*rates))
    return ca.Function("rim_chord_crossing", [C, P_in, P_out, R, *rates], [psi, rate])


_CHORD_CROSSING = _chord_crossing()
_RAYS: dict = {}


def ray_angles(segment_deg=2.0, half_range_deg=90.0) -> np.ndarray:
    """Ray angles psi every `segment_deg` over +-half_range_deg from the downward vertical."""
    steps = int(round(half_range_deg / segment_deg))
    return np.radians(segment_deg) * np.arange(-steps, steps + 1)


def ray_values(terrain: Profile, center, velocity, radius, segment_deg=2.0, half_range_deg=90.0,
               kernel=True):
    """Rows (x, h, s, y, y rate, curvature) of the rays over the lower rim (RimSampler): with
    `kernel` and a C compiler one call of the C ray kernel (rim_rays.c), else one CasADi
    Function mapped over the rays (the same numbers to rounding; a test compares them). CasADi
    can differentiate only the second. Both read the installed course with a C compiler: this
    installs `terrain`."""
    terrain.install()
    psi = ray_angles(segment_deg, half_range_deg)
    c_kernel = _ray_kernel(psi) if kernel and ray_kernel_available() else None
    if c_kernel is not None:                  # None also when its build failed (a warning)
        return c_kernel(center, velocity, radius)
    rays = _ray_function(terrain).map(psi.size)
    return rays(np.sin(psi)[None, :], np.cos(psi)[None, :], center, velocity, radius)


_RAYS_C = Path(__file__).with_name("rim_rays.c")
_RADIAL_C = Path(__file__).with_name("rim_radial.c")


def ray_kernel_available() -> bool:
    return compiler() is not None


def _ray_kernel(psi: np.ndarray) -> ca.Function | None:
    """The C ray kernel for these ray angles, on the installed course (None without a working
    C compiler)."""
    kernels = terrain_kernel("rays", ["RAYS"], _ray_defines(psi), [_RAYS_C])
    return None if kernels is None else kernels[0]


def _radial_kernel(kind: str, psi: np.ndarray, jacobian: bool = False,
                   damping_law: str = "patch-deflection") -> ca.Function | None:
    """The C radial-spring contact (rim_radial.c) for these ray angles, on the installed course:
    (center, velocity, K, C, R) -> the values of contact_function, and with `jacobian` also
    D = d(F_x, F_y) / d(center, velocity) (None without a working C compiler)."""
    defines = [*_ray_defines(psi), f"#define ADAPTIVE {int(kind == 'adaptive-spring')}",
               f"#define WITH_JACOBIAN {int(jacobian)}",
               f"#define TERRAIN_MIDPOINT {int(damping_law == 'terrain-midpoint')}",
               c_array("RAY_PSI", psi), f"#define RAY_STEP {float(psi[1] - psi[0])!r}"]
    prefix = (kind.replace("-", "_") + ("_midpoint" if damping_law == "terrain-midpoint" else "")
              + ("_jacobian" if jacobian else ""))
    kernels = terrain_kernel(prefix, ["RADIAL"], defines, [_RAYS_C, _RADIAL_C])
    return None if kernels is None else kernels[0]


def _ray_defines(psi) -> list[str]:
    """What rim_rays.c needs of the rays (their angles increase)."""
    n = psi.size
    row = [1, n, *range(n + 1), *([0] * n)]          # a dense 1 x n row
    return [f"#define N_RAYS {n}", c_array("RAY_SIN", np.sin(psi)),
            c_array("RAY_COS", np.cos(psi)),
            f"static const casadi_int SPARSITY_ROW[{len(row)}] = {{{', '.join(map(str, row))}}};"]


def _ray_function(terrain: Profile) -> ca.Function:
    key = terrain_key(terrain)
    if key not in _RAYS:
        sin, cos, R = ca.SX.sym("sin_psi"), ca.SX.sym("cos_psi"), ca.SX.sym("R")
        center, velocity = ca.SX.sym("center", 2), ca.SX.sym("velocity", 2)
        x = center[0] + R * sin
        height, slope, curvature = terrain.surface(x)
        y = height - (center[1] - R * cos)
        _RAYS[key] = ca.Function(f"rays_{key}", [sin, cos, center, velocity, R],
                                 [x, height, slope, y, slope * velocity[0] - velocity[1],
                                  curvature], {"never_inline": True})
    return _RAYS[key]


@dataclass
class Contact:
    """What a wheel model gives the rest of the vehicle: forces and the contact patch."""

    name: str
    force_x: ca.SX
    force_y: ca.SX
    elastic_vertical: ca.SX        # elastic vertical force: the secant matrix's wheel spring
    rear: ca.SX                    # ray angle of P1 (0 when out of contact)
    front: ca.SX                   # ray angle of P2
    in_contact: ca.SX
    center: ca.SX
    radius: ca.SX

    @property
    def contact_points(self):
        """(P1 rear, P2 front) on the rim."""
        return tuple(self.center + self.radius * ca.vertcat(ca.sin(a), -ca.cos(a))
                     for a in (self.rear, self.front))


def wheel_contact(model: Model, name: str, kind: str, center, radius: float, terrain: Profile,
                  stiffness: float | None = None, damping: float | None = None,
                  segment_deg: float = 2.0, constants=ROAD_WHEEL,
                  linear_input: bool = True, face_depth: float | None = None,
                  damping_law: str = "patch-deflection") -> Contact:
    """Declare the contact of one wheel with the terrain by the model `kind` (CLI names).

    `damping_law` (DAMPING_LAWS): the rate the radial springs' damping takes (module docstring);
    the other models have their own.

    `face_depth`: a hull wheel the track wraps (sprocket, idler) meets the ground with the
    track's outer face, this far outside its radius R (the radius the belt wraps it at): the
    contact circle is R + {name}_face_depth (a parameter), R_{name} stays the wrap radius.

    The model's arithmetic (up to 91 rays) lives in one CasADi Function per (model, terrain,
    segmentation), called once per wheel and never inlined: its derivatives are generated once
    and shared by every wheel, which keeps the compiled Jacobian small (inlined, the M113A1's
    five tread-band wheels gave a 17 MB Jacobian that took gcc minutes).
    """
    if kind not in MODELS:
        raise InputError(f"unknown wheel model {kind!r}: use one of {', '.join(MODELS)}")
    if damping_law not in DAMPING_LAWS:
        raise InputError(f"unknown contact damping law {damping_law!r}: use one of "
                         f"{', '.join(DAMPING_LAWS)}")
    K_default, C_default = constants[kind]
    K = model.parameter(f"K_{name}", K_default if stiffness is None else stiffness, UNITS[kind],
                        0.0, 1e10, f"{name}: {kind} contact stiffness (Table 4.3)")
    C = model.parameter(f"C_{name}", C_default if damping is None else damping, "N s/m", 0.0,
                        1e8, f"{name}: {kind} contact damping (Table 4.3)")
    R = model.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
    if face_depth is not None:
        R = R + model.parameter(f"{name}_face_depth", face_depth, "m", 0.0, 0.5,
                                f"{name}: the track's ground face outside R_{name}")
    function = contact_function(kind, terrain, segment_deg, damping_law)
    force_x, force_y, elastic, rear, front, in_contact = model.call(
        function, center, model.velocity(center), K, C, R)
    # the linearised model's input: the terrain raised under this wheel (and its rate) acts on
    # the contact as the centre lowered by as much
    if linear_input:
        model.call_input(f"z_{name}", "m", arg=0, rate_arg=1, index=1, sign=-1.0)
    model.point_force(f"contact_{name}", center, ca.vertcat(force_x, force_y))
    vertical_gap = terrain.height(center[0]) + R - center[1]        # Delta_w on flat ground
    model.element(f"{name}_secant", vertical_gap, elastic, applies_force=False)
    model.output(f"{name}_force", ca.sqrt(force_x ** 2 + force_y ** 2), "N",
                 f"{name}: net footprint force")
    model.output(f"{name}_Fx", force_x, "N", f"{name}: fore-aft footprint force")
    model.output(f"{name}_Fy", force_y, "N", f"{name}: vertical footprint force")
    model.output(f"{name}_patch_deg", ca.if_else(in_contact, (front - rear) * 180 / np.pi, 0), "deg",
                 f"{name}: contact patch angle")
    model.output(f"{name}_contact", ca.if_else(in_contact, 1, 0), "-",
                 f"{name}: 1 on the ground, 0 lifted off it")
    return Contact(name, force_x, force_y, elastic, rear, front, in_contact, center, R)


_FUNCTIONS: dict = {}


def contact_function(kind, terrain: Profile, segment_deg=2.0,
                     damping_law="patch-deflection") -> ca.Function:
    """(center, center velocity, K, C, R) -> (F_x, F_y, elastic F_y, psi_rear, psi_front, in
    contact) for one wheel model on one terrain (`damping_law`: the radial springs' rate,
    DAMPING_LAWS; the other models ignore it).

    The ray-based models give the kernel their Jacobian d(F_x, F_y)/d(center, velocity)
    themselves: the model's formulas are differentiated with respect to the ray rows (two
    reverse sweeps over arithmetic), and chained with each ray's derivatives, which follow from
    its slope and curvature (x_k' = X', h_k' = s_k X', s_k' = kappa_k X', y_k' = s_k X' - Y',
    y rate_k' = kappa_k Xdot X' + s_k Xdot' - Ydot'). The rays are looked up once; CasADi's own
    differentiation of the mapped rays would repeat every look-up in every sweep (5 per ray).
    With a C compiler the rays come from the C kernel, and the radial springs (RADIAL_KERNEL)
    are a C kernel of their own, values and Jacobian (rim_radial.c); CasADi cannot
    differentiate either, so the same formulas on CasADi's rays are the differentiable twin
    (never_inlined). With a C compiler the Function reads the installed course
    (components/terrain.py), one for every course; this installs `terrain`."""
    if kind not in RADIAL_KERNEL:
        damping_law = "patch-deflection"          # their damping is their own (App. I)
    key = (kind, terrain_key(terrain), segment_deg, ray_kernel_available(), damping_law)
    terrain.install()                # what it is asked for is what a numeric call reads
    if key not in _FUNCTIONS:
        center, velocity = ca.SX.sym("center", 2), ca.SX.sym("velocity", 2)
        K, C, R = ca.SX.sym("K"), ca.SX.sym("C"), ca.SX.sym("R")
        # the name tells the C-kernel and the CasADi builds apart: the kernel's registries of
        # twins and Jacobians (core.model.never_inlined) are by name
        law = "" if damping_law == "patch-deflection" else "_midpoint"
        name = (f"contact_{kind}{law}_{key[1]}_{int(segment_deg * 100)}"
                f"{'' if ray_kernel_available() else '_vm'}").replace("-", "_")
        names = (["center", "velocity", "K", "C", "R"],
                 ["F_x", "F_y", "elastic", "psi_rear", "psi_front", "in_contact"])
        inputs = [center, velocity, K, C, R]
        if kind == "point":
            _FUNCTIONS[key] = never_inlined(name, inputs,
                                            list(_point(center, velocity, R, K, C, terrain)),
                                            *names)
            return _FUNCTIONS[key]
        half_range = ray_reach_deg(kind, segment_deg)
        n = ray_angles(segment_deg, half_range).size
        rows = [ca.SX.sym(label, 1, n) for label in ("x", "h", "s", "y", "y_rate")]
        sampler = RimSampler(center, velocity, R, rows, segment_deg, half_range)
        if kind in RADIAL_KERNEL:
            outputs = list(_radial_spring(kind, sampler, K, C, R, terrain, damping_law))
        else:
            build = {"tread-band": _tread_band, "fixed-footprint": _fixed_footprint,
                     "adaptive-footprint": _adaptive_footprint}[kind]
            outputs = list(build(kind, sampler, K, C, R))
        forces = ca.vertcat(outputs[0], outputs[1])
        state = ca.vertcat(center, velocity)
        by_row = ca.jacobian(forces, ca.vertcat(*[r.T for r in rows]), {"allow_forward": False})
        J_x, J_h, J_s, J_y, J_rate = (by_row[:, k * n:(k + 1) * n] for k in range(5))
        symbols = ca.vertcat(*[r.T for r in rows])
        along = lambda J, weights: ca.mtimes(J, weights.T)          # sum over the rays

        def with_rays(kernel, jacobian=True):
            """The outputs (and D) on rays looked up by the C kernel or by CasADi."""
            *values, curvature = ray_values(terrain, center, velocity, R, segment_deg,
                                            half_range, kernel)
            slope = values[2]
            D = [ca.jacobian(forces, state) + ca.horzcat(
                along(J_x, ca.DM.ones(1, n)) + along(J_h + J_y, slope)
                + along(J_s + velocity[0] * J_rate, curvature),
                -along(J_y, ca.DM.ones(1, n)), along(J_rate, slope),
                -along(J_rate, ca.DM.ones(1, n)))] if jacobian else []
            return ca.substitute([*outputs, *D], [symbols], [ca.vertcat(*[v.T for v in values])])

        # A rim wholly above the course's highest point touches nothing: every output and the
        # Jacobian are zero, and the rays are not evaluated (a Switch skips the branch). On the
        # M113A1 that is the sprocket and the idler nearly always: two of seven contacts.
        # (An MX graph: only there is a conditional a branch that is skipped, a Switch.)
        args = [ca.MX.sym(label, a.sparsity()) for label, a in zip(names[0], inputs)]
        may_touch = args[0][1] - args[4] <= terrain.top(args[0][1])

        def gated(label, outputs):
            engaged = ca.Function.conditional(f"{name}_{label}_if_touching",
                                              ca.Function(f"{name}_{label}", inputs, outputs))
            return engaged(may_touch, *args)

        radial = ([_radial_kernel(kind, sampler.psi, jacobian, damping_law)
                   for jacobian in (False, True)]
                  if kind in RADIAL_KERNEL and ray_kernel_available() else [None])
        if None not in radial:
            values, fast = radial[0](*inputs), radial[1](*inputs)
        else:
            fast = with_rays(kernel=True)
            values = fast[:-1]
        differentiable = (gated("values_differentiable",
                                with_rays(kernel=False, jacobian=False))
                          if ray_kernel_available() else None)
        # the C kernel's build failed although there is a compiler (a warning said so): the
        # CasADi formulas serve, under a name of their own, and are not kept (the next model
        # tries the kernel again)
        degraded = kind in RADIAL_KERNEL and ray_kernel_available() and None in radial
        function = never_inlined(name + ("_formulas" if degraded else ""), args,
                                 gated("values", values), *names,
                                 jacobian=((0, 1), (0, 1), gated("jacobian", fast)),
                                 differentiable=differentiable)
        if degraded:
            return function
        _FUNCTIONS[key] = function
    return _FUNCTIONS[key]


def _clip(in_contact, total):
    """Contact cannot pull: the force is max(0, .) in contact and zero out of it."""
    return ca.if_else(in_contact, ca.fmax(total, 0), 0)


def _point(center, velocity, R, K, C, terrain):
    """Vertical spring/dashpot on the penetration under the centre (eqs I.1-I.3); the force is
    normal to the terrain, its fore-aft part F tan(gamma) — the virtual work of a spring along
    delta. At delta = 0 the contact is engaged with zero force."""
    height, slope, _ = terrain.surface(center[0])
    delta = height - (center[1] - R)                                              # eq I.2
    in_contact = delta >= 0
    force = _clip(in_contact, K * delta + C * (slope * velocity[0] - velocity[1]))
    zero = ca.SX(0)
    return (-force * slope, force, ca.if_else(in_contact, K * delta, 0), zero, zero, in_contact)


def _tread_band(kind, sampler, K, C, R):
    """The roller of radius R touches where its penetration is largest (eqs I.4-I.5)."""
    delta = ca.mmax(sampler.y)
    deepest = ca.if_else(sampler.y >= delta, 1, 0)
    count = ca.sum2(deepest)
    slope = ca.sum2(deepest * sampler.slope) / count
    delta_rate = ca.sum2(deepest * sampler.y_rate) / count
    in_contact = delta >= 0
    force = _clip(in_contact, K * delta + C * delta_rate)
    return (-force * slope, force, ca.if_else(in_contact, K * delta, 0), sampler.rear,
            sampler.front, in_contact)


def _fixed_footprint(kind, sampler, K, C, R):
    """Vertical springs K and dashpots C per segment over |psi| <= asin(L / 2R), L = R (I.7)."""
    engaged = sampler.y >= 0
    force = _clip(engaged, K * sampler.y + C * sampler.y_rate)                   # eq I.9
    return (-ca.sum2(force * sampler.slope), ca.sum2(force),
            ca.sum2(ca.if_else(engaged, K * sampler.y, 0)), sampler.rear, sampler.front,
            sampler.in_contact)


def _adaptive_footprint(kind, sampler, K, C, R):
    """Radial springs along every ray of the lower rim: radial deflection y_k / cos psi_k (I.16),
    force along the ray onto the centre, components F sin psi, F cos psi (I.14)."""
    engaged = sampler.y >= 0
    force = _clip(engaged, (K * sampler.y + C * sampler.y_rate) / sampler.cos)  # eq I.15
    return (-ca.sum2(force * sampler.sin), ca.sum2(force * sampler.cos),
            ca.sum2(ca.if_else(engaged, K * sampler.y, 0)), sampler.rear, sampler.front,
            sampler.in_contact)


def _radial_spring(kind, sampler, K, C, R, terrain, damping_law="patch-deflection"):
    """Continuous radial spring: F = 2 K R (sin a - a cos a) normal to the chord P1P2 (eq 2.24),
    plus damping C on a rate r_w (eqs 2.28-2.30) by `damping_law`: the exact rate of the centre's
    normal deflection R (1 - cos a), R sin a times the patch's half-angle rate, or the
    terrain-imposed rate at the patch's mid-point (module docstring). The
    adaptive variant (eq 4.2) adds K psi_step sum_k (dA_k - dI_k) cos(psi_k - mid) over the rays
    inside the patch, dA the radial distance from rim to terrain along the ray (terrain locally
    straight at slope s = tan gamma: max(y, 0) cos(gamma) / cos(psi - gamma) = max(y, 0) /
    (cos psi + s sin psi), eq 4.4) and dI that to the chord (R - R cos a / cos(psi - mid), eq
    4.5); on a straight patch dA = dI and the two models agree. The idealised model's chord runs
    from the first to the last contact point, so when a second patch appears (the wheel on flat
    ground touching an obstacle) its force jumps; in the adaptive model the rays over the gap
    have no actual deflection, the correction removes their idealised share, and the force stays
    continuous."""
    a, mid = sampler.half_angle, sampler.mid
    cos_a, sin_a, cos_mid, sin_mid = ca.cos(a), ca.sin(a), ca.cos(mid), ca.sin(mid)
    elastic = 2 * K * R * (sin_a - a * cos_a)                                     # eq 2.24
    if kind == "adaptive-spring":
        psi, sin, cos, s = ca.DM(sampler.psi[None, :]), sampler.sin, sampler.cos, sampler.slope
        inside = ca.logic_and(psi >= sampler.rear, psi <= sampler.front)
        # eq 4.4: a ray that does not touch has no actual deflection (so over a gap between two
        # patches the correction removes the chord's over-estimate, as sec 4.2.1 says); it is
        # singular where a ray runs parallel to a steep facet (a half-round's flank): keep the
        # ray within 84° of the facet normal (cos(psi - gamma) >= 0.1) and the deflection within
        # the radius.
        actual = ca.fmin(ca.fmax(sampler.y, 0)
                         / ca.fmax(cos + s * sin, 0.1 * ca.sqrt(1 + s ** 2)), R)
        cos_to_mid = cos * cos_mid + sin * sin_mid                                # cos(psi - mid)
        ideal = R - R * cos_a / cos_to_mid                                        # eq 4.5
        elastic = elastic + K * sampler.step * ca.sum2(
            ca.if_else(inside, (actual - ideal) * cos_to_mid, 0))
    if damping_law == "terrain-midpoint":
        # eqs 2.28-2.29: the terrain-imposed rate at the patch's mid-point, the chord P1P2's
        x_mid = sampler.center[0] + 0.5 * R * (ca.sin(sampler.front) + ca.sin(sampler.rear))
        s_mid = terrain.slope(x_mid)
        rate = (sampler.velocity[0] * s_mid - sampler.velocity[1]) / ca.sqrt(1 + s_mid ** 2)
        damping = C * rate
    else:
        damping = C * R * sin_a * sampler.half_angle_rate   # d/dt R (1 - cos a), the chord's
    force = _clip(sampler.in_contact, elastic + damping)
    return (-force * sin_mid, force * cos_mid,
            ca.if_else(sampler.in_contact, ca.fmax(elastic, 0), 0) * cos_mid,
            sampler.rear, sampler.front, sampler.in_contact)


class PointContactWheel:
    """Point contact as a stand-alone component (kept for simple layouts and the kernel demo)."""

    def __init__(self, model: Model, name: str, center, radius: float, stiffness: float,
                 damping: float, terrain: Profile):
        self.contact = wheel_contact(model, name, "point", center, radius, terrain, stiffness,
                                     damping)
