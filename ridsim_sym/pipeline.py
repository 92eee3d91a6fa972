"""One façade over the staged pipeline: vehicle + course -> compiled model -> equilibrium ->
modes -> simulation -> metrics. Each stage is also usable on its own (see the README)."""
from __future__ import annotations

import json
import logging
from dataclasses import dataclass

import numpy as np

from .components import Profile, course
from .components.hull import HULL_CONTACT_PARAMETERS
from .components.terrain import terrain_key
from .core.compile import cache_dir, compiler
from .errors import InputError, SolveError
from .ride import ride_metrics
from .ride.absorbed_power import DEFAULT_FORM
from .ride.metrics import metric_outputs
from .solvers import CompiledModel, build, natural_modes, simulate, static_equilibrium
from .solvers.compiled import CourseFunctions
from .solvers.modes import UnstableEquilibrium
from .solvers.integrators import DEFAULT as INTEGRATOR
from .vehicles import Vehicle, vehicle_path
from .vehicles.files import load
from .vehicles.layout import build_vehicle
from .vehicles.vehicle import layout_label

KMH = 1 / 3.6
LOG = logging.getLogger("ridsim_sym")
# No integrator may step further than an eighth of the shortest terrain feature. A quarter let
# CVODE at the ride tolerance take one step over the moment a road wheel's rim met a second
# bump on a rough course, and land on a wrong branch: on NRMM's random:3in:2 at 12.27 km/h the
# absorbed power came out 15 % high (wheel 1 driven 0.35 rad into rebound under a 236 kN contact
# force), on random:2.5in:2 at 15.73 km/h 4 % high, while rtol 1e-4 gave the converged answer;
# 3 of the 139 runs of `nrmm m113a1-B --seeds 3` were off by more than 2 %. With an eighth none
# is, and the job's right-hand sides rise 0.3 %: the bound seldom binds, but when it does it
# keeps a step from spanning a contact's onset.
STEPS_PER_FEATURE = 8
# The same wrong branch has a mark no converged run shows: the wheel's rim sunk so deep that its
# contact patch spans 122-124 deg (random:3in:2 above; random:3.5in:2 at 8.89 km/h, wheel 3, even
# with the finer bound, before that run's window). A patch of PATCH_LIMIT_DEG is a radial
# spring's half-angle of 50 deg, 0.11 m of radial deflection on level ground, 4.3x the static
# 25.4 mm of Table 4.3: the widest any run of `nrmm m113a1-B` reaches at rtol 1e-4 is 83 deg (the
# 8" half-round at 39-44 km/h). A run that passes it is run again at CHECK_RTOL, where those
# runs converge (their patches 52-59 deg), and its stats say so (rerun_rtol, widest_patch_deg).
PATCH_LIMIT_DEG = 100.0
CHECK_RTOL = 1e-4


@dataclass
class Case:
    """A vehicle on a course, compiled, and its parameter vector `p`. The static set-up
    (equilibrium) writes its results into p; `declared` holds p as prepared, before any
    set-up, which every set-up starts from: see _set_up."""
    vehicle: Vehicle
    course: Profile
    model: CompiledModel
    p: np.ndarray
    declared: np.ndarray | None = None

    def __post_init__(self):
        if self.declared is None:
            self.declared = np.array(self.p, dtype=float, copy=True)


def prepare(vehicle_name="m113a1-B", course_name="flat", model=None, wheel=None, track=None,
            speed_kmh=0.0, overrides: dict | None = None, seed: int | None = None,
            compile_c: bool = True) -> Case:
    """The vehicle on the course, compiled, with its parameters; `seed` picks the sample of a
    synthetic random course (default 0); compile_c=False keeps it on CasADi's VM (enough for
    statics and modes)."""
    if not (np.isfinite(speed_kmh) and speed_kmh >= 0):
        raise InputError(f"speed must be a non-negative number of km/h, got {speed_kmh}")
    profile = (course_name if isinstance(course_name, Profile)
               else course(course_name, seed))
    spec = load(vehicle_path(vehicle_name))
    check_course_scale(profile, spec)                 # before any build
    chosen, compiled = _variant(spec, profile, model, wheel, track, compile_c, overrides)
    info = compiled.build_info
    LOG.info("%s %s over %s: %s model, %s", spec["name"], layout_label(chosen.spec),
             profile.name, info.get("backend", "?"),
             "from the cache" if info.get("cached") else
             f"built in {info.get('build_s', 0.0):.1f} s")
    values = dict(overrides or {})
    top = compiled.parameters["V"].upper / KMH if "V" in compiled.parameters.names else None
    if "V" not in values and top is not None and speed_kmh > top:
        raise InputError(f"speed {speed_kmh:g} km/h is beyond the model's range (at most "
                         f"{top:g} km/h)")
    values.setdefault("V", speed_kmh * KMH)
    return Case(chosen, profile, compiled, compiled.p(values))


# (vehicle file's content, MODEL, wheel, track, backend, compiler, course key, cache) -> (Vehicle,
# CompiledModel) already built in this process
_VARIANTS: dict = {}


def _variant(spec: dict, profile: Profile, model, wheel, track, compile_c, overrides=None):
    """The vehicle variant (file, MODEL, wheel, track), built and compiled once per process
    (`overrides`, {parameter: value}, checked against the assembled model before it is
    compiled: a typo or a value out of range is one line at once, not after the compile):
    where the course is run-time data (a C compiler) it serves every course, each case's
    CompiledModel installing its own (components/terrain.py); on the VM, whose graphs hold
    the course, once per course. A changed vehicle file is a new variant (`spec`: the vehicle
    file, loaded)."""
    key = (json.dumps(spec, sort_keys=True, default=str), model, wheel, track, compile_c,
           compiler(), terrain_key(profile), str(cache_dir()))
    if key in _VARIANTS:
        chosen, built = _VARIANTS[key]
        reused = dict(built.build_info, cached=True, compile_s=0.0, assemble_s=0.0, build_s=0.0)
        return chosen, CompiledModel(built.equations, CourseFunctions(built.functions, profile),
                                     reused)
    chosen = build_vehicle(spec, profile, model=model, wheel=wheel, track=track)
    chosen.model.parameters.values(overrides)
    spec = chosen.spec
    compiled = build(chosen.model, f"{spec['name']} MODEL {spec['model']} ({spec['wheel']}, "
                                   f"track {spec['track']})", compile_c, profile,
                     subsets=[metrics_only_outputs(list(chosen.model.outputs))])
    if not (compile_c and compiler() is not None and compiled.build_info["backend"] != "c"):
        _VARIANTS[key] = (chosen, compiled)      # (a build that failed is not kept: try again)
    return chosen, compiled


def equilibrium(case: Case, tol=1e-9, max_rounds=20):
    """Static equilibrium on flat ground, with the vehicle's set-up parameters found first.

    Targets (the zero-force c.g. height, until the static one is the measured height): settle,
    move the parameter by the output's miss (the output follows it one to one, nearly), repeat.
    References (the track's loop length at its initial setting, bump stops placed from the
    static position): settle with the switches on, set each parameter to its output's value
    there (plus an offset), switch off, settle again. case.p keeps the values found. The
    hull's terrain contacts are held off meanwhile: a vehicle stands on its suspension."""
    held = [case.model.parameters.names.index(n) for n in HULL_CONTACT_PARAMETERS
            if n in case.model.parameters.names]
    kept = case.p[held].copy()
    case.p[held] = 0.0              # the vehicle stands on its suspension, not on its hull
    try:
        return _set_up(case, tol, max_rounds)
    finally:
        case.p[held] = kept


def _set_up(case: Case, tol, max_rounds):
    names = case.model.coordinate_names
    q = np.array([case.vehicle.initial_guess.get(name, 0.0) for name in names])
    index = case.model.parameters.names.index
    # What the set-up finds it finds from the prepared values, not from an earlier set-up's:
    # started from its own result it lands within its tolerance but not on the same bits, and
    # a run's step sequence, and so its seat peak at rtol 1e-3, follows those bits (LETE48:
    # 0.9 % between repeats of one run in a process, a limit search's speeds in its order).
    found = ([index(parameter) for parameter, _, _ in case.vehicle.targets]
             + [index(parameter) for parameter, *_ in case.vehicle.references])
    case.p[found] = case.declared[found]
    switches = [index(switch) for _, _, switch, _ in case.vehicle.references if switch]
    case.p[switches] = 1.0
    for _ in range(max_rounds):
        q = _standing(case, q)
        misses = [(index(parameter), value - _output(case, q, output))
                  for parameter, output, value in case.vehicle.targets]
        for position, miss in misses:
            case.p[position] += miss
        if all(abs(miss) < tol for _, miss in misses):
            break
    else:
        raise SolveError(f"static set-up: {case.vehicle.targets} not met in {max_rounds} rounds")
    for parameter, output, _switch, offset in case.vehicle.references:
        offset = case.p[index(offset)] if isinstance(offset, str) else offset
        case.p[index(parameter)] = _output(case, q, output) + offset
    case.p[switches] = 0.0
    settled = _standing(case, q, full=True)
    _check_plausible(case, settled.q)
    return settled


def _standing(case: Case, q, full=False):
    """The static solution from q; one that does not converge on flat ground is a vehicle that
    cannot stand (nothing holds the hull up, or holds it in balance): bad input, named."""
    try:
        settled = static_equilibrium(case.model, case.p, q0=q)
    except SolveError as error:
        raise _named(case, f"the vehicle cannot stand on flat ground ({error}); check the "
                           "suspension laws and the stations") from None
    return settled if full else settled.q


# A vehicle at rest on flat ground pitches a few degrees at most (the M113A1 variants: 0.4°,
# the bundled wheeled vehicles 0.2°); beyond this the "equilibrium" is a vehicle tipped over
# its only support, not a ride position.
MAX_STATIC_PITCH_DEG = 15.0


def _check_plausible(case: Case, q):
    """InputError, naming the vehicle, if the static equilibrium is not a ride position: the
    hull pitched beyond MAX_STATIC_PITCH_DEG, or its bottom under the ground."""
    names = case.model.coordinate_names
    if "theta_h" in names:
        pitch = np.degrees(q[names.index("theta_h")])
        if not abs(pitch) <= MAX_STATIC_PITCH_DEG:
            raise _named(case, f"implausible vehicle: at rest on flat ground the hull settles "
                               f"pitched {pitch:.0f}° (limit ±{MAX_STATIC_PITCH_DEG:g}°); check "
                               "the stations' positions and suspension laws")
    corners = np.array(case.vehicle.outline(0.0, q, case.p)[0])        # 2 x 4: FT, FB, RB, RT
    bottom = corners[:, 1:3]
    clearance = bottom[1] - np.interp(bottom[0], case.course.x, case.course.y)
    if not np.all(clearance > 0):
        raise _named(case, f"implausible vehicle: at rest on flat ground the hull's bottom is "
                           f"{-clearance.min():.2f} m under the ground; check the hull's c.g. "
                           "height and outline and the suspension laws")


def _named(case: Case, message) -> InputError:
    """An InputError naming the vehicle's file (or its name when it has none)."""
    return InputError(f"{case.vehicle.spec.get('file') or case.vehicle.name}: {message}")


def _output(case, q, name):
    zeros = np.zeros(len(q))
    values = case.model.functions["outputs"](0.0, q, zeros, zeros, case.p)
    return float(values[case.model.output_names.index(name)])


FREE_MODE_HZ = 0.05     # below it a mode has no stiffness worth the name: a free motion


def modes(case: Case, stiffness="tangent"):
    """The static equilibrium and the natural modes there; a free hull motion (a mode under
    FREE_MODE_HZ that the hull's pitch or bounce dominates: nothing holds the hull there, e.g.
    one station, or every station at one place) is warned about with its likely cause."""
    settled = equilibrium(case)
    try:
        found = natural_modes(case.model, case.p, settled.q, stiffness=stiffness)
    except UnstableEquilibrium as error:
        hint = (": nothing holds the hull's pitch (one station, or every station at one "
                "place?)" if error.coordinate == "theta_h" else "")
        raise _named(case, f"{error}{hint}") from None
    except InputError as error:
        raise _named(case, error) from None
    for f, dominant in zip(found.f_hz, found.dominant):
        if f < FREE_MODE_HZ and dominant in ("theta_h", "y_h"):
            motion = "pitch" if dominant == "theta_h" else "bounce"
            LOG.warning(
                "%s: the hull's %s is free (a %.3g Hz mode): nothing holds it there (one "
                "station, or every station at one place?); over a course it drifts until "
                "something else stops it", case.vehicle.spec.get("file") or case.vehicle.name,
                motion, f)
    return settled, found


def linearize(case: Case, stiffness="tangent"):
    """The case's StateSpace at its static equilibrium on flat ground (solvers.linear)."""
    from .solvers.linear import linearize as at_state
    return at_state(case.model, case.p, equilibrium(case).q, stiffness)


def tangent_beside(case: Case, settled, secant):
    """For each of the secant modes, the tangent-stiffness mode of the same shape at the same
    equilibrium (Modes.paired_with): its frequency and the pair's MAC."""
    exact = natural_modes(case.model, case.p, settled.q, stiffness="tangent")
    pairs, mac = secant.paired_with(exact)
    return exact.f_hz[pairs], mac


# Ride runs: peak/rms of 25 Hz filtered accelerations converge fast with the tolerance. Measured on
# m113a1-B MODEL III (adaptive spring, track 2) against rtol 1e-6 with CVODE: at 1e-3 the 6"
# run's seat peak, seat rms and pitch rms within 0.23 % (13 328 -> 2 049 right-hand sides against
# 1e-5), LETE48's within 0.41 %; 1e-4 holds all within 0.1 % at 2.2-2.8x the time
# (docs/performance.md). Tighten with --rtol.
RIDE_RTOL = 1e-3
# Where metrics are differenced (a gradient, a calibration's Jacobian) the ride tolerance is not
# enough: a metric is smooth only to about 1e-3 of itself there, for its step sequence moves
# with the parameters; central differences of the two-axle example's absorbed power by its
# damping scatter by 5 % over steps 0.0025-0.04, and at 1e-5 agree to 0.2 %
# (tests/test_optimize.py), for runs 3 times as long.
GRADIENT_RTOL = 1e-5


def max_step(case: Case):
    """Every integrator's step bound: 1 / STEPS_PER_FEATURE of the shortest terrain feature at
    the case's speed (None at rest)."""
    speed = case.p[case.model.parameters.names.index("V")]
    return case.course.feature_length / (STEPS_PER_FEATURE * speed) if speed > 0 else None


SETTLE_AFTER_S = 1.0     # s: a run goes on this long after the rear leaves the rough part


def crossing_distance(case: Case) -> float:
    """How far the vehicle goes from its start (front at the course's start) until its rear
    leaves the course's rough part (the last point off the first point's level): the course's
    length for a random course, the obstacle's for an obstacle on a flat run-out."""
    y, x = case.course.y, case.course.x
    rough = np.flatnonzero(np.abs(y - y[0]) > 1e-9)
    end = x[min(rough[-1] + 1, x.size - 1)] if rough.size else x[0]
    hull = case.vehicle.spec["hull"]
    return float(end - x[0] + hull["front"] - hull["rear"])


def crossing_time(case: Case) -> float:
    """The run that crosses the course at the case's speed and settles SETTLE_AFTER_S after
    (`simulate`'s default --t-end); 2.5 s at rest."""
    speed = case.p[case.model.parameters.names.index("V")]
    return crossing_distance(case) / speed + SETTLE_AFTER_S if speed > 0 else 2.5


def course_covered(case: Case, t_end: float) -> float:
    """The fraction of the crossing (crossing_distance) a run of t_end seconds covers, <= 1."""
    speed = case.p[case.model.parameters.names.index("V")]
    distance = crossing_distance(case)
    return 1.0 if distance <= 0 else float(min(1.0, t_end * speed / distance))


# Relief a course may have within two of the vehicle's lengths, in c.g. heights: no ground
# vehicle rides over more (ten c.g. heights in two lengths is a 45 deg slope under the M113A1,
# beyond any tracked vehicle's gradeability); a CSV course in millimetres has 1000 times its
# relief, and a spike of one bad point as much as its value.
MAX_RELIEF_CG_HEIGHTS = 10.0
# A seat or hull peak no vehicle survives: a run past it is a wrong input, not a ride.
IMPLAUSIBLE_PEAK_G = 100.0


def check_course_scale(profile: Profile, spec: dict):
    """InputError if the course's relief within two of the vehicle's lengths exceeds
    MAX_RELIEF_CG_HEIGHTS c.g. heights (every window of one length lies inside two
    consecutive blocks of it: the blocks' joint range bounds the window's)."""
    hull = spec["hull"]
    length = hull["front"] - hull["rear"]
    limit = MAX_RELIEF_CG_HEIGHTS * hull["cg_height"]
    starts = np.flatnonzero(np.diff(np.floor((profile.x - profile.x[0]) / length),
                                    prepend=-1.0))
    highs, lows = np.maximum.reduceat(profile.y, starts), np.minimum.reduceat(profile.y, starts)
    if highs.size > 1:
        highs, lows = np.maximum(highs[1:], highs[:-1]), np.minimum(lows[1:], lows[:-1])
    relief = float(np.max(highs - lows))
    if relief > limit:
        raise InputError(f"course {profile.name}: {relief:.3g} m of relief within "
                         f"{2 * length:.1f} m (two of the vehicle's lengths), more than ten "
                         f"times its c.g. height ({limit:.3g} m): are the heights in "
                         "millimetres? a CSV course gives x, y in metres")


def run(case: Case, t_end: float, dt_out=1 / 150, rtol=RIDE_RTOL, atol=None, progress=None,
        integrator=INTEGRATOR, window=None, absorbed_power=DEFAULT_FORM, metrics_only=False):
    """Settle on flat ground, then cross the course; returns (result, equilibrium, modes, metrics).
    atol defaults to rtol / 100 (m, rad and their rates); `window` (start, stop) s: the metrics
    of that part of the run (ride.trace_metrics); `absorbed_power`: the form absorbed_power_w
    is taken by (both are in the metrics). A course run at 0 km/h is refused (the vehicle
    would stand before the course and every metric be 0); a run whose seat or hull peak passes
    IMPLAUSIBLE_PEAK_G ends with a SolveError (status "implausible", the run kept); a run whose
    widest contact patch passes PATCH_LIMIT_DEG is run again at CHECK_RTOL (its stats say so).
    `metrics_only`: the result keeps only the outputs the metrics read (a limit search's runs:
    ride.metric_outputs) and the contact patches, evaluated without the rest."""
    speed = case.p[case.model.parameters.names.index("V")]
    if speed <= 0 and np.ptp(case.course.y) > 0:
        raise _named(case, f"a run over {case.course.name} at 0 km/h stands still before the "
                           "course (every metric would be 0): give the speed (speed_kmh, "
                           "--speed)")
    atol = rtol / 100 if atol is None else atol
    settled, linear = modes(case)
    LOG.info("static equilibrium: residual %.2e; slowest mode %.3f Hz; integrating %.3g s with "
             "%s (rtol %g)", settled.residual, float(min(linear.f_hz)), t_end, integrator, rtol)
    names = case.model.output_names
    patches = _patches(names)
    wanted = metrics_only_outputs(names) if metrics_only else None
    integrate = lambda rtol, atol: simulate(
        case.model, case.p, settled.q, t_end, dt_out=dt_out, max_step=max_step(case), rtol=rtol,
        atol=atol, progress=progress, integrator=integrator, outputs=wanted)
    result = integrate(rtol, atol)
    widest = _widest(result, patches)
    if widest > PATCH_LIMIT_DEG and rtol > CHECK_RTOL:
        LOG.warning("%s over %s: a %.0f deg contact patch at rtol %g, beyond the %.0f deg no "
                    "converged run reaches: running it again at rtol %g", case.vehicle.name,
                    case.course.name, widest, rtol, PATCH_LIMIT_DEG, CHECK_RTOL)
        result = integrate(CHECK_RTOL, CHECK_RTOL / 100)
        result.stats.update(rerun_rtol=CHECK_RTOL, widest_patch_deg_first=widest)
        widest = _widest(result, patches)
    result.stats["widest_patch_deg"] = widest
    LOG.info("integrated in %.3f s: %s right-hand sides, %s Jacobians; status %s", result.wall_s,
             result.stats.get("nfevals"), result.stats.get("njevals"), result.status)
    metrics = ride_metrics(result, window=window, form=absorbed_power)
    worst = max((metrics[k] or 0.0) for k in ("seat_peak_g", "hull_peak_g"))
    if not worst <= IMPLAUSIBLE_PEAK_G:
        result.status = "implausible"
        result.message = (f"a {worst:.3g} g peak, beyond the {IMPLAUSIBLE_PEAK_G:g} g no vehicle "
                          "survives: check the course's units and the vehicle's masses")
        raise SolveError(f"{case.vehicle.name} over {case.course.name}: {result.message}",
                         partial=result)
    return result, settled, linear, metrics


def metrics_only_outputs(names) -> list[str]:
    """Of the output `names`, what a metrics-only run evaluates (compiled with the model): the
    metrics' traces (ride.metric_outputs) and the contact patches (the guard's mark)."""
    wanted = metric_outputs(names)
    return wanted + [n for n in _patches(names) if n not in wanted]


def _patches(names) -> list[str]:
    """The contact patch outputs among `names` (the guard's mark)."""
    return [n for n in names if n.endswith("_patch_deg")]


def _widest(result, patches) -> float:
    """The widest contact patch of a run, deg (0 without patch outputs)."""
    return max((float(np.max(result.outputs[n])) for n in patches if n in result.outputs),
               default=0.0)


def run_events(result) -> dict:
    """What happened in a run that its metrics do not say: each road wheel's time off the
    ground (its wheelN_contact output 0) and each unit's time on its bump stops with the
    largest stop force (its <unit>_stop_force output), for the units and wheels that had any."""
    t = np.asarray(result.t)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    events = {}
    for name, values in result.outputs.items():
        values = np.asarray(values)
        if name.startswith("wheel") and name.endswith("_contact"):
            off = float(np.count_nonzero(values < 0.5) * dt)
            if off > 0:
                events[name[:-len("_contact")]] = {"off_ground_s": off}
        elif name.endswith("_stop_force"):
            on = np.abs(values) > 0
            if on.any():
                events[name[:-len("_stop_force")]] = {
                    "on_stop_s": float(np.count_nonzero(on) * dt),
                    "largest_stop_force": float(np.max(np.abs(values))),
                    "unit": result.described.get(name, ("-", ""))[0]}
    return events


@dataclass
class SeatForcePath:
    """A run's force path at the seat, as `simulate --forces` reports it: the exact parts
    (solvers.force_path.ForcePath), the seat parts from rest after the 25 Hz low-pass (`parts`,
    (n_t, n_c), m/s^2) and each contribution's share of the seat peak and rms (`shares`)."""
    path: object
    parts: np.ndarray
    shares: dict

    def record(self) -> dict:
        """What the archive keeps (io.write_run's forces)."""
        p = self.path
        return {"names": p.names, "series": {
            "hull_force": (p.hull_force, "N", "hull mass times each force's part of the hull "
                           "c.g.'s vertical acceleration (sums to m_h y_h'')"),
            "pitch_moment": (p.pitch_moment, "N m", "pitch inertia times each force's part of "
                             "the hull's pitch acceleration (sums to I_h theta_h'')"),
            "seat_acc_y": (p.output, "m/s^2", "each force's part of the seat's vertical "
                           "acceleration (sums to it)")}}

    def top(self, count=8) -> list[dict]:
        """The `count` contributions with the largest share of the seat peak."""
        ranked = sorted(self.shares.items(), key=lambda kv: -abs(kv[1][0]))[:count]
        return [{"name": name, "seat_peak_share": peak_share, "seat_rms_share": rms_share}
                for name, (peak_share, rms_share) in ranked]


def seat_force_path(case: Case, result, window=None, cutoff=25.0) -> SeatForcePath:
    """The force path of a finished run of `case` (solvers.force_path), with the seat's shares
    over `window` (start, stop) s or the whole run; needs a seat."""
    from .ride.metrics import lowpass
    from .solvers.force_path import force_path
    if "seat_acc_y" not in result.outputs:
        raise InputError(f"{case.vehicle.name} has no seat: --forces reports the seat's "
                         "force path")
    path = force_path(case.model.equations, result, case.p)
    rest = path.from_rest()
    fs = 1.0 / (result.t[1] - result.t[0])
    parts = np.column_stack([lowpass(rest.output[:, c], fs, cutoff)
                             for c in range(len(rest.names))])
    mask = None if window is None else (result.t >= window[0]) & (result.t <= window[1])
    return SeatForcePath(path, parts, rest.shares(parts, mask))
