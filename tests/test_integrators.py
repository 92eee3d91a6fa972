"""The integrators against a tight-tolerance reference, and the kernel's chain-rule Jacobians
against CasADi's AD of the same resolved equations. On CasADi's VM (no compile)."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.ride import ride_metrics
from ridsim_sym.solvers import simulate
from ridsim_sym.solvers.integrators import INTEGRATORS

WINDOW_S = 1.5          # all five road wheels of the M113A1 cross the 6" obstacle by ~0.95 s
METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")


@pytest.fixture(scope="module")
def obstacle():
    """m113a1-B MODEL III (adaptive spring, track 2) over the 6" half-round at 14.3 km/h, and the
    reference metrics at rtol 1e-5."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("RIDSIM_COMPILE", "0")
        case = pipeline.prepare("m113a1-B", "half-round-6in", model="III", speed_kmh=14.3)
        settled = pipeline.equilibrium(case)
        reference = simulate(case.model, case.p, settled.q, WINDOW_S,
                             max_step=pipeline.max_step(case), rtol=1e-5, atol=1e-7)
        yield case, settled, ride_metrics(reference)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_every_integrator_agrees_with_a_tight_reference(obstacle, integrator):
    case, settled, reference = obstacle
    rtol = pipeline.RIDE_RTOL
    result = simulate(case.model, case.p, settled.q, WINDOW_S, max_step=pipeline.max_step(case),
                      rtol=rtol, atol=rtol / 100, integrator=integrator)
    ours = ride_metrics(result)
    assert reference["seat_peak_g"] > 0.3                  # the obstacle was felt
    for metric in METRICS:
        assert ours[metric] == pytest.approx(reference[metric], rel=5e-3), metric
    assert result.stats["njevals"] > 0 and result.stats["nfevals"] > result.stats["njevals"]


def test_cvode_reuses_its_jacobian_across_steps(obstacle):
    case, settled, _ = obstacle
    rtol = pipeline.RIDE_RTOL
    run = lambda name: simulate(case.model, case.p, settled.q, WINDOW_S,
                                max_step=pipeline.max_step(case), rtol=rtol, atol=rtol / 100,
                                integrator=name).stats
    cvode, cvodes = run("cvode"), run("cvodes")
    # CasADi's CVODES evaluates the Jacobian at every linear setup, CVODE about every 50 steps
    assert cvodes["njevals"] > 4 * cvode["njevals"]


def test_where_cvode_gives_up_cvodes_takes_over_from_the_last_point_reached(obstacle,
                                                                             monkeypatch):
    """simulate.FALLBACK: CVODE runs the whole run in one call and is made to give up after
    0.6 s, keeping the points it reached; CasADi's CVODES runs one segment from there, CVODE
    the rest, and the run's metrics are the tight reference's as any integrator's are."""
    from ridsim_sym.errors import SolveError
    from ridsim_sym.solvers import integrators
    case, settled, reference = obstacle
    advance, calls, cvodes_calls = integrators.CVODE.advance, [], []

    def giving_up_once(self, x, t_offset, k, dt):
        calls.append((t_offset, k))
        if len(calls) == 1:
            reached = int(round(0.6 / dt))
            states, stats = advance(self, x, t_offset, reached, dt)
            raise SolveError("CVODE: made to give up", partial=(states, stats))
        return advance(self, x, t_offset, k, dt)

    cvodes_advance = integrators.CasadiIntegrator.advance

    def recording(self, x, t_offset, k, dt):
        cvodes_calls.append((t_offset, k))
        return cvodes_advance(self, x, t_offset, k, dt)

    monkeypatch.setattr(integrators.CVODE, "advance", giving_up_once)
    monkeypatch.setattr(integrators.CasadiIntegrator, "advance", recording)
    rtol = pipeline.RIDE_RTOL
    result = simulate(case.model, case.p, settled.q, WINDOW_S, max_step=pipeline.max_step(case),
                      rtol=rtol, atol=rtol / 100, integrator="cvode")
    dt = 1 / 150
    assert result.status == "ok" and result.stats["fallback_segments"] == 1
    assert calls[0] == (0.0, int(round(WINDOW_S / dt)))              # one call for the run
    assert len(cvodes_calls) == 1 and cvodes_calls[0][0] == pytest.approx(0.6)
    assert calls[1][0] == pytest.approx(0.6 + cvodes_calls[0][1] * dt)   # CVODE again after
    assert result.t.size == int(round(WINDOW_S / dt)) + 1
    assert np.all(np.diff(result.t) > 0)
    ours = ride_metrics(result)
    for metric in METRICS:
        assert ours[metric] == pytest.approx(reference[metric], rel=5e-3), metric


def test_a_progress_bar_does_not_change_the_run(obstacle):
    """CVODE runs the whole run in one call and tells a progress bar from its right-hand side
    (integrators.CVODE.report_progress): the run with a bar is the run without, to the bit,
    and the bar hears about every 0.5 s, ending at the run's end."""
    case, settled, _ = obstacle
    told = []
    run = lambda progress: simulate(case.model, case.p, settled.q, WINDOW_S,
                                    max_step=pipeline.max_step(case), rtol=pipeline.RIDE_RTOL,
                                    atol=pipeline.RIDE_RTOL / 100, progress=progress)
    quiet, watched = run(None), run(lambda done, total: told.append((done, total)))
    assert np.array_equal(quiet.q, watched.q) and np.array_equal(quiet.qd, watched.qd)
    assert len(told) >= 3 and told[-1] == (pytest.approx(WINDOW_S), pytest.approx(WINDOW_S))
    assert all(b[0] >= a[0] for a, b in zip(told, told[1:]))


@pytest.mark.parametrize("system", ["ode", "dae"])
def test_chain_rule_jacobian_equals_ad_of_the_resolved_equations(obstacle, system):
    """The kernel's Jacobian (each call's own Jacobian chained into the equations) against
    CasADi's AD of the equations with the calls inlined, on a state where every road wheel and
    the track touch the 6" obstacle's course."""
    case, settled, _ = obstacle
    equations = case.model.equations
    function = getattr(equations, f"{system}_function")()
    ours = getattr(equations, f"{system}_jacobian")()
    inputs = function.sx_in()
    x = inputs[1]
    # CasADi's AD through the calls: their forward and reverse derivatives, once per state
    out = function(*inputs)
    first, block = (0, "jac_ode_x") if system == "ode" else (1, "jac_alg_x")
    reference = ca.Function("reference", inputs, [ca.jacobian(out[first], x)])
    rng = np.random.default_rng(3)
    n = case.model.n
    for t_value in (0.3, 0.55, 0.8):
        q = settled.q + rng.normal(0, 1e-3, n)
        state = np.concatenate([q, rng.normal(0, 0.05, n)])
        accel = rng.normal(0, 1.0, n) if system == "dae" else np.zeros(0)
        args = [t_value, state, accel, np.append(case.p, 0.0), np.zeros(0)]
        nominal = function(*args)
        J = ours(*args, *nominal)
        ours_block = np.array(J[ours.name_out().index(block)])
        theirs = np.array(reference(*args))
        scale = np.abs(theirs).max()
        np.testing.assert_allclose(ours_block, theirs, rtol=1e-8, atol=1e-10 * scale)
