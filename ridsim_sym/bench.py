"""`ridsim bench`: what the runs cost, side by side in one process.

Cases (DESIGN.md contract names): `obstacle-6in` (m113a1-B MODEL III, adaptive continuous spring,
track 2, 6" half-round at 14.3 km/h, 2.5 s) and `lete48` (the same vehicle on the synthetic
LETE48 course at 13.5 km/h, 20 s). For each: cold compile into an empty cache, warm wall time of
the IDAS integration (median of repeats), IDAS statistics, real-time factor, and two ratios:
against scipy.integrate.solve_ivp (BDF, same tolerances, step bound and output grid, driven by
the same compiled residual, mass matrix and Jacobian) and against the thesis's MicroVAX run
times (data_and_targets.md sec 6; the thesis's MODEL II adaptive spring + track 2 runs, the
closest it reports). solve_ivp runs the first `ivp_window_s` of each case only (the ratio is
of equal windows: on LETE48 it would take many minutes).

Assembly: time to derive M and F of the M113A1 MODEL III layout (hull, five trailing arms on
torsion bars, a linear ground spring under each wheel so that it has an equilibrium) with the
kernel, against sympy.physics.mechanics' LagrangesMethod on the same layout written
independently, and the natural frequencies of both.
"""
from __future__ import annotations

import os
import resource
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from . import pipeline

MICROVAX_S = {"obstacle-6in": 293.0, "lete48": 6188.0}
CASES = {"obstacle-6in": ("half-round-6in", 14.3, 2.5), "lete48": ("lete48", 13.5, 20.0)}


def _median_wall(function, repeats):
    walls, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        walls.append(time.perf_counter() - start)
    return statistics.median(walls), value


def solve_ivp_run(case, q0, t_end, rtol, atol, max_step, dt_out=1 / 150):
    """The same problem as an explicit ODE for solve_ivp: qdd = M(q)^-1 F, F = -(DAE residual at
    qdd = 0); Jacobian M^-1 dF/dx from the compiled DAE Jacobian (dM/dq qdd left out, as an
    approximate Newton matrix may)."""
    from scipy.integrate import solve_ivp
    functions = case.model.functions
    dae, mass = functions["dae"], functions["mass"]
    jacobian = dae.jacobian()
    ALG_X = jacobian.name_out().index("jac_alg_x")
    n = case.model.n
    p_dae = np.concatenate([case.p, [0.0]])
    zero = np.zeros(n)

    def rhs(t, x):
        out = dae(t, x, zero, p_dae, [])
        F = -np.array(out[1]).ravel()
        return np.concatenate([x[n:], np.linalg.solve(np.array(mass(t, x[:n], case.p)), F)])

    def jac(t, x):
        out = dae(t, x, zero, p_dae, [])
        d_alg_dx = np.array(jacobian(t, x, zero, p_dae, [], *out)[ALG_X])    # -dF/dx
        M = np.array(mass(t, x[:n], case.p))
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :] = np.linalg.solve(M, -d_alg_dx)
        return J

    t_eval = dt_out * np.arange(int(round(t_end / dt_out)) + 1)
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, t_eval[-1]), np.concatenate([q0, zero]), method="BDF",
                         t_eval=t_eval, rtol=rtol, atol=atol, jac=jac,
                         max_step=max_step or np.inf)
    return time.perf_counter() - start, solution


def bench_case(name, repeats=3, ivp_window_s=2.5):
    course, speed, t_end = CASES[name]
    from .core import compile as compile_module
    with tempfile.TemporaryDirectory() as empty:
        previous = os.environ.get("RIDSIM_CACHE")
        os.environ["RIDSIM_CACHE"] = empty
        compile_module.forget_loaded()
        try:
            cold = pipeline.prepare("m113a1-B", course, model="III", speed_kmh=speed)
        finally:
            if previous is None:
                os.environ.pop("RIDSIM_CACHE")
            else:
                os.environ["RIDSIM_CACHE"] = previous
            compile_module.forget_loaded()
    compile_s = cold.model.build_info["compile_s"]
    case = pipeline.prepare("m113a1-B", course, model="III", speed_kmh=speed)   # warm cache
    settled = pipeline.equilibrium(case)
    walls = []
    for _ in range(repeats + 1):          # the first builds the integrator: a warm-up
        result = pipeline.run(case, t_end)[0]
        walls.append(result.wall_s)
    walls = walls[1:]
    wall = statistics.median(walls)
    window = min(ivp_window_s, t_end)
    rtol = pipeline.RIDE_RTOL
    atol = rtol / 100
    max_step = pipeline.max_step(case)
    idas_window = pipeline.simulate(case.model, case.p, settled.q, window, max_step=max_step,
                                    rtol=rtol, atol=atol)
    ivp_wall, ivp = solve_ivp_run(case, settled.q, window, rtol, atol, max_step)
    with tempfile.TemporaryDirectory() as folder:
        from .io import write_run
        archive = Path(folder) / "one_run.h5"
        write_run(archive, "bench", result, case.vehicle.spec)
        archive_mb = archive.stat().st_size / 1e6
    return {"name": name, "sim_time_s": t_end, "wall_s": wall, "compile_s": compile_s,
            "realtime_factor": t_end / wall,
            "speedup_vs_solve_ivp": ivp_wall / idas_window.wall_s,
            "speedup_vs_microvax": MICROVAX_S[name] / wall, "nsteps": result.stats["nsteps"],
            "solver": result.stats, "walls_s": walls,
            "solve_ivp": {"window_s": window, "wall_s": ivp_wall, "idas_wall_s":
                          idas_window.wall_s, "nfev": int(ivp.nfev), "njev": int(ivp.njev),
                          "status": int(ivp.status),
                          "max_seat_difference_g": float(np.max(np.abs(
                              ivp.y[0] - idas_window.q[:len(ivp.t), 0]))) if ivp.success
                          else None},
            "archive_mb_per_run": archive_mb, "microvax_s": MICROVAX_S[name]}


def run(names=("obstacle-6in", "lete48"), repeats=3):
    cases = [bench_case(name, repeats) for name in names]
    assembly = bench_assembly()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"cases": cases, "assembly": assembly, "peak_rss_mb": peak_mb}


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
