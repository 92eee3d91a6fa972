"""Wheel/track-terrain contact: one rim-sampling kernel and the six wheel models of the thesis.

RimSampler (shared by every model and by the track): rays from the wheel centre every
`segment_deg` (2° by default, the thesis's segmentation angle) over the lower rim, psi from -90°
(rear) to +90° (front), measured from the downward vertical, counter-clockwise positive. For each
ray: the rim point (X + R sin psi, Y - R cos psi), the terrain height under it (the profile's
interpolant), and the vertical penetration y_k = Y_p - (Y - R cos psi) (> 0 inside the terrain).
The rear and front contact points P1, P2 are found at ray resolution and refined by the exact
circle-line intersection (eqs 2.37-2.38) with the terrain chord between the two rays that
bracket each crossing, so the patch is exact on straight terrain and moves continuously with the
wheel (an integrator needs forces continuous in the state).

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

The variational models (point, tread band, fixed footprint) are force elements (virtual work
gives their fore-aft components, F tan(gamma)); the other three apply the thesis's force
formulas at the wheel centre. Every model declares one stiffness entry for the secant
("iterative stiffness") matrix: its elastic vertical force over the centre's vertical deflection
(eqs 2.83, I.21).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core import Model
from ..errors import InputError
from .terrain import Profile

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
UNITS = {"point": "N/m", "tread-band": "N/m", "fixed-footprint": "N/m per segment",
         "adaptive-footprint": "N/m per segment", "ideal-spring": "N/m/rad",
         "adaptive-spring": "N/m/rad"}


class RimSampler:
    """Rays over the lower rim of one wheel; see the module docstring."""

    def __init__(self, center, radius, terrain: Profile, segment_deg=2.0, half_range_deg=90.0):
        steps = int(round(half_range_deg / segment_deg))
        self.psi = np.radians(segment_deg) * np.arange(-steps, steps + 1)
        self.step = np.radians(segment_deg)
        self.center, self.radius = center, radius
        X, Y = center[0], center[1]
        self.x = [X + radius * np.sin(p) for p in self.psi]
        self.height = [terrain.height(x) for x in self.x]
        self.slope = [terrain.slope(x) for x in self.x]
        self.y = [h - (Y - radius * np.cos(p)) for h, p in zip(self.height, self.psi)]
        self.in_contact = ca.mmax(ca.vertcat(*self.y)) >= 0
        self.rear, self.front = self._crossings()
        self.half_angle = 0.5 * (self.front - self.rear)          # alpha: half the patch angle
        self.mid = 0.5 * (self.front + self.rear)                 # ray normal to the chord P1P2

    def _crossings(self):
        y, psi, n = self.y, self.psi, len(self.psi)
        front = rear = ca.SX(0)
        for k in range(n):                        # scanning rear -> front: last hit wins
            candidate = psi[k] if k == n - 1 else self._crossing(k, k + 1)
            front = ca.if_else(y[k] >= 0, candidate, front)
        for k in reversed(range(n)):              # scanning front -> rear
            candidate = psi[k] if k == 0 else self._crossing(k, k - 1)
            rear = ca.if_else(y[k] >= 0, candidate, rear)
        return rear, front

    def _crossing(self, inside, outside):
        """Where the rim leaves the terrain between ray `inside` (rim below the terrain) and ray
        `outside`: the circle-line intersection (eqs 2.37-2.38) with the terrain chord through
        the two rays' terrain points (exact on a straight stretch). The inside terrain point lies
        within the circle, so exactly one root lies on the chord; if the outside ray is inside
        too, the crossing is not here and the inside ray's angle stands."""
        C = self.center
        A = ca.vertcat(self.x[inside], self.height[inside]) - C
        d = ca.vertcat(self.x[outside], self.height[outside]) - C - A
        a, b, c = ca.dot(d, d), 2 * ca.dot(d, A), ca.dot(A, A) - self.radius ** 2
        s = (-b + ca.sqrt(ca.fmax(b * b - 4 * a * c, 0))) / (2 * a)
        point = A + s * d
        angle = ca.atan2(point[0], -point[1])
        return ca.if_else(self.y[outside] < 0, angle, self.psi[inside])

    def rim_point(self, psi):
        return self.center + self.radius * ca.vertcat(ca.sin(psi), -ca.cos(psi))

    @property
    def contact_points(self):
        """(P1 rear, P2 front) on the rim; both at the bottom of the rim when out of contact."""
        return self.rim_point(self.rear), self.rim_point(self.front)


@dataclass
class Contact:
    """What a wheel model gives the rest of the vehicle: its sampler and force components."""

    name: str
    sampler: RimSampler | None
    force_x: ca.SX
    force_y: ca.SX
    elastic_vertical: ca.SX        # elastic vertical force: the secant matrix's wheel spring


def wheel_contact(model: Model, name: str, kind: str, center, radius: float, terrain: Profile,
                  stiffness: float | None = None, damping: float | None = None,
                  segment_deg: float = 2.0, constants=ROAD_WHEEL) -> Contact:
    """Declare the contact of one wheel with the terrain by the model `kind` (CLI names)."""
    if kind not in MODELS:
        raise InputError(f"unknown wheel model {kind!r}: use one of {', '.join(MODELS)}")
    K_default, C_default = constants[kind]
    K = model.parameter(f"K_{name}", K_default if stiffness is None else stiffness, UNITS[kind],
                        0.0, 1e10, f"{name}: {kind} contact stiffness (Table 4.3)")
    C = model.parameter(f"C_{name}", C_default if damping is None else damping, "N s/m", 0.0,
                        1e8, f"{name}: {kind} contact damping (Table 4.3)")
    R = model.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
    build = {"point": _point, "tread-band": _tread_band, "fixed-footprint": _fixed_footprint,
             "adaptive-footprint": _adaptive_footprint, "ideal-spring": _radial_spring,
             "adaptive-spring": _radial_spring}[kind]
    contact = build(model, name, kind, center, R, K, C, terrain, segment_deg)
    vertical_gap = terrain.height(center[0]) + R - center[1]        # Delta_w on flat ground
    model.element(f"{name}_secant", vertical_gap, contact.elastic_vertical, applies_force=False)
    model.output(f"{name}_force", ca.sqrt(contact.force_x ** 2 + contact.force_y ** 2), "N",
                 f"{name}: net footprint force")
    model.output(f"{name}_Fx", contact.force_x, "N", f"{name}: fore-aft footprint force")
    model.output(f"{name}_Fy", contact.force_y, "N", f"{name}: vertical footprint force")
    if contact.sampler is not None:
        model.output(f"{name}_patch_deg", ca.if_else(contact.sampler.in_contact,
                                                     np.degrees(2.0) * contact.sampler.half_angle, 0),
                     "deg", f"{name}: contact patch angle")
    return contact


def _clip(in_contact, total):
    """Contact cannot pull: the force is max(0, .) in contact and zero out of it."""
    return ca.if_else(in_contact, ca.fmax(total, 0), 0)


def _point(model, name, kind, center, R, K, C, terrain, segment_deg):
    delta = terrain.height(center[0]) - (center[1] - R)                           # eq I.2
    return _vertical_element(model, name, delta, terrain.slope(center[0]), K, C, None)


def _tread_band(model, name, kind, center, R, K, C, terrain, segment_deg):
    """The roller of radius R touches where its penetration is largest (eqs I.4-I.5)."""
    sampler = RimSampler(center, R, terrain, segment_deg)
    delta, slope = sampler.y[0], sampler.slope[0]
    for y, s in zip(sampler.y[1:], sampler.slope[1:]):
        deeper = y > delta
        delta, slope = ca.if_else(deeper, y, delta), ca.if_else(deeper, s, slope)
    return _vertical_element(model, name, delta, slope, K, C, sampler)


def _vertical_element(model, name, delta, slope, K, C, sampler):
    in_contact = delta >= 0        # at delta = 0 the contact is engaged with zero force
    elastic = ca.if_else(in_contact, K * delta, 0)
    force = _clip(in_contact, K * delta + C * model.velocity(delta))
    model.element(f"contact_{name}", delta, elastic, force - elastic,
                  energy=ca.if_else(in_contact, 0.5 * K * delta ** 2, 0), in_secant=False)
    return Contact(name, sampler, -force * slope, force, elastic)   # normal to the terrain


def _fixed_footprint(model, name, kind, center, R, K, C, terrain, segment_deg):
    """Vertical springs K and dashpots C per segment over |psi| <= asin(L / 2R), L = R (I.7)."""
    sampler = RimSampler(center, R, terrain, segment_deg, half_range_deg=np.degrees(np.arcsin(0.5)))
    force_x = force_y = elastic_y = ca.SX(0)
    for k, (y, slope) in enumerate(zip(sampler.y, sampler.slope)):
        engaged = y >= 0
        elastic = ca.if_else(engaged, K * y, 0)
        force = _clip(engaged, K * y + C * model.velocity(y))                   # eq I.9
        model.element(f"contact_{name}_{k}", y, elastic, force - elastic, in_secant=False)
        force_x, force_y, elastic_y = force_x - force * slope, force_y + force, elastic_y + elastic
    return Contact(name, sampler, force_x, force_y, elastic_y)


def _adaptive_footprint(model, name, kind, center, R, K, C, terrain, segment_deg):
    """Radial springs along every ray of the lower rim: radial deflection y_k / cos psi_k (I.16),
    force along the ray onto the centre, components F sin psi, F cos psi (I.14)."""
    sampler = RimSampler(center, R, terrain, segment_deg, half_range_deg=90.0 - segment_deg)
    force_x = force_y = elastic_y = ca.SX(0)
    for psi, y in zip(sampler.psi, sampler.y):
        radial = y / np.cos(psi)
        engaged = y >= 0
        force = _clip(engaged, K * radial + C * model.velocity(radial))         # eq I.15
        force_x -= force * np.sin(psi)
        force_y += force * np.cos(psi)
        elastic_y += ca.if_else(engaged, K * radial, 0) * np.cos(psi)
    model.point_force(f"contact_{name}", center, ca.vertcat(force_x, force_y))
    return Contact(name, sampler, force_x, force_y, elastic_y)


def _radial_spring(model, name, kind, center, R, K, C, terrain, segment_deg):
    """Continuous radial spring: F = 2 K R (sin a - a cos a) normal to the chord P1P2 (eq 2.24),
    plus damping C on the rate of the centre's normal deflection R (1 - cos a) (eqs 2.28-2.30,
    here the exact rate of that deflection). The adaptive variant (eq 4.2) adds
    K psi_step sum_k (dA_k - dI_k) cos(psi_k - mid) over the rays inside the patch, dA the
    radial distance from rim to terrain along the ray (terrain locally straight at slope gamma:
    max(y, 0) cos(gamma) / cos(psi - gamma), eq 4.4) and dI that to the chord (R - R cos a / cos(psi -
    mid), eq 4.5); on a straight patch dA = dI and the two models agree. The idealised model's
    chord runs from the first to the last contact point, so when a second patch appears (the
    wheel on flat ground touching an obstacle) its force jumps; in the adaptive model the rays
    over the gap have no actual deflection, the correction removes their idealised share, and the
    force stays continuous."""
    sampler = RimSampler(center, R, terrain, segment_deg)
    a, mid = sampler.half_angle, sampler.mid
    elastic = 2 * K * R * (ca.sin(a) - a * ca.cos(a))                            # eq 2.24
    if kind == "adaptive-spring":
        correction = ca.SX(0)
        for psi, y, slope in zip(sampler.psi, sampler.y, sampler.slope):
            gamma = ca.atan(slope)
            inside = ca.logic_and(psi >= sampler.rear, psi <= sampler.front)
            # eq 4.4: a ray that does not touch has no actual deflection (so over a gap between
            # two patches the correction removes the chord's over-estimate, as sec 4.2.1 says);
            # it is singular where a ray runs parallel to a steep facet (a half-round's flank):
            # keep the ray within 84° of the facet normal and the deflection within the radius.
            actual = ca.fmin(ca.fmax(y, 0) * ca.cos(gamma) / ca.fmax(ca.cos(psi - gamma), 0.1), R)
            ideal = R - R * ca.cos(a) / ca.cos(psi - mid)
            correction += ca.if_else(inside, (actual - ideal) * ca.cos(psi - mid), 0)
        elastic = elastic + K * sampler.step * correction
    normal_deflection = R * (1 - ca.cos(a))
    force = _clip(sampler.in_contact, elastic + C * model.velocity(normal_deflection))
    direction = ca.vertcat(-ca.sin(mid), ca.cos(mid))          # from the patch onto the centre
    model.point_force(f"contact_{name}", center, force * direction)
    return Contact(name, sampler, force * direction[0], force * direction[1],
                   ca.if_else(sampler.in_contact, ca.fmax(elastic, 0), 0) * ca.cos(mid))


class PointContactWheel:
    """Point contact as a stand-alone component (kept for simple layouts and the kernel demo)."""

    def __init__(self, model: Model, name: str, center, radius: float, stiffness: float,
                 damping: float, terrain: Profile):
        self.contact = wheel_contact(model, name, "point", center, radius, terrain, stiffness,
                                     damping)
