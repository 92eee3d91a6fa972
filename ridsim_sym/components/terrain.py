"""Rigid terrain profiles (thesis sec 2.3.2) and the built-in courses.

A profile is piecewise linear through (x, y) points, extended flat to x = -1000 m and +1000 m,
and enters the symbolic model as a CasADi linear interpolant, so terrain heights and slopes are
part of the compiled graph. x = 0 is the start of the rough section.
"""
from __future__ import annotations

import csv
import hashlib
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import InputError
from .forces import validated_points

EXTENT = 1000.0   # m: the profile is extended flat to +-EXTENT (sec 2.3.2)


@dataclass
class Profile:
    name: str
    x: np.ndarray
    y: np.ndarray
    feature_length: float      # m: shortest terrain feature the integrator must resolve
    synthetic: bool = False
    description: str = ""

    def __post_init__(self):
        self.x, self.y = validated_points(f"course {self.name}", self.x, self.y)
        if self.x[0] <= -EXTENT or self.x[-1] >= EXTENT:
            raise InputError(f"course {self.name}: x must lie inside (-{EXTENT:g}, {EXTENT:g}) m")
        self._interpolant = None
        self._slope = None
        # A C identifier from the name and the points: equal profiles give equal names, so a
        # rebuilt model hashes to the same compiled library.
        digest = hashlib.sha1(self.x.tobytes() + self.y.tobytes()).hexdigest()[:8]
        self.identifier = f"{_identifier(self.name)}_{digest}"

    @property
    def length(self) -> float:
        return float(self.x[-1] - self.x[0])

    def height(self, x):
        """Terrain elevation at x (numeric or symbolic)."""
        if self._interpolant is None:
            xs = np.concatenate([[-EXTENT], self.x, [EXTENT]])
            ys = np.concatenate([[self.y[0]], self.y, [self.y[-1]]])
            self._interpolant = ca.interpolant(f"terrain_{self.identifier}", "linear",
                                               [xs], ys)
        return self._interpolant(x)

    def slope(self, x):
        """Terrain slope dY/dX at x (piecewise constant: the segment's slope)."""
        if self._slope is None:
            xs = ca.SX.sym("x")
            self._slope = ca.Function(f"slope_{self.identifier}", [xs],
                                      [ca.jacobian(self.height(xs), xs)])
        return self._slope(x)

    def spec(self) -> dict:
        return {"name": self.name, "length_m": self.length, "points": int(self.x.size),
                "feature_length_m": self.feature_length, "synthetic": self.synthetic,
                "description": self.description}


def flat(length=10.0) -> Profile:
    return Profile("flat", [0.0, length], [0.0, 0.0], feature_length=length, description="level ground")


def half_round(radius: float, name: str, segment_deg: float = 2.0) -> Profile:
    """A half-round obstacle (concrete-filled pipe cut in half) starting at x = 0 (Table 3.1)."""
    angles = np.radians(np.arange(180.0, -1e-9, -segment_deg))
    x = radius + radius * np.cos(angles)
    y = radius * np.sin(angles)
    y[0] = y[-1] = 0.0
    x = np.concatenate([x, [2 * radius + 10.0]])
    y = np.concatenate([y, [0.0]])
    return Profile(name, x, y, feature_length=radius,
                   description=f"half-round obstacle, radius {radius:g} m, polygon of "
                               f"{segment_deg:g} deg segments")


def sine(wavelength=0.76, peak_to_peak=0.14, length=121.5, spacing=0.0635) -> Profile:
    """LETE sine course (Table 3.1): profile points every 2.5 in."""
    x = np.arange(0.0, length + 1e-9, spacing)
    y = 0.5 * peak_to_peak * (1 - np.cos(2 * np.pi * x / wavelength))
    return Profile("sine", x, y, feature_length=spacing,
                   description=f"sine course, wavelength {wavelength:g} m, {peak_to_peak:g} m "
                               f"peak-to-peak, {length:g} m, points every {spacing:g} m")


def triangle_bump(height=0.25, base=2.0) -> Profile:
    """Triangular bump of sec 6.4 (SFAV and M923)."""
    return Profile("triangle-bump", [0.0, base / 2, base, base + 10.0], [0.0, height, 0.0, 0.0],
                   feature_length=base / 2,
                   description=f"triangular bump, height {height:g} m, base {base:g} m")


# ISO 8608: Gd(n) = Gd(n0) (n / n0)^-2 with n0 = 0.1 cycle/m; class geometric means (m^3).
ISO_8608_CLASSES = {c: 16e-6 * 4 ** k for k, c in enumerate("ABCDEFGH")}
DETREND_WAVELENGTH = 3.0   # m: NRMM "rms roughness" removes wavelengths longer than about this


def random_profile(name, length, spacing, rms=None, iso_class=None, seed=0,
                   description="") -> Profile:
    """Seeded synthetic random profile: a sum of cosines with amplitudes sqrt(2 Gd(n_i) dn) and
    uniform random phases (ISO 8608 shape, Gd ∝ n^-2, wavelengths 10 m and shorter), on the grid
    of `spacing`. With `rms`, the
    amplitudes are scaled so that the rms elevation after removing wavelengths longer than
    DETREND_WAVELENGTH (a zero-phase high-pass, as "rms roughness" is understood in US Army/NRMM
    practice — the exact filter is not confirmed) equals `rms`. Labelled synthetic everywhere."""
    if (rms is None) == (iso_class is None):
        raise InputError("random profile: give exactly one of rms or iso_class")
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, length + 1e-9, spacing)
    dn = 1.0 / length
    # From n0 = 0.1 cycle/m (10 m wavelength: longer waves are grade, not roughness, and would
    # dominate an n^-2 spectrum over 70 m) up to the grid's Nyquist frequency.
    n = np.arange(int(np.ceil(0.1 / dn)), int(0.5 / spacing / dn) + 1) * dn
    gd0 = ISO_8608_CLASSES[iso_class] if iso_class else ISO_8608_CLASSES["D"]
    amplitude = np.sqrt(2 * gd0 * (n / 0.1) ** -2 * dn)
    phase = rng.uniform(0, 2 * np.pi, n.size)
    y = (amplitude[:, None] * np.cos(2 * np.pi * n[:, None] * x[None, :] + phase[:, None])).sum(0)
    if rms is not None:
        y *= rms / detrended_rms(x, y)
    y -= y[0]                                         # start level with the flat run-in
    label = f"SYNTHETIC ({'rms ' + format(rms, 'g') + ' m' if rms else 'ISO 8608 class ' + iso_class}" \
            f", seed {seed})"
    return Profile(name, x, y, feature_length=spacing, synthetic=True,
                   description=f"{description} {label}".strip())


def detrended_rms(x, y, wavelength=DETREND_WAVELENGTH) -> float:
    """Rms of the elevation after a zero-phase high-pass removing wavelengths > `wavelength`."""
    import scipy.signal
    fs = 1.0 / (x[1] - x[0])
    sos = scipy.signal.butter(2, 1.0 / wavelength, btype="highpass", fs=fs, output="sos")
    return float(np.sqrt(np.mean(scipy.signal.sosfiltfilt(sos, y) ** 2)))


COURSES = {
    "flat": flat,
    "half-round-6in": lambda: half_round(0.1524, "half-round-6in"),
    "half-round-8in": lambda: half_round(0.2032, "half-round-8in"),
    "sine": sine,
    "triangle-bump": triangle_bump,
    "lete48": lambda: random_profile("lete48", 70.0, 0.3048, rms=0.059, seed=48,
                                     description="LETE48 random course, 70 m, points every 12 in:"),
    "belgian-pave": lambda: random_profile("belgian-pave", 243.0, 0.3048, rms=0.012, seed=243,
                                           description="Belgian pave, 243 m, points every 12 in:"),
}


def course(name_or_path: str) -> Profile:
    """A built-in course by name, or a CSV profile file (columns x, y in metres)."""
    if name_or_path in COURSES:
        return COURSES[name_or_path]()
    path = Path(name_or_path)
    if path.suffix.lower() == ".csv" or path.exists():
        return load_csv(path)
    raise InputError(f"unknown course {name_or_path!r}: use one of {', '.join(COURSES)} "
                     f"or a CSV file with x, y columns in metres")


def load_csv(path: Path) -> Profile:
    try:
        with open(path, newline="") as handle:
            rows = [row for row in csv.reader(handle) if row and not row[0].lstrip().startswith("#")]
    except OSError as error:
        raise InputError(f"cannot read course file {path}: {error.strerror}") from None
    if rows and not _is_number(rows[0][0]):
        rows = rows[1:]                                   # header line
    try:
        x, y = np.array([[float(r[0]), float(r[1])] for r in rows]).T
    except (ValueError, IndexError):
        raise InputError(f"course file {path}: every line needs two numbers x, y (metres)") from None
    spacing = float(np.median(np.diff(x))) if x.size > 1 else 1.0
    return Profile(path.stem, x, y, feature_length=max(2 * spacing, 1e-3),
                   description=f"profile read from {path}")


def _is_number(text) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _identifier(name: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in name)
