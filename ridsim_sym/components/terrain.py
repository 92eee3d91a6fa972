"""Rigid terrain profiles (thesis sec 2.3.2) and the built-in courses.

A profile is piecewise linear through (x, y) points, extended flat to x = -1000 m and +1000 m.
x = 0 is the start of the rough section.

Every vertex is rounded by a parabolic fillet over +-delta in x (delta = `fillet`, at most a
quarter of either adjacent segment): the surface is the polyline exactly everywhere else, and its
slope is continuous. The thesis takes the slope gamma of the segment under each rim point (eq
4.4), which makes the contact force jump where a rim point crosses a vertex (about 13 N on the
half-round, 300 N on LETE48): an integrator answers a jump in the state with error-test failures.
With the fillet the force is continuous and equal to eq 4.4 on every straight stretch.

How wide (FILLET, 20 mm): a course given as points 0.3 m apart has no kinks in the ground; the
polyline's are an artefact of linear interpolation (a synthetic course is a sum of cosines below
its grid's Nyquist wavenumber, smooth everywhere). The rounding is a reconstruction choice, and
the narrower it is, the sharper the curvature pulse the integrator resolves at every vertex a rim
point crosses (at 5 mm a 0.3 slope change is a 33 mm radius). Measured against 5 mm, both at
rtol 1e-5 (m113a1-B MODEL III unless named): the absorbed power moves -0.41 % on LETE48, -0.85 %
on LETE48 laden (m113a1-A), -0.13 % / -0.12 % on NRMM's 2 in and 1 in courses, -0.18 % on the
pave, +0.34 % on the sine; the seat peak by -1.1 % (LETE48 laden) to +0.6 % (pave); the
right-hand sides of a run fall 22-30 % on the random courses. At a quarter of the 0.3 m spacing
(76 mm) LETE48's absorbed power would fall 5.8 %: the width is kept where the metrics hold. The
half-rounds' 2-degree facets cap it (a quarter of a facet, 1.3-3.5 mm), so the obstacle runs do
not move at all.

The terrain is run-time data. With a C compiler, no profile is compiled into anything: the C
kernels (the wheels' rays and radial springs, the surface at a point that every other graph
calls) read the pieces (`Profile.pieces`) from the process's one terrain table
(terrain_pieces.c), which `Profile.install()` points at a profile's arrays; so one compiled
model per vehicle variant serves every course, and a CSV course of any length is a binary search
(`CompiledModel` installs its course before each use). Without a compiler the profile enters the
graphs as constants: one linear look-up per point (binary search) that gives height, slope and
curvature together (`_surface_function`), each course its own graphs on CasADi's VM.
"""
from __future__ import annotations

import csv
import ctypes
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..core.compile import KERNEL_CFLAGS, c_external, c_library, compiler
from ..errors import InputError
from ..inputs import read_text
from .forces import identifier, validated_points

EXTENT = 1000.0   # m: the profile is extended flat to +-EXTENT (sec 2.3.2)
FILLET = 0.020    # m: half-width in x of the rounding at every vertex (module docstring)


@dataclass
class Profile:
    name: str
    x: np.ndarray
    y: np.ndarray
    feature_length: float      # m: shortest terrain feature the integrator must resolve
    synthetic: bool = False
    description: str = ""
    fillet: float = FILLET
    seed: int | None = None        # the sample, for a synthetic random profile

    def __post_init__(self):
        self.x, self.y = validated_points(f"course {self.name}", self.x, self.y)
        if self.x[0] <= -EXTENT or self.x[-1] >= EXTENT:
            raise InputError(f"course {self.name}: x must lie inside (-{EXTENT:g}, {EXTENT:g}) m")
        if not (np.isfinite(self.fillet) and self.fillet > 0):
            raise InputError(f"course {self.name}: fillet must be a length > 0, got {self.fillet}")
        self._surface = None
        self._pieces = None
        # A C identifier from the name and the points: equal profiles give equal names, so a
        # rebuilt model (on the VM, where the profile is part of the graphs) has the same names.
        digest = hashlib.sha1(self.x.tobytes() + self.y.tobytes()
                              + np.float64(self.fillet).tobytes()).hexdigest()[:8]
        self.identifier = f"{identifier(self.name)}_{digest}"

    @property
    def length(self) -> float:
        return float(self.x[-1] - self.x[0])

    def surface(self, x):
        """(elevation, slope dY/dX, curvature d slope/dX) at x: numbers for numbers (arrays of
        x's shape, from the pieces), expressions for a CasADi symbol (a row of points looked up
        point by point): with a C compiler, calls of the run-time surface, which reads the
        installed profile (and this installs this one: a graph evaluated right after it is
        declared reads its own course), else this profile's look-up."""
        if not isinstance(x, (ca.SX, ca.MX)):
            return self._numeric_surface(np.asarray(ca.DM(x) if isinstance(x, ca.DM) else x,
                                                    dtype=float))
        kernel = run_time_surface()
        if kernel is None:
            if self._surface is None:
                self._surface = _surface_function(self)
            return self._surface(x)
        self.install()
        looked_up = [kernel(x[i]) for i in range(x.numel())]
        return tuple(ca.reshape(ca.vertcat(*[v[k] for v in looked_up]), x.shape)
                     for k in range(3))

    def height(self, x):
        """Terrain elevation at x (numeric or symbolic)."""
        return self.surface(x)[0]

    def slope(self, x):
        """Terrain slope dY/dX at x: continuous, the segment's own away from the vertices."""
        return self.surface(x)[1]

    def top(self, anchor):
        """The highest point of the course, as a graph sees it: a number on the VM, with a C
        compiler a call of the installed course's, anchored to the graph's symbol `anchor`
        (not used; the wheels' gate, components/wheels.py)."""
        kernel = run_time_top()
        if kernel is None:
            return float(np.max(self.y))
        self.install()
        return kernel(anchor)

    def _numeric_surface(self, x):
        starts, a, b, c = self.pieces()
        i = np.maximum(np.searchsorted(starts, x, side="right") - 1, 0)
        u = x - starts[i]
        return a[i] + (b[i] + c[i] * u) * u, b[i] + 2 * c[i] * u, 2 * c[i] + 0 * u

    def pieces(self):
        """The filleted surface as intervals: (starts, a, b, c), h = a + b u + c u^2 with u the
        distance from the interval's start, over the extended profile (-EXTENT, EXTENT). Every
        interior vertex j with a turn gives a fillet piece over its +-delta and then the
        straight rest of segment j; one without a turn only the segment."""
        if self._pieces is None:
            xs = np.concatenate([[-EXTENT], self.x, [EXTENT]])
            ys = np.concatenate([[self.y[0]], self.y, [self.y[-1]]])
            slopes = np.diff(ys) / np.diff(xs)
            dx = np.diff(xs)
            x_j, y_j = xs[1:-1], ys[1:-1]                            # interior vertices
            before, after = slopes[:-1], slopes[1:]
            turn = after - before
            delta = np.where(turn != 0, np.minimum(self.fillet, 0.25 * np.minimum(dx[:-1], dx[1:])),
                             0.0)
            fillet = np.column_stack([x_j - delta, y_j - before * delta, before,
                                      turn / np.where(turn != 0, 4 * delta, 1.0)])
            straight = np.column_stack([x_j + delta, y_j + after * delta, after,
                                        np.zeros_like(x_j)])
            both = np.stack([fillet, straight], axis=1)               # vertex by vertex
            keep = np.column_stack([turn != 0, np.ones_like(turn, dtype=bool)])
            rows = np.vstack([[xs[0], ys[0], slopes[0], 0.0], both[keep]])
            self._pieces = tuple(np.ascontiguousarray(rows[:, k]) for k in range(4))
        return self._pieces

    def install(self):
        """Make this the profile the C kernels read (the process's terrain table); nothing to
        do without a C compiler (the graphs hold the profile) or when it is installed."""
        global _installed
        if _installed is self:                      # (every function taken checks: cheap)
            return
        table = _table()
        if table is None:
            return
        starts, a, b, c = self.pieces()
        pointer = ctypes.POINTER(ctypes.c_double)
        table.n = 0                    # never a count that does not match the arrays
        table.start, table.a, table.b, table.c = (v.ctypes.data_as(pointer)
                                                  for v in (starts, a, b, c))
        table.top = float(np.max(self.y))
        table.n = starts.size
        _installed = self               # keeps the arrays the table points at alive

    def spec(self) -> dict:
        return {"name": self.name, "length_m": self.length, "points": int(self.x.size),
                "feature_length_m": self.feature_length, "fillet_m": self.fillet,
                "synthetic": self.synthetic, "seed": self.seed, "description": self.description}


PIECES_C = Path(__file__).with_name("terrain_pieces.c")
_INTERFACE = ("", "_n_in", "_n_out", "_sparsity_in", "_sparsity_out", "_work")
_NUMBER_TYPES = ["#include <math.h>", "#define casadi_real double",
                 "#define casadi_int long long int"]


class _TerrainTable(ctypes.Structure):
    """ridsim_terrain_table of terrain_pieces.c."""
    _fields_ = [("n", ctypes.c_longlong),
                *((field, ctypes.POINTER(ctypes.c_double)) for field in ("start", "a", "b", "c")),
                ("top", ctypes.c_double)]


_installed: Profile | None = None
# the process's terrain table and the run-time surface and top, loaded together on first use
# (None: not loaded, the graphs hold their course), and the compiler last tried with
_RUN_TIME: dict = {"table": None, "surface": None, "top": None, "tried": ()}


def _run_time(part: str):
    """"table", "surface" or "top" of the run-time terrain: the table's library built and
    loaded globally (so that the kernels' libraries, loaded after it, resolve to it), then the
    surface kernel; all or none. Once loaded they stay; until then each new compiler (or
    RIDSIM_COMPILE turned on) is tried once."""
    found = compiler() if _RUN_TIME["table"] is None else None
    if _RUN_TIME["table"] is None and _RUN_TIME["tried"] != (found,):
        _RUN_TIME["tried"] = (found,)
        source = table_source()
        name = "terrain_table_" + hashlib.sha1(source.encode()).hexdigest()[:10]
        library = c_library(name, source) if found is not None else None
        if library is not None:
            table = _TerrainTable.in_dll(ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL),
                                         "ridsim_terrain_v1")
            kernels = _kernel("terrain", ["SURFACE", "TOP"], [], [])
            if kernels is not None:
                _RUN_TIME.update(table=table, surface=kernels[0], top=kernels[1])
    return _RUN_TIME[part]


def table_source() -> str:
    """The C source that defines the terrain table (ridsim_terrain_v1) the kernels read: the
    process's own library, and an FMU's (fmi/)."""
    return "\n".join([*_NUMBER_TYPES, "#define TERRAIN_TABLE", PIECES_C.read_text()])


def _table() -> _TerrainTable | None:
    return _run_time("table")


def terrain_key(terrain: Profile) -> str:
    """What a terrain-dependent Function is named and cached by: "course", one for every
    course, where the terrain is run-time data (a C compiler), else the profile's identifier."""
    return "course" if _table() is not None else terrain.identifier


def c_array(label, values) -> str:
    return (f"static const casadi_real {label}[{len(values)}] = {{"
            + ", ".join(f"{v!r}" for v in map(float, values)) + "};")


def terrain_kernel(prefix, macros, defines, templates) -> list[ca.Function] | None:
    """The C kernel of the `templates` (paths) after the terrain table's declarations
    (terrain_pieces.c) and `defines`, exporting CasADi's external-function interface under each
    of `macros`' names (one Function each; JAC_<macro> and JAC2_<macro> name its Jacobian and
    the Jacobian's, if the source defines them). None without a working C compiler
    (core.compile.c_external) or a run-time terrain."""
    return None if _table() is None else _kernel(prefix, macros, defines, templates)


def _kernel(prefix, macros, defines, templates) -> list[ca.Function] | None:
    body = "\n".join([*_NUMBER_TYPES, *defines, PIECES_C.read_text(),
                      *(Path(t).read_text() for t in templates)])
    digest = hashlib.sha1((repr(macros) + " ".join(KERNEL_CFLAGS) + body).encode()).hexdigest()[:10]
    names = {macro: f"{prefix}_{macro.lower()}_{digest}" for macro in macros}
    header = "\n".join(f"#define {level}{macro}{suffix.upper()} {jac}{name}{suffix}"
                       for macro, name in names.items() for suffix in _INTERFACE
                       for level, jac in (("", ""), ("JAC_", "jac_"), ("JAC2_", "jac_jac_")))
    return c_external(list(names.values()), header + "\n" + body + "\n")


def run_time_surface() -> ca.Function | None:
    """x -> (height, slope, curvature) of the installed course in C (terrain_pieces.c), with
    its Jacobian and the Jacobian's (CasADi differentiates it); None without a C compiler."""
    return _run_time("surface")


def run_time_top() -> ca.Function | None:
    """x -> the installed course's highest point (whatever x), in C; None without a C
    compiler."""
    return _run_time("top")


CURVATURE_SLIVER = 1e-9   # m (at most 1e-6 of an interval): where the curvature channel changes


def _surface_function(profile: Profile) -> ca.Function:
    """x -> (h, slope, curvature) of the filleted profile by one linear look-up (binary search)
    of three piecewise-linear channels. On an interval h = alpha + beta x + c x^2, so the slope
    s = beta + 2 c x and G = h - x s / 2 = alpha + beta x / 2 are linear there, and continuous
    because h and s are: h = G + x s / 2 exactly. The curvature 2 c is constant on an interval and
    jumps between intervals; each interval's grid ends a sliver (CURVATURE_SLIVER, or a millionth
    of the interval) before the next begins, and the curvature channel changes value across the sliver. G and s
    are exact everywhere, the curvature everywhere but in the slivers; it serves the contact
    Jacobians (d slope/dx), so those need no derivative of the look-up."""
    starts, a, b, c = profile.pieces()
    ends = np.append(starts[1:], 2 * EXTENT)
    last = ends - np.minimum(CURVATURE_SLIVER, 1e-6 * (ends - starts))
    x = np.column_stack([starts, last]).ravel()
    u = np.column_stack([np.zeros_like(starts), last - starts]).ravel()
    a, b, c = (np.repeat(v, 2) for v in (a, b, c))
    h, slope = a + (b + c * u) * u, b + 2 * c * u
    table = np.column_stack([h - 0.5 * x * slope, slope, 2 * c]).ravel()
    lookup = ca.interpolant(f"terrain_{profile.identifier}_lookup", "linear", [x], table,
                            {"lookup_mode": ["binary"]})
    point = ca.SX.sym("x")
    G, slope, curvature = ca.vertsplit(lookup(point))
    return ca.Function(f"terrain_{profile.identifier}", [point],
                       [G + 0.5 * point * slope, slope, curvature],
                       ["x"], ["height", "slope", "curvature"])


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


# ISO 8608: Gd(n) = Gd(n0) (n / n0)^-w with n0 = 0.1 cycle/m, waviness w = 2 for the classes;
# class geometric means Gd(n0) in m^3.
ISO_8608_CLASSES = {c: 16e-6 * 4 ** k for k, c in enumerate("ABCDEFGH")}
ISO_8608_N0 = 0.1          # cycle/m


AMPLITUDES = ("fixed", "rayleigh")


def random_profile(name, length, spacing, rms=None, iso_class=None, waviness=2.0,
                   corner_wavelength=None, seed=0, description="", amplitudes="fixed") -> Profile:
    """Seeded synthetic random profile: a sum of cosines at n_i = i / length (the course's
    length down to the grid's Nyquist wavelength, 2 spacing) with amplitudes sqrt(2 Gd(n_i) dn)
    and uniform random phases,

        Gd(n) = Gd(n0) (n / n0)^-w  n^2 / (n^2 + n_c^2),      n_c = 1 / corner_wavelength,

    ISO 8608's shape (waviness w = 2 for its classes, 1.5-3.5 usual for natural surfaces)
    rolled off below n_c by a first-order high-pass: for w = 2, Gd = C / (n^2 + n_c^2), the
    spectrum of white noise through a first-order filter, the usual time-domain road generator
    (the corner makes the rms finite over long courses; without it, n^-2 puts the rms in the
    longest waves). With `rms` the amplitudes are scaled so that the profile's rms elevation
    about its mean (`rms_roughness`, Table 3.1's definition) equals `rms`; with `iso_class`
    Gd(n0) is the class's mean. Starts level with the flat run-in. Labelled synthetic."""
    if (rms is None) == (iso_class is None):
        raise InputError("random profile: give exactly one of rms or iso_class")
    for label, value in (("length", length), ("spacing", spacing), ("waviness", waviness),
                         ("corner wavelength", 1.0 if corner_wavelength is None
                          else corner_wavelength)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"random profile {name}: {label} must be > 0, got {value}")
    if not WAVINESS_RANGE[0] <= waviness <= WAVINESS_RANGE[1]:     # ISO 8608's is 2
        raise InputError(f"random profile {name}: waviness must lie in {WAVINESS_RANGE[0]:g} .. "
                         f"{WAVINESS_RANGE[1]:g} (ISO 8608: 2), got {waviness:g}")
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, length + 1e-9, spacing)
    dn = 1.0 / length
    n = np.arange(1, int(0.5 / spacing / dn) + 1) * dn
    corner = 0.0 if corner_wavelength is None else 1.0 / corner_wavelength
    gd0 = ISO_8608_CLASSES[iso_class] if iso_class else ISO_8608_CLASSES["D"]
    gd = gd0 * (n / ISO_8608_N0) ** -waviness * n ** 2 / (n ** 2 + corner ** 2)
    amplitude = np.sqrt(2 * gd * dn)
    phase = rng.uniform(0, 2 * np.pi, n.size)
    if amplitudes not in AMPLITUDES:
        raise InputError(f"random profile {name}: amplitudes must be fixed or rayleigh, got "
                         f"{amplitudes!r}")
    expected = float(np.sqrt(np.sum(amplitude ** 2) / 2))        # the spectrum's rms
    if amplitudes == "rayleigh":       # a Gaussian profile's: E[R^2] = 1 line by line
        amplitude = amplitude * rng.rayleigh(1 / np.sqrt(2), n.size)
    y = (amplitude[:, None] * np.cos(2 * np.pi * n[:, None] * x[None, :] + phase[:, None])).sum(0)
    if rms is not None:       # fixed: this sample's rms is the target; rayleigh: the ensemble's
        y *= rms / (rms_roughness(y) if amplitudes == "fixed" else expected)
    y -= y[0]                                         # start level with the flat run-in
    corner_text = "" if corner_wavelength is None else f", roll-off below {corner_wavelength:g} m"
    label = (f"SYNTHETIC ({'rms ' + format(rms, 'g') + ' m' if rms else 'ISO 8608 class ' + iso_class}"
             f", waviness {waviness:g}{corner_text}, seed {seed}"
             f"{', Rayleigh amplitudes' if amplitudes == 'rayleigh' else ''})")
    return Profile(name, x, y, feature_length=spacing, synthetic=True,
                   description=f"{description} {label}".strip(), seed=int(seed))


def rms_roughness(y) -> float:
    """Table 3.1's "rms roughness" of a random or periodic course: the rms elevation about the
    mean. Its sine course row shows it: 0.048 m listed for a sine of about 0.14 m peak to peak
    (rms 0.0495 m about its mean; 0.086 m about its troughs). (The half-rounds' rows, 0.124 and
    0.166 m, are R sqrt(2/3): the rms height over the base length, about the base.)"""
    y = np.asarray(y, dtype=float)
    return float(np.sqrt(np.mean((y - y.mean()) ** 2)))


# The synthetic random courses: Table 3.1's length, spacing and rms roughness, ISO 8608's
# waviness 2, and the corner wavelength of the long-wave roll-off (CORNER_WAVELENGTH): the one
# value calibrated, on the thesis's statements about the laden and unladen M113A1 on LETE48
# (scripts/calibrate_courses.py, docs/calibration_courses.md), and taken for the pave too (LETE
# reported both courses' roughness the same way). Seed 0 of each is the default.
# m (the fit: 7.378 m, on eq 1.7's absorbed power with the track's face depth at the sprocket;
# 6.55 m without that depth, 6.23 m on the NRMM-style filter without it)
CORNER_WAVELENGTH = 7.38
RANDOM_COURSES = {
    "lete48": {"length": 70.0, "spacing": 0.3048, "rms": 0.059, "waviness": 2.0,
               "corner_wavelength": CORNER_WAVELENGTH,
               "description": "LETE48 random course, 70 m, points every 12 in:"},
    "belgian-pave": {"length": 243.0, "spacing": 0.3048, "rms": 0.012, "waviness": 2.0,
                     "corner_wavelength": CORNER_WAVELENGTH,
                     "description": "Belgian pave, 243 m, points every 12 in:"},
}

COURSES = {
    "flat": flat,
    "half-round-6in": lambda: half_round(0.1524, "half-round-6in"),
    "half-round-8in": lambda: half_round(0.2032, "half-round-8in"),
    "sine": sine,
    "triangle-bump": triangle_bump,
    **{name: (lambda name=name: random_course(name)) for name in RANDOM_COURSES},
}


def random_course(name: str, seed: int = 0) -> Profile:
    """Sample `seed` of the synthetic random course `name` (RANDOM_COURSES)."""
    spec = RANDOM_COURSES[name]
    return random_profile(name, spec["length"], spec["spacing"], rms=spec["rms"],
                          waviness=spec["waviness"], corner_wavelength=spec["corner_wavelength"],
                          seed=int(seed), description=spec["description"])


def seeded_course_name(name: str, seed: int) -> str:
    """The parametric name (`random:...`) of sample `seed` of the synthetic course `name`: the
    same profile point for point, for a job that names its courses by text (a study's runs)."""
    spec = RANDOM_COURSES[name]
    return (f"random:{spec['rms']}m:{int(seed)}:waviness={spec['waviness']}:"
            f"corner={spec['corner_wavelength']}m:length={spec['length']}m")


# The parametric random course `random:RMS[:SEED][:waviness=W][:corner=L][:length=L]` (the
# NRMM ride curve's courses): RANDOM_COURSES' calibrated spectral model (ISO 8608 shape, waviness
# 2, roll-off below CORNER_WAVELENGTH) at any rms, in Table 3.1's sense (rms_roughness), on
# Table 3.1's 12 in grid. 500 m: an NRMM ride run at 64 km/h (the M113A1's top speed) covers the
# vehicle's length, the settling time and the stationary window (speeds.STATIONARY_S) in 490 m.
PARAMETRIC_RANDOM = {"length": 500.0, "spacing": 0.3048, "waviness": 2.0,
                     "corner_wavelength": CORNER_WAVELENGTH}
WAVINESS_RANGE = (0.5, 5.0)     # a PSD falling as n^-w: road and off-road surfaces 1.5-3.5
LENGTH_UNITS = {"in": 0.0254, "ft": 0.3048, "mm": 1e-3, "cm": 1e-2, "m": 1.0}
HALF_ROUND_RANGE_M = (0.01, 1.0)
RANDOM_RMS_RANGE_M = (1e-4, 0.5)
PARAMETRIC_HELP = ("half-round:H (height H in inches, or with a unit: 12in, 0.3m), "
                   "random:RMS[:SEED][:waviness=W][:corner=L][:length=L][:amplitudes=rayleigh] "
                   "(rms in inches or with a unit; synthetic: random phases, and with "
                   "amplitudes=rayleigh random amplitudes, so that the rms is the ensemble's)")


def length_value(text: str, what: str, default_unit: str) -> float:
    """A length written as a number with an optional unit (in, ft, mm, cm, m), in metres."""
    match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-z]*)\s*", text)
    unit = match.group(2) or default_unit if match else None
    if unit not in LENGTH_UNITS:
        raise InputError(f"{what}: {text!r} is not a length (a number, optionally with one of "
                         f"{', '.join(LENGTH_UNITS)}; {default_unit} without)")
    return float(match.group(1)) * LENGTH_UNITS[unit]


def _within(value, bounds, what):
    if not bounds[0] <= value <= bounds[1]:
        raise InputError(f"{what} must lie in [{bounds[0]:g}, {bounds[1]:g}] m, got {value:g} m")
    return value


def parametric_course(text: str, seed: int | None = None) -> Profile | None:
    """`half-round:H` or `random:RMS[:SEED][:key=value]` (PARAMETRIC_HELP); None for any other
    name. A seed in the name and a different `seed` argument is an error."""
    kind, _, rest = text.partition(":")
    if kind == "half-round" and rest:
        height = _within(length_value(rest, f"course {text}", "in"), HALF_ROUND_RANGE_M,
                         f"course {text}: the height")
        return half_round(height, text)
    if kind != "random" or not rest:
        return None
    fields = rest.split(":")
    rms = _within(length_value(fields[0], f"course {text}", "in"), RANDOM_RMS_RANGE_M,
                  f"course {text}: the rms")
    spec, named_seed = dict(PARAMETRIC_RANDOM), None
    seen = set()
    for field_text in fields[1:]:
        key, equals, value = field_text.partition("=")
        if equals and key in seen:
            raise InputError(f"course {text}: {key}= is given twice")
        seen.add(key)
        if not equals and key.isdigit() and named_seed is None:
            named_seed = int(key)
        elif key == "waviness" and equals and _is_number(value):
            spec["waviness"] = float(value)
        elif key in ("corner", "length") and equals:
            spec["corner_wavelength" if key == "corner" else "length"] = length_value(
                value, f"course {text}: {key}", "m")
        elif key == "amplitudes" and equals and value in AMPLITUDES:
            spec["amplitudes"] = value
        else:
            raise InputError(f"course {text}: {field_text!r} is neither the seed (one integer) "
                             "nor one of waviness=W, corner=L, length=L, "
                             "amplitudes=fixed|rayleigh")
    if seed is not None and named_seed is not None and seed != named_seed:
        raise InputError(f"course {text} names seed {named_seed}, and --seed {seed} another")
    chosen = named_seed if named_seed is not None else (seed or 0)
    if spec["length"] > EXTENT - 1 or spec["length"] < 10 * spec["spacing"]:
        raise InputError(f"course {text}: length must lie in [{10 * spec['spacing']:g}, "
                         f"{EXTENT - 1:g}] m")
    return random_profile(text, spec["length"], spec["spacing"], rms=rms,
                          waviness=spec["waviness"], corner_wavelength=spec["corner_wavelength"],
                          seed=chosen, description=f"random course {spec['length']:g} m, rms "
                                                   f"{rms / 0.0254:g} in, points every 12 in:",
                          amplitudes=spec.get("amplitudes", "fixed"))


# NRMM's "rms roughness" (US Army WES; SEDRIS EDCS attribute TERRAIN_ROUGHNESS_ROOT_MEAN_SQUARE:
# "the RMS value of terrain elevations measured at a spatial frequency of approximately 0.3 m
# after removing the trend surface") detrends; data_and_targets.md sec 3 reads the trend as the
# wavelengths longer than about 3 m (the exact filter is not published). Table 3.1's rms, and our
# courses', does not detrend: nrmm_roughness converts.
NRMM_TREND_WAVELENGTH = 3.0   # m


def nrmm_roughness(profile: Profile) -> float:
    """The profile's rms elevation in NRMM's sense: wavelengths longer than
    NRMM_TREND_WAVELENGTH removed (an ideal spectral high-pass on the evenly resampled
    profile), then the rms about the mean."""
    spacing = float(np.median(np.diff(profile.x)))
    x = np.arange(profile.x[0], profile.x[-1] + 1e-9, spacing)
    y = np.interp(x, profile.x, profile.y)
    spectrum = np.fft.rfft(y - y.mean())
    spectrum[np.fft.rfftfreq(y.size, spacing) < 1.0 / NRMM_TREND_WAVELENGTH] = 0.0
    return rms_roughness(np.fft.irfft(spectrum, y.size))


def course(name_or_path: str, seed: int | None = None) -> Profile:
    """A built-in course by name, a parametric one (PARAMETRIC_HELP), or a CSV profile file
    (columns x, y in metres). `seed` picks one sample of a synthetic random course (default 0);
    other courses take no seed."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
                             or seed < 0):
        raise InputError(f"a course's seed is a whole number >= 0, got {seed!r}")
    if name_or_path in RANDOM_COURSES:
        return random_course(name_or_path, 0 if seed is None else seed)
    if name_or_path.startswith("random:"):
        parametric = parametric_course(name_or_path, seed)
        if parametric is None:                          # 'random:' with nothing after it
            raise InputError(f"course {name_or_path!r}: give the rms, {PARAMETRIC_HELP}")
        return parametric
    if seed is not None:
        raise InputError(f"course {name_or_path}: only the synthetic random courses "
                         f"({', '.join(RANDOM_COURSES)}) take a seed")
    if name_or_path in COURSES:
        return COURSES[name_or_path]()
    parametric = parametric_course(name_or_path)
    if parametric is not None:
        return parametric
    path = Path(name_or_path)
    if path.suffix.lower() == ".csv" or path.exists():
        return load_csv(path)
    raise InputError(f"unknown course {name_or_path!r}: use one of {', '.join(COURSES)}, "
                     f"{PARAMETRIC_HELP}, or a CSV file with x, y columns in metres")


def load_csv(path: Path) -> Profile:
    text = read_text(path, "course file")
    rows = [row for row in csv.reader(text.splitlines())
            if row and not row[0].lstrip().startswith("#")]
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
    """A plain decimal number ("1_0", which float() reads as 10, is not one)."""
    return re.fullmatch(r"\s*[-+]?([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*", text) is not None

