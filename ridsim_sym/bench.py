"""`ridsim bench`: what the runs cost, side by side in one process.

Cases (DESIGN.md contract names): `obstacle-6in` (m113a1-B MODEL III, adaptive continuous spring,
track 2, 6" half-round at 14.3 km/h, 2.5 s) and `lete48` (the same vehicle on the synthetic
LETE48 course at 13.5 km/h, 20 s). For each: cold compile into an empty cache, then every
integrator on the same compiled model (warm, median of repeats): wall time, steps, rejected
steps (error-test and convergence failures), right-hand side or residual evaluations,
Jacobians, the cost of one evaluation and of one Jacobian (in compiled code, called as the
integrator calls it: buffer_cost) and their ratio, where the default integrator's wall time
goes (`where`: the compiled right-hand sides and Jacobians, the callbacks around them, C in
the native driver (solvers/native.py) and Python in scikit-sundae's, and the integrator
itself; `cvode_driver` says which; scikit-sundae's CVODE reports no steps, so there its steps
and rejected steps are counted on a run of their own in its one-step mode), and three
ratios: against scipy.integrate.solve_ivp (BDF, same tolerances, step bound and output grid,
driven by the same compiled right-hand side and Jacobian through CasADi function buffers),
against the default integrator, and against the thesis's MicroVAX run times
(data_and_targets.md sec 6; the thesis's MODEL II adaptive spring + track 2 runs, the closest
it reports). solve_ivp runs the first `ivp_window_s` of each case (equal windows are compared:
on LETE48 it would take many minutes).

Scaling: wall time of the default integrator against simulated time (2.5, 5, 20 s over LETE48)
and against the number of road-wheel stations (the M113A1's 5, examples/tracked-6.toml's 6).

Assembly: time to derive M and F of the M113A1 MODEL III layout (hull, five trailing arms on
torsion bars, a linear ground spring under each wheel so that it has an equilibrium) with the
kernel, against sympy.physics.mechanics' LagrangesMethod on the same layout written
independently, and the natural frequencies of both.
"""
from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import pipeline
from .nrmm import HEIGHTS_IN, RMS_IN
from .errors import InputError
from .solvers.buffers import over_columns
from .solvers import integrators, native
from .solvers.integrators import DEFAULT, INTEGRATORS, integrator as make_integrator

MICROVAX_S = {"obstacle-6in": 293.0, "lete48": 6188.0}
CASES = {"obstacle-6in": ("half-round-6in", 14.3, 2.5), "lete48": ("lete48", 13.5, 20.0)}
HEADLINE = ("m113a1-B", "III")


def _median_wall(function, repeats):
    walls, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        walls.append(time.perf_counter() - start)
    return statistics.median(walls), value


def buffer_cost(function, columns, repeats=5, outputs=(0,)):
    """Wall time of one evaluation of `function` over the states in `columns` (one array per
    input: 2-D, a column an evaluation, or 1-D, bound once), computing only `outputs`, called
    as the integrator calls it (buffers.over_columns: through a CasADi FunctionBuffer, as
    integrators.CVODE does), best of `repeats`, in a loop of such calls alone (the run's own
    calls come between CVODE's work, with colder caches: the difference shows as the
    callbacks' overhead). Not CasADi's map of the function (solvers/buffers.py): timed so, the
    compiled part of a run exceeded the callbacks that contain it."""
    count = next(c.shape[1] for c in columns if np.ndim(c) == 2)

    def once():
        start = time.perf_counter()
        over_columns(function, columns, outputs)
        return time.perf_counter() - start

    return min(once() for _ in range(repeats)) / count


def _jacobian_block(model):
    """(the ODE's Jacobian function, (the index of its d ode / d x output,)): what CVODE
    computes (integrators.ode_and_jacobian)."""
    _, jacobian, block, _ = integrators.ode_and_jacobian(model)
    return jacobian, (block,)


def evaluation_costs(case, x, copies=500):
    """(s per right-hand side, s per Jacobian) of the compiled ODE at state x, t = 0."""
    ode = case.model.system("cvodes")
    p_ode = np.append(case.p, 0.0)
    empty = np.zeros(0)
    states = lambda n: [np.zeros((1, n)), np.tile(x[:, None], (1, n))]
    rhs = buffer_cost(ode, [*states(copies), empty, p_ode, empty])
    jacobian, block = _jacobian_block(case.model)
    outs = [np.array(o).ravel() for o in ode(0.0, x, empty, p_ode, empty)]
    jac = buffer_cost(jacobian, [*states(copies // 5), empty, p_ode, empty, *outs],
                      outputs=block)
    return rhs, jac


def solve_ivp_run(case, q0, t_end, rtol, atol, max_step, dt_out=1 / 150):
    """The same ODE for solve_ivp (BDF): right-hand side and Jacobian from the compiled functions
    CVODE calls (by scikit-sundae's callbacks, integrators.CVODE: solve_ivp calls Python), so
    only the integrator differs."""
    from scipy.integrate import solve_ivp
    driver = integrators.CVODE(case.model, case.p, {"rtol": rtol, "atol": atol,
                                                    "max_step": max_step})
    n2 = 2 * case.model.n
    rhs_out, jac_out = np.zeros(n2), np.zeros((n2, n2))

    def rhs(t, x):
        driver.rhs(t, x, rhs_out)
        return rhs_out.copy()

    def jac(t, x):
        driver.jacobian(t, x, None, jac_out)
        return jac_out.copy()

    t_eval = dt_out * np.arange(int(round(t_end / dt_out)) + 1)
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, t_eval[-1]), np.concatenate([q0, np.zeros(n2 // 2)]),
                         method="BDF", t_eval=t_eval, rtol=rtol, atol=atol, jac=jac,
                         max_step=max_step or np.inf)
    return time.perf_counter() - start, solution


def _cold_compile_s(course, speed):
    """Seconds of C compilation for the headline model in a new process with an empty cache
    (the model's library, its kernels and the terrain table: what a new user's first run
    builds)."""
    script = ("import json, sys; from ridsim_sym import pipeline; "
              "from ridsim_sym.core.compile import compile_seconds; "
              f"pipeline.prepare({HEADLINE[0]!r}, {course!r}, model={HEADLINE[1]!r}, "
              f"speed_kmh={speed!r}); print(json.dumps(compile_seconds()))")
    with tempfile.TemporaryDirectory() as empty:
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             env={**os.environ, "RIDSIM_CACHE": empty})
    if run.returncode != 0:
        raise RuntimeError(f"the cold build failed: {run.stderr.strip()[-300:]}")
    return float(run.stdout.split()[-1])


def _integrator_row(case, t_end, name, repeats):
    """(row, last result) of one integrator on the case: median wall of `repeats` warm runs.
    scikit-sundae's CVODE reports no steps: they are counted on a run of their own
    (integrators.CVODE.step_counts), not timed."""
    walls = []
    for _ in range(repeats + 1):          # the first builds the integrator (and IDAS's library)
        result, settled, _, metrics = pipeline.run(case, t_end, integrator=name)
        walls.append(result.wall_s)
    stats = {key: result.stats.get(key) for key in ("nsteps", "nfevals", "njevals", "netfails",
                                                     "rejected", "residual_wall_s",
                                                     "jacobian_wall_s")}
    if stats["nsteps"] is None:                      # scikit-sundae's CVODE
        options = {"rtol": result.stats["rtol"], "atol": result.stats["atol"],
                   "max_step": result.stats["max_step_s"]}
        counter = make_integrator(name, case.model, case.p, options)
        stats.update(counter.step_counts(np.concatenate([settled.q, np.zeros(case.model.n)]),
                                         t_end))
    return {"integrator": name, "wall_s": statistics.median(walls[1:]), "walls_s": walls[1:],
            **stats, "metrics": {key: metrics[key] for key in
                                 ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")}}, result


def run_costs(case, result, repeats=5):
    """(s per right-hand side, s per Jacobian) in compiled code, averaged over the states the
    run passed through (its output grid; buffer_cost): the cost at the static state is not
    the run's, for the contact gates skip the rays far from the ground."""
    ode = case.model.system("cvodes")
    t = np.reshape(result.t, (1, -1))
    x = np.vstack([np.asarray(result.q).T, np.asarray(result.qd).T])
    p = np.append(case.p, 0.0)                       # bound once, as CVODE binds it
    empty = np.zeros(0)
    rhs = buffer_cost(ode, [t, x, empty, p, empty], repeats)
    outs = over_columns(ode, [t, x, empty, p, empty], outputs=range(ode.n_out()))
    jacobian, block = _jacobian_block(case.model)
    return rhs, buffer_cost(jacobian, [t, x, empty, p, empty, *outs], repeats, outputs=block)


def where_the_time_goes(row, rhs_s, jac_s) -> dict:
    """One run of an integrator (its row) split: the compiled right-hand sides and Jacobians
    (their counts times the cost of one evaluation in compiled code over the run's states,
    run_costs), the Python callbacks around them (the callbacks' measured wall time less
    that), and the integrator itself (the rest). None where the integrator does not call back
    into Python (CasADi's own)."""
    compiled_rhs, compiled_jac = row["nfevals"] * rhs_s, row["njevals"] * jac_s
    inside = (row.get("residual_wall_s") or 0.0) + (row.get("jacobian_wall_s") or 0.0)
    if not inside:
        return {"rhs_s": compiled_rhs, "jacobian_s": compiled_jac, "callbacks_s": None,
                "callback_overhead_s": None, "integrator_s": None}
    # the callbacks and the integrator are measured in the same run; the compiled costs in
    # their own calls just after it, so on a machine whose speed swings between calls the
    # overhead can come out below zero: it is then given as such, not hidden
    return {"rhs_s": compiled_rhs, "jacobian_s": compiled_jac, "callbacks_s": inside,
            "callback_overhead_s": inside - compiled_rhs - compiled_jac,
            "integrator_s": row["wall_s"] - inside}


def bench_case(name, repeats=3, ivp_window_s=2.5, integrators=INTEGRATORS, ivp_repeats=3):
    course, speed, t_end = CASES[name]
    compile_s = _cold_compile_s(course, speed)
    case = pipeline.prepare(HEADLINE[0], course, model=HEADLINE[1], speed_kmh=speed)
    settled = pipeline.equilibrium(case)
    runs = {integrator: _integrator_row(case, t_end, integrator, repeats)
            for integrator in integrators}
    rows = [row for row, _ in runs.values()]
    default, default_result = runs[DEFAULT]
    rhs_s, jac_s = evaluation_costs(case, np.concatenate([settled.q, np.zeros(case.model.n)]))
    window = min(ivp_window_s, t_end)
    rtol = pipeline.RIDE_RTOL
    atol = rtol / 100
    max_step = pipeline.max_step(case)
    # medians of `ivp_repeats` runs each, alternating: one run of either varies by +-30 % here
    default_walls, ivp_walls = [], []
    for _ in range(ivp_repeats):
        default_walls.append(pipeline.simulate(case.model, case.p, settled.q, window,
                                               max_step=max_step, rtol=rtol, atol=atol).wall_s)
        wall, ivp = solve_ivp_run(case, settled.q, window, rtol, atol, max_step)
        ivp_walls.append(wall)
    default_window_s, ivp_wall = statistics.median(default_walls), statistics.median(ivp_walls)
    for row in rows:
        row["speedup_vs_default"] = row["wall_s"] / default["wall_s"]
    with tempfile.TemporaryDirectory() as folder:
        from .io import write_run
        archive = Path(folder) / "one_run.h5"
        write_run(archive, "bench", default_result, case.vehicle.spec)
        archive_mb = archive.stat().st_size / 1e6
    wall = default["wall_s"]
    return {"name": name, "sim_time_s": t_end, "wall_s": wall, "compile_s": compile_s,
            "where": where_the_time_goes(default, *run_costs(case, default_result)),
            "realtime_factor": t_end / wall, "integrator": DEFAULT,
            "cvode_driver": _driver_said(case.model),
            "speedup_vs_solve_ivp": ivp_wall / default_window_s,
            "speedup_vs_microvax": MICROVAX_S[name] / wall, "nsteps": default["nsteps"],
            "rejected_steps": default["rejected"],
            "nfevals": default["nfevals"], "njevals": default["njevals"],
            "rhs_us": rhs_s * 1e6, "jacobian_us": jac_s * 1e6,
            "jacobian_in_rhs": jac_s / rhs_s, "integrators": rows,
            "solve_ivp": {"window_s": window, "wall_s": ivp_wall,
                          "default_wall_s": default_window_s, "nfev": int(ivp.nfev),
                          "njev": int(ivp.njev), "status": int(ivp.status)},
            "archive_mb_per_run": archive_mb, "microvax_s": MICROVAX_S[name]}


def _driver_said(model) -> str:
    """Which CVODE the default runs on: "native" (solvers/cvode_driver.c) or why not."""
    why = native.available(model)
    return "native" if why is None else f"scikit-sundae's Python callbacks ({why})"


def scaling(times=(2.5, 5.0, 20.0)):
    """Wall time of the default integrator against simulated time (LETE48, m113a1-B) and against
    the number of stations (the 6" run of the M113A1 and of examples/tracked-6.toml)."""
    rows = []
    case = pipeline.prepare(HEADLINE[0], "lete48", model=HEADLINE[1], speed_kmh=13.5)
    pipeline.run(case, 0.5)
    for t_end in times:
        result = pipeline.run(case, t_end)[0]
        rows.append({"vehicle": HEADLINE[0], "stations": 5, "course": "lete48",
                     "sim_time_s": t_end, "wall_s": result.wall_s,
                     "nfevals": result.stats["nfevals"]})
    example = Path(__file__).resolve().parent.parent / "examples" / "tracked-6.toml"
    for vehicle, stations in ((HEADLINE[0], 5), (str(example), 6)):
        if not Path(vehicle).exists() and vehicle != HEADLINE[0]:
            continue
        case = pipeline.prepare(vehicle, "half-round-6in", wheel="adaptive-spring",
                                speed_kmh=14.3)
        pipeline.run(case, 0.5)
        result = pipeline.run(case, 2.5)[0]
        settled = pipeline.equilibrium(case)
        rhs_s, jac_s = evaluation_costs(case, np.concatenate([settled.q,
                                                              np.zeros(case.model.n)]))
        rows.append({"vehicle": Path(vehicle).stem, "stations": stations,
                     "course": "half-round-6in", "sim_time_s": 2.5, "wall_s": result.wall_s,
                     "nfevals": result.stats["nfevals"], "rhs_us": rhs_s * 1e6,
                     "jacobian_us": jac_s * 1e6, "coordinates": case.model.n})
    return rows


# The NRMM job `bench --scaling` times on one and two workers and on Dask: the one a user runs,
# `ridsim nrmm m113a1-B --seeds 3` (27 searches, 143 runs, 73 s on one worker). Session 21's
# five-search job could not be balanced on two workers (3 searches against 2), and once the
# runs were twice as fast its fixed costs took its efficiency to 0.80 where the full job's
# was 0.93 or more.
SCALING_JOB = {"vehicle": HEADLINE[0], "rms_in": RMS_IN, "heights_in": HEIGHTS_IN, "seeds": 3}


def parallel_scaling(executors=None) -> dict:
    """One NRMM job (SCALING_JOB) on each executor (default: a local pool of 1 and of 2
    workers, and a local Dask cluster of 2 where Dask is installed), each from its own empty
    archive: the wall times, the parallel efficiency T_1 / (n T_n) of each n-worker executor
    against the one-worker pool, and whether every executor found the same limits (they
    must: each search is deterministic)."""
    from .nrmm import plan_nrmm, run_nrmm
    from .solvers.executors import DaskCluster, LocalPool
    if executors is None:
        executors = [LocalPool(1), LocalPool(2)]
        try:
            executors.append(DaskCluster(None, 2))
        except InputError:                       # Dask is an extra: said in the report
            pass
    plan = plan_nrmm(SCALING_JOB["vehicle"], rms_in=SCALING_JOB["rms_in"],
                     heights_in=SCALING_JOB["heights_in"], seeds=SCALING_JOB["seeds"])
    rows, limits = [], []
    with tempfile.TemporaryDirectory() as folder:
        for k, executor in enumerate(executors):
            start = time.perf_counter()
            report = run_nrmm(plan, Path(folder) / f"job{k}.h5", executor)
            wall = time.perf_counter() - start
            limits.append([row["by_seed"] for row in report["ride"]]
                          + [row["speed_kmh"] for row in report["shock"]])
            rows.append({"executor": executor.name, "workers": executor.workers,
                         "wall_s": wall, "runs": report["runs"],
                         "searches": report["searches"]})
    serial = [row["wall_s"] for row, executor in zip(rows, executors)
              if isinstance(executor, LocalPool) and executor.workers == 1]
    for row in rows:
        row["efficiency"] = serial[0] / (row["workers"] * row["wall_s"]) if serial else None
    return {"job": {key: list(v) if isinstance(v, tuple) else v
                    for key, v in SCALING_JOB.items()},
            "executors": rows, "same_limits": all(l == limits[0] for l in limits),
            "dask": any(isinstance(executor, DaskCluster) for executor in executors)}


def run(names=("obstacle-6in", "lete48"), repeats=3, with_scaling=True):
    cases = [bench_case(name, repeats if name == "obstacle-6in" else 1) for name in names]
    assembly = bench_assembly()
    report = {"cases": cases, "assembly": assembly}
    if with_scaling:
        report["scaling"] = scaling()
    report["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return report


# -- symbolic assembly against sympy -------------------------------------------------------------

ARM = dict(m_h=3660.0, I_h=6450.0, m_w=113.5, I_w=5.0, R_a=0.317, l_c=0.3024, K_T=9884.0,
           theta0=0.66, b_t=-0.514, k_ground=6.0e5, Y0=1.0)
A_T = [1.619, 0.946, 0.296, -0.387, -1.055]


def kernel_layout():
    import casadi as ca
    from .components import Hull, TrailingArmStation, UnitLaw
    from .core import Model
    d = ARM
    m = Model("m113a1_arms")
    hull = Hull(m, d["m_h"], d["I_h"], y_cg0=d["Y0"], x_cg0=0.0)
    for i, a_t in enumerate(A_T, start=1):
        station = TrailingArmStation(hull, i, a_t, d["b_t"], d["R_a"], d["theta0"], d["m_w"],
                                     d["I_w"], UnitLaw(k=d["K_T"]), cg_distance=d["l_c"])
        y = station.wheels[0].center[1]
        gap = ca.SX(0.3) - y
        m.element(f"ground{i}", gap, d["k_ground"] * gap)
    return m


def sympy_layout():
    """The same layout written again in sympy (positions by hand, Lagrange by sympy)."""
    import sympy as sp
    from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols
    d = ARM
    t = sp.Symbol("t")
    y, th = dynamicsymbols("y th")
    phis = dynamicsymbols("phi1:6")
    g = sp.Float(9.81)
    T = sp.Rational(1, 2) * d["m_h"] * y.diff(t) ** 2 + sp.Rational(1, 2) * d["I_h"] * th.diff(t) ** 2
    V = d["m_h"] * g * (d["Y0"] + y)
    for a_t, phi in zip(A_T, phis):
        px = a_t * sp.cos(th) - d["b_t"] * sp.sin(th)
        py = d["Y0"] + y + a_t * sp.sin(th) + d["b_t"] * sp.cos(th)
        angle = th + d["theta0"] + phi
        cx, cy = px - d["l_c"] * sp.cos(angle), py - d["l_c"] * sp.sin(angle)
        wy = py - d["R_a"] * sp.sin(angle)
        T += sp.Rational(1, 2) * d["m_w"] * (cx.diff(t) ** 2 + cy.diff(t) ** 2) \
            + sp.Rational(1, 2) * d["I_w"] * angle.diff(t) ** 2
        V += d["m_w"] * g * cy + sp.Rational(1, 2) * d["K_T"] * phi ** 2 \
            + sp.Rational(1, 2) * d["k_ground"] * (sp.Float(0.3) - wy) ** 2
    coordinates = [y, th, *phis]
    method = LagrangesMethod(T - V, coordinates)
    method.form_lagranges_equations()
    return method, coordinates


def bench_assembly(repeats=3):
    from scipy.linalg import eigh
    from .core import assemble
    from .solvers import build, natural_modes, static_equilibrium
    kernel_s, _ = _median_wall(lambda: assemble(kernel_layout()), repeats)
    compiled = build(kernel_layout())
    p = compiled.p()
    settled = static_equilibrium(compiled, p)
    ours = natural_modes(compiled, p, settled.q).f_hz
    try:
        import sympy as sp
    except ImportError:
        return {"kernel_s": kernel_s, "sympy_s": None, "note": "sympy not installed"}
    start = time.perf_counter()
    method, coordinates = sympy_layout()
    M, F = method.mass_matrix, method.forcing
    sympy_s = time.perf_counter() - start
    # linearise sympy's equations numerically at our equilibrium (the coordinates are the same)
    values = dict(zip(coordinates, settled.q))
    speeds = {c.diff(sp.Symbol("t")): 0 for c in coordinates}
    M_num = np.array(M.subs(speeds).subs(values).evalf(), dtype=float)
    K_sym = -F.jacobian(coordinates)
    K_num = np.array(K_sym.subs(speeds).subs(values).evalf(), dtype=float)
    w2 = eigh(0.5 * (K_num + K_num.T), M_num, eigvals_only=True)
    theirs = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    return {"kernel_s": kernel_s, "sympy_s": sympy_s, "speedup": sympy_s / kernel_s,
            "f_hz_kernel": list(map(float, ours)), "f_hz_sympy": list(map(float, theirs)),
            "max_f_difference_rel": float(np.max(np.abs(np.sort(ours) / np.sort(theirs) - 1)))}
