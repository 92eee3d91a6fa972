"""solvers/native.py and cvode_driver.c: CVODE run from C on the compiled model is scikit-sundae's
CVODE with Python callbacks, to the bit, and so is a function over a run's columns; a failed
run keeps what it reached and says where."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.core.compile import compile_functions
from ridsim_sym.errors import SolveError
from ridsim_sym.solvers import integrators, native, simulate
from ridsim_sym.solvers.buffers import over_columns

WINDOW_S = 1.5


@pytest.fixture(scope="module")
def driver():
    """The driver, built into the tests' cache (conftest), or a skip saying why there is none."""
    library, why = native.driver()
    if library is None:
        pytest.skip(f"no CVODE driver here: {why}")
    return library


@pytest.fixture(scope="module")
def obstacle(driver):
    """m113a1-B MODEL III over the 6" half-round at 14.3 km/h, compiled."""
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="III", speed_kmh=14.3)
    assert native.available(case.model) is None, native.available(case.model)
    settled = pipeline.equilibrium(case)
    options = {"rtol": pipeline.RIDE_RTOL, "atol": pipeline.RIDE_RTOL / 100,
               "max_step": pipeline.max_step(case)}
    return case, np.concatenate([settled.q, np.zeros(case.model.n)]), options


def run(solver, x0, t_end=WINDOW_S, dt=1 / 150):
    return solver.advance(x0, 0.0, int(round(t_end / dt)), dt)


def test_over_columns_in_c_equals_the_loop_in_python(driver):
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    zero = ca.SX(1, 1)                           # structural zeros: 3 nonzeros in 5 rows
    out = ca.vertcat(x[0] * p[0] + t, zero, ca.sin(x[1]) * p[1], zero, x[2] ** 2)
    f = ca.Function("native_sample", [t, x, p], [out, ca.sum1(x)])
    compiled, info = compile_functions([f])
    rng = np.random.default_rng(3)
    count = 50
    columns = [rng.normal(size=(1, count)), rng.normal(size=(3, count)), np.array([2.0, -0.5])]
    ours = over_columns(compiled["native_sample"], columns, (0, 1), library=info["library"])
    python = over_columns(compiled["native_sample"], columns, (0, 1))
    for a, b in zip(ours, python):
        assert a.shape == b.shape and np.array_equal(a, b)
    assert np.all(ours[0][[1, 3]] == 0.0)
    np.testing.assert_allclose(ours[0][4], columns[1][2] ** 2, rtol=1e-15)
    # a library that does not hold the function: the loop in Python, the same numbers
    other = ca.Function("native_other", [t, x, p], [ca.sum1(x) * p[0]])
    _, other_info = compile_functions([other])
    misplaced = over_columns(compiled["native_sample"], columns, (0, 1),
                             library=other_info["library"])
    assert all(np.array_equal(a, b) for a, b in zip(misplaced, python))


def test_the_driver_is_scikit_sundaes_cvode_to_the_bit(obstacle):
    """The same CVODE, options and output times: the same states, right-hand sides and
    Jacobians; and its own step counts, which scikit-sundae's estimate (CVODE.step_counts, in
    one-step mode) comes within 5 % of."""
    case, x0, options = obstacle
    ours, ours_stats = run(integrators.NativeCVODE(case.model, case.p, options), x0)
    python = integrators.CVODE(case.model, case.p, options)
    theirs, theirs_stats = run(python, x0)
    assert np.array_equal(ours, theirs)
    assert ours_stats["nfevals"] == theirs_stats["nfevals"] > 1000
    assert ours_stats["njevals"] == theirs_stats["njevals"] > 5
    counted = python.step_counts(x0, WINDOW_S)
    assert ours_stats["nsteps"] == pytest.approx(counted["nsteps"], rel=0.05)
    assert ours_stats["rejected"] == pytest.approx(counted["rejected"], rel=0.1)
    assert ours_stats["rejected"] > 20                  # the obstacle's facets cost rejections
    assert ours_stats["residual_wall_s"] > 0 and ours_stats["jacobian_wall_s"] > 0


def test_a_progress_bar_and_a_second_run_do_not_change_the_driver_s_run(obstacle):
    """The driver returns every 0.5 s to tell a bar and goes on where it was; a second run on
    the same solver restarts it (CVodeReInit): both are the first run to the bit."""
    case, x0, options = obstacle
    solver = integrators.NativeCVODE(case.model, case.p, options)
    first, _ = run(solver, x0)
    again, _ = run(solver, x0)
    told = []
    solver.report_progress(told.append, 0.5)
    watched, _ = run(solver, x0)
    assert np.array_equal(first, again) and np.array_equal(first, watched)
    assert told == pytest.approx([0.5, 1.0, 1.5])


def test_a_driver_that_gives_up_keeps_what_it_reached_and_says_where(obstacle, monkeypatch):
    """At most 3 steps per output point: CVODE gives up where the obstacle makes it take more;
    the states up to there are the full run's, and the message names the time."""
    case, x0, options = obstacle
    full, _ = run(integrators.NativeCVODE(case.model, case.p, options), x0)
    monkeypatch.setattr(integrators, "MAX_STEPS_PER_OUTPUT", 3)
    with pytest.raises(SolveError, match=r"too much work\) \(at t = [0-9.]+ s\)") as failed:
        run(integrators.NativeCVODE(case.model, case.p, options), x0)
    reached, stats = failed.value.partial
    assert 0 < reached.shape[1] < full.shape[1]
    assert np.array_equal(reached, full[:, :reached.shape[1]])
    assert stats["nsteps"] > 0


def test_simulate_runs_on_the_driver_with_the_python_paths_outputs(obstacle, monkeypatch):
    """simulate() takes the driver for a compiled model; its result (states, derivatives and
    every named output, evaluated over the run's columns in C) is the Python path's."""
    case, x0, options = obstacle
    args = (case.model, case.p, x0[:case.model.n], WINDOW_S)
    kwargs = {"max_step": options["max_step"], "rtol": options["rtol"],
              "atol": options["atol"]}
    ours = simulate(*args, **kwargs)
    monkeypatch.setattr(native, "driver", lambda: (None, "switched off"))
    theirs = simulate(*args, **kwargs)
    assert ours.stats["nsteps"] is not None and theirs.stats["nsteps"] is None
    assert np.array_equal(ours.q, theirs.q) and np.array_equal(ours.qdd, theirs.qdd)
    assert ours.outputs.keys() == theirs.outputs.keys()
    for name in ours.outputs:
        assert np.array_equal(ours.outputs[name], theirs.outputs[name]), name


def test_ctrl_c_stops_a_long_run_in_the_driver_within_a_second_of_simulated_time(obstacle):
    """Python handles a signal only between its own instructions, and the driver runs in C: it
    returns every RETURN_EVERY_S (1 s) of simulated time, so a KeyboardInterrupt raised by the
    handler of a signal that came 1 ms in surfaces after the first second of a 30 s run, not
    at its end (the interrupted call takes under half the uninterrupted run's time; about a
    thirtieth is expected)."""
    import signal
    import time
    case, x0, options = obstacle
    solver = integrators.NativeCVODE(case.model, case.p, options)
    start = time.perf_counter()
    run(solver, x0, t_end=30.0)
    whole = time.perf_counter() - start

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        start = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            signal.setitimer(signal.ITIMER_REAL, 0.001)
            run(solver, x0, t_end=30.0)
        interrupted = time.perf_counter() - start
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert interrupted < 0.5 * whole, (interrupted, whole)
