"""The integrators a run can use. Each advances x = [q; qd] over one segment of output points and
counts its work in the same statistics.

  cvode   SUNDIALS CVODE (BDF, dense direct solver) on the compiled explicit ODE qdd = M^-1 F
          and its compiled Jacobian. Where the model is compiled, run from C (NativeCVODE:
          solvers/native.py and cvode_driver.c, the CVODE library scikit-sundae ships, no
          Python between CVODE and the compiled functions: a ride run in about half the time);
          otherwise scikit-sundae's CVODE with Python callbacks (CVODE), through CasADi
          FunctionBuffers (about 1 us a call; an ordinary CasADi call from Python converts its
          arguments for 200 us). The two are the same CVODE on the same functions: the same
          states to the bit (tests/test_native.py).
          CVODE's own linear-solver interface keeps a Jacobian until the Newton iteration
          stalls or 50 steps have passed, which the CasADi integrators below do not: they
          evaluate the Jacobian at every linear setup, about one step in four.
  cvodes  CasADi's CVODES on the same ODE and Jacobian (no Python in the loop).
  idas    CasADi's IDAS on the DAE M qdd = F, qdd algebraic, with the kernel's Jacobian.

Statistics: nsteps, netfails (error-test failures), rejected (every step attempt that was
rejected: error-test and nonlinear-convergence failures), None where the wrapper does not
report them (scikit-sundae's CVODE: CVODE.step_counts counts them on a separate pass), nfevals
(residual or right-hand-side evaluations), njevals (Jacobians), and the wall time spent in each.

An integrator whose `keeps_partial` is true gives, when it fails inside a segment, the output
points it reached (SolveError.partial: (states as columns, stats)); simulate() then runs a whole
run as one segment, for a restart costs steps (BDF starts again at order 1 with a small step:
2-3 % of the right-hand sides of the 6" run at 0.5 s segments), and tells a progress bar as it
goes (report_progress: scikit-sundae's from the right-hand side's callback, the driver by
returning to Python and going on), so that a run gives the same numbers with a bar or without.
CasADi's integrators return nothing from a failed call, so they keep to short segments.
"""
from __future__ import annotations

import ctypes
import os
import sys
import tempfile
import time
from contextlib import contextmanager

import numpy as np

from ..errors import InputError, SolveError
from . import native
from .buffers import BoundCall, over_columns

INTEGRATORS = ("cvode", "cvodes", "idas")
DEFAULT = "cvode"
# CVODE's steps between two output points (1/150 s apart: a run takes a few each) before it gives
# up on a segment, and simulate() runs it again with CasADi's CVODES (simulate.FALLBACK): 5000
# is a stall, not a hard stretch; the stall measured there cost 1.6 s at 5000 and 42 s at 100 000.
MAX_STEPS_PER_OUTPUT = 5000
RETURN_EVERY_S = 1.0                  # NativeCVODE: the longest stretch it runs in C (advance)
STAT_KEYS = ("nsteps", "netfails", "rejected", "nfevals", "njevals", "residual_wall_s",
             "jacobian_wall_s")


@contextmanager
def solver_output(kept: list):
    """Inside: what compiled code prints on the process's stdout and stderr (SUNDIALS's
    warnings, "t + h = t on the next step", by the hundred on a stiff stretch) goes to a
    scratch file instead, whose lines are appended to `kept` on the way out; the command
    line's output (a --json object, the progress bar) stays clean."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as scratch:
        os.dup2(scratch.fileno(), 1)
        os.dup2(scratch.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            if scratch.tell():
                scratch.seek(0)
                kept.extend(line for line in scratch.read().decode(errors="replace")
                            .splitlines() if line.strip())


def integrator(name, model, p, options) -> "CasadiIntegrator | NativeCVODE | CVODE":
    """Integrator `name` for `model` at parameters p; "cvode" is the driver's (NativeCVODE)
    where native.available(model), else scikit-sundae's with Python callbacks (CVODE)."""
    if name not in INTEGRATORS:
        raise InputError(f"unknown integrator {name!r}: use one of {', '.join(INTEGRATORS)}")
    if name != "cvode":
        return CasadiIntegrator(name, model, p, options)
    return NativeCVODE(model, p, options) if native.available(model) is None else CVODE(
        model, p, options)


class CasadiIntegrator:
    """CasADi's CVODES or IDAS on the compiled system; options: rtol, atol, max_step."""

    keeps_partial = False

    def __init__(self, kind, model, p, options):
        self.kind, self.model, self.p = kind, model, np.asarray(p, dtype=float)
        self.options = {"abstol": options["atol"], "reltol": options["rtol"],
                        "max_num_steps": 100000}
        if kind == "idas":
            # The algebraic states are the accelerations qdd: they jump wherever a contact
            # force changes fast, so they are kept out of IDAS's error test; with them in it
            # IDAS stalls at the first facet of a half-round obstacle (IDA_TOO_MUCH_WORK).
            self.options["suppress_algebraic"] = True
        if options.get("max_step") is not None:
            self.options["max_step_size"] = float(options["max_step"])

    def advance(self, x, t_offset, k, dt):
        """States at t_offset + dt, ..., t_offset + k dt (columns) and this segment's stats."""
        solver = self.model.integrator(self.kind, k, dt, self.options)
        p_dae = np.append(self.p, t_offset)
        try:
            if self.kind == "idas":
                z = accelerations(self.model, np.array([t_offset]), x[:, None], self.p)[:, 0]
                out = solver(x0=x, z0=z, p=p_dae)
            else:
                out = solver(x0=x, p=p_dae)
        except RuntimeError as error:
            raise SolveError(_last_line(error)) from None
        s = solver.stats()
        stats = {"nsteps": s["nsteps"], "netfails": s["netfails"],
                 "rejected": s["netfails"] + s["nncfails"], "nfevals": s["nfevals"],
                 "njevals": s["n_call_jacF"], "residual_wall_s": s["t_wall_daeF"],
                 "jacobian_wall_s": s["t_wall_jacF"]}
        return np.array(out["xf"]), stats


class CVODE:
    """scikit-sundae's CVODE on the compiled ODE; see the module docstring."""

    keeps_partial = True

    def __init__(self, model, p, options):
        try:
            from sksundae.cvode import CVODE as Solver
        except ImportError:
            raise InputError("integrator cvode needs scikit-sundae: pip install scikit-sundae, "
                             "or choose --integrator cvodes") from None
        n2 = 2 * model.n
        ode, jacobian, block, (rows, cols) = ode_and_jacobian(model)
        self._p_dae = np.append(np.asarray(p, dtype=float), 0.0)
        self._t, self._x = np.zeros(1), np.zeros(n2)
        shared = {0: self._t, 1: self._x, 3: self._p_dae}
        rhs = BoundCall(ode, shared)
        jac = BoundCall(jacobian, shared, outputs=[block])
        self._bound = (rhs, jac)                 # a buffer's arrays must stay referenced
        self._rhs, self._rhs_out = rhs.evaluate, rhs.results[0]
        self._jac, self._jac_out = jac.evaluate, jac.results[block]
        self._jac_rows, self._jac_cols = np.array(rows), np.array(cols)
        self.stats = dict.fromkeys(STAT_KEYS, 0.0)
        self.stats.update(nsteps=None, netfails=None, rejected=None)
        self._report, self._report_every, self._report_at = None, np.inf, np.inf
        self._settings = {"jacfn": self.jacobian, "linsolver": "dense", "rtol": options["rtol"],
                          "atol": options["atol"], "max_step": options.get("max_step") or 0.0,
                          "max_num_steps": MAX_STEPS_PER_OUTPUT}
        self._solver = Solver(self.rhs, **self._settings)

    def step_counts(self, x, t_end) -> dict:
        """{nsteps, rejected}: CVODE's accepted and rejected steps from x at t = 0 to t_end,
        which scikit-sundae does not report; counted on a run of their own in CVODE's one-step
        mode (the same solver, options and first call as advance's whole run). Each attempt
        at a step evaluates the right-hand side at its own t_n + h alone (Newton's iterations
        at that one time, the Jacobian by its own callback), and a rejected attempt's h is
        cut: so a step's attempts are the distinct times after t_n its evaluations asked for.
        The first step is counted as one: CVODE's initial-step estimate evaluates at trial
        times of its own before it."""
        from sksundae.cvode import CVODE as Solver
        times = []

        def recording(t, y, yp):
            times.append(t)
            self.rhs(t, y, yp)

        solver = Solver(recording, **self._settings)
        solver.init_step(0.0, np.asarray(x, dtype=float))
        steps = rejected = 0
        t_reached = 0.0
        while t_reached < t_end:
            first = len(times)
            step = solver.step(t_end, "onestep", t_end)
            if not step.success:
                raise SolveError(f"CVODE: {step.message} (at t = {float(step.t):.6g} s)")
            if steps:
                attempts = {t for t in times[first:] if t > t_reached}
                rejected += len(attempts) - 1
            steps += 1
            t_reached = float(step.t)
        return {"nsteps": steps, "rejected": rejected}

    def report_progress(self, callback, every_s):
        """Call callback(t) whenever the integration passes another every_s seconds: a whole
        run is one call to CVODE, and a progress bar is told from inside it."""
        self._report, self._report_every, self._report_at = callback, every_s, every_s

    def rhs(self, t, y, yp):
        """yp = the compiled ODE at (t, y), written in place (CVODE's callback signature)."""
        if t >= self._report_at:
            self._report_at = t + self._report_every
            self._report(t)
        start = time.perf_counter()
        self._t[0] = t
        self._x[:] = y
        self._rhs()
        yp[:] = self._rhs_out
        self.stats["residual_wall_s"] += time.perf_counter() - start

    def jacobian(self, t, y, yp, JJ):
        """JJ = d yp / d y at (t, y), dense, written in place."""
        start = time.perf_counter()
        self._t[0] = t
        self._x[:] = y
        self._jac()
        JJ[:, :] = 0.0
        JJ[self._jac_rows, self._jac_cols] = self._jac_out
        self.stats["jacobian_wall_s"] += time.perf_counter() - start

    def advance(self, x, t_offset, k, dt):
        self._p_dae[-1] = 0.0          # CVODE runs on the global clock
        before = dict(self.stats)
        times = t_offset + dt * np.arange(k + 1)
        solution = self._solver.solve(times, np.asarray(x, dtype=float))
        stats = {key: (self.stats[key] - before[key]) if before[key] is not None else None
                 for key in STAT_KEYS}
        stats.update(nfevals=int(solution.nfev), njevals=int(solution.njev))
        states = np.asarray(solution.y)[1:].T
        if not solution.success:
            # the last column is where CVODE stopped, between two output points
            raise SolveError(f"CVODE: {solution.message} (at t = {float(solution.t[-1]):.6g} s)",
                             partial=(states[:, :-1], stats))
        return states, stats


# CVODE's return flags (SUNDIALS 7, cvode.h) as its messages say them
CV_MESSAGES = {-1: "could not reach the output time within the step limit (too much work)",
               -2: "could not satisfy the demanded accuracy", -3: "error test failures "
               "at the minimum step", -4: "convergence failures at the minimum step",
               -6: "the linear solver's setup failed", -7: "the linear solver's solve failed",
               -8: "the right-hand side failed", -9: "the right-hand side failed at the "
               "first call", -10: "repeated recoverable right-hand-side errors"}


class NativeCVODE:
    """The same CVODE as CVODE above, run by solvers/cvode_driver.c on the model library's
    compiled ODE and Jacobian, with no Python between CVODE and them (native.py); the same
    options, steps and states, and it counts the steps and rejected steps itself."""

    keeps_partial = True

    def __init__(self, model, p, options):
        self._library = native.driver()[0]
        self.n2 = 2 * model.n
        ode, jacobian, block, (rows, cols) = ode_and_jacobian(model)
        path = model.build_info["library"]
        p_dae = np.append(np.asarray(p, dtype=float), 0.0)       # CVODE runs on the global clock
        self._rhs = native.CompiledCall(path, ode, {3: p_dae}, outputs=[0])
        self._jac = native.CompiledCall(path, jacobian, {3: p_dae}, outputs=[block])
        self._jac_rows = np.array(rows, dtype=np.intc)
        self._jac_cols = np.array(cols, dtype=np.intc)
        self._jac_nz = self._jac.results[block]
        self._report, self._report_every = None, np.inf
        max_step = options.get("max_step") or 0.0
        self._solver = self._library.ridsim_cvode_new(
            ctypes.byref(self._rhs.struct), ctypes.byref(self._jac.struct), self.n2,
            len(rows), self._jac_rows.ctypes.data, self._jac_cols.ctypes.data,
            self._jac_nz.ctypes.data, options["rtol"], options["atol"], max_step,
            MAX_STEPS_PER_OUTPUT)
        if not self._solver:
            raise MemoryError("the CVODE driver could not allocate its solver")

    def __del__(self):
        if getattr(self, "_solver", None):
            self._library.ridsim_cvode_free(self._solver)
            self._solver = None

    def report_progress(self, callback, every_s):
        """Call callback(t) each time the integration passes another every_s seconds (the run
        goes on from where it returned: the same steps with a bar or without)."""
        self._report, self._report_every = callback, every_s

    def _counts(self):
        counts, seconds = (ctypes.c_long * 5)(), (ctypes.c_double * 2)()
        self._library.ridsim_cvode_stats(self._solver, counts, seconds)
        return list(counts), list(seconds)

    def advance(self, x, t_offset, k, dt):
        times = t_offset + dt * np.arange(1, k + 1)
        x0 = np.ascontiguousarray(x, dtype=float)
        _, (rhs_before, jac_before) = self._counts()
        flag = self._library.ridsim_cvode_start(self._solver, t_offset, x0.ctypes.data,
                                                times[-1])
        if flag < 0:
            raise SolveError(f"CVODE could not be set up (flag {flag})")
        states = np.empty((k, self.n2))
        reached, t_reached = ctypes.c_int(), ctypes.c_double()
        # back in Python at least every RETURN_EVERY_S of simulated time, so that Ctrl-C (which
        # Python handles only between its own instructions) stops a long run there
        every = min(self._report_every, RETURN_EVERY_S)
        per_chunk = max(1, int(round(every / dt)))
        done = 0
        while done < k:
            chunk = min(per_chunk, k - done)
            flag = self._library.ridsim_cvode_advance(
                self._solver, times[done:].ctypes.data, chunk, states[done:].ctypes.data,
                ctypes.byref(reached), ctypes.byref(t_reached))
            done += reached.value
            if flag < 0:
                break
            if self._report is not None:
                self._report(times[done - 1])
        counts, (rhs_after, jac_after) = self._counts()
        nsteps, netfails, nncfails, nfevals, njevals = counts
        stats = {"nsteps": nsteps, "netfails": netfails, "rejected": netfails + nncfails,
                 "nfevals": nfevals, "njevals": njevals,
                 "residual_wall_s": rhs_after - rhs_before,
                 "jacobian_wall_s": jac_after - jac_before}
        columns = states[:done].T
        if flag < 0:
            failed = self._library.ridsim_cvode_failed_call(self._solver)
            said = (CV_MESSAGES.get(flag, f"flag {flag}") if not failed else
                    f"the compiled {'right-hand side' if failed == 1 else 'Jacobian'} failed")
            raise SolveError(f"CVODE: {said} (at t = {t_reached.value:.6g} s)",
                             partial=(columns, stats))
        return columns, stats


def ode_and_jacobian(model):
    """(the compiled ODE, its Jacobian function, the index of the Jacobian's d ode / d x block,
    that block's (rows, columns)): what CVODE evaluates, in either driver."""
    ode = model.system("cvodes")
    jacobian = ode.jacobian()
    block = jacobian.name_out().index("jac_ode_x")
    return ode, jacobian, block, jacobian.sparsity_out(block).get_triplet()


def accelerations(model, t, x, p) -> np.ndarray:
    """qdd = M^-1 F at the states x (columns) and times t."""
    return derivatives(model, t, x, p)[model.n:]


def derivatives(model, t, x, p) -> np.ndarray:
    """x' = [q'; qdd] at the states x (columns) and times t (q' is qd but for the first-order
    states, whose rates it holds); by buffer calls (buffers.over_columns), not a CasADi map."""
    ode = model.system("cvodes")
    return over_columns(ode, [np.reshape(np.asarray(t, dtype=float), (1, -1)), x, np.zeros(0),
                              np.append(p, 0.0), np.zeros(0)],
                        library=model.build_info.get("library"))[0]


def _last_line(error) -> str:
    lines = [line for line in str(error).splitlines() if line.strip()]
    return lines[-1].strip()[:300] if lines else type(error).__name__
