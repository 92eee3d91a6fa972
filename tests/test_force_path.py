"""The force path (solvers/force_path.py): exact parts of the accelerations, one per force."""
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from ridsim_sym.core import Frame, Model
from ridsim_sym.core.assembly import assemble
from ridsim_sym.solvers.force_path import VELOCITY_TERMS, force_path, grouped

from models import trailing_arm


def states(equations, p, count=5, seed=1):
    """Random states of the model with their accelerations from M qdd = F (as a run has)."""
    model = equations.model
    rng = np.random.default_rng(seed)
    n = model.q.numel()
    evaluate = ca.Function("MF", [model.time, model.q, model.qd, model.parameters.symbols],
                           model.resolve(equations.M, equations.F))
    t = np.linspace(0.0, 0.4, count)
    q, qd = 0.05 * rng.normal(size=(count, n)), 0.5 * rng.normal(size=(count, n))
    qdd = np.array([np.linalg.solve(*(np.asarray(v, dtype=float) for v in
                                      evaluate(t[k], q[k], qd[k], p))).ravel()
                    for k in range(count)])
    return t, q, qd, qdd


def test_the_parts_sum_to_the_runs_own_accelerations():
    """On the trailing arm (hull, arm on a torsion bar with a damper, a force on the wheel,
    moving forward): the hull parts sum to m_h y_h'' and I_h theta_h'', the seat's parts to the
    seat's acceleration (velocity products included), at every state, to 1e-9."""
    model, s = trailing_arm()
    seat = Frame(ca.vertcat(model.time, s["Y0"] + model.q[0]), model.q[1]).point(1.0, 0.2)
    model.output("seat_acc_y", model.acceleration(seat[1]), "m/s^2")
    equations = assemble(model)
    p = np.array(model.parameters.values()).ravel()
    t, q, qd, qdd = states(equations, p)
    out = ca.Function("o", [model.time, model.q, model.qd, model.qdd, model.parameters.symbols],
                      [model.outputs["seat_acc_y"].expr])
    seat_acc = np.array([float(out(t[k], q[k], qd[k], qdd[k], p)) for k in range(t.size)])
    run = SimpleNamespace(t=t, q=q, qd=qd, qdd=qdd, outputs={"seat_acc_y": seat_acc})
    path = force_path(equations, run, p)
    assert path.names[-1] == VELOCITY_TERMS
    assert {"torsion_bar", "damper", "ground", "gravity"} <= set(path.names)
    names = model.coordinate_names
    np.testing.assert_allclose(path.hull_force.sum(axis=1),
                               3660.0 * qdd[:, names.index("y_h")], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(path.pitch_moment.sum(axis=1),
                               6600.0 * qdd[:, names.index("theta_h")], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(path.output.sum(axis=1), seat_acc, rtol=1e-9, atol=1e-9)
    together = grouped(path, lambda name: "all")
    np.testing.assert_allclose(together.output[:, 0], seat_acc, rtol=1e-9, atol=1e-9)


def test_a_force_reaches_only_the_bodies_it_acts_on_when_the_masses_are_uncoupled():
    """Quarter car (hull y_h on a spring over a wheel on a tyre): M is diagonal, so the tyre's
    part of the hull's acceleration is 0 and the spring's is k (y_w - y_h) / m_h, gravity's
    -g; the unit's parts (spring, damper) are each their own force over the mass."""
    from ridsim_sym.components import UnitLaw
    m = Model("quarter")
    yh, yw = m.coordinate("y_h"), m.coordinate("y_w")
    m.body("hull", m.parameter("m_h", 400.0, "kg"), 0.0, Frame(ca.vertcat(0, 1.0 + yh.q), 0))
    m.body("wheel", 40.0, 0.0, Frame(ca.vertcat(0, 0.3 + yw.q), 0))
    UnitLaw(k=2.0e4, c=1.5e3).declare(m, "susp", yw.q - yh.q, "m", "suspension")
    m.element("tyre", -yw.q, 2.0e5 * (-yw.q))
    equations = assemble(m)
    p = np.array(m.parameters.values()).ravel()
    t, q, qd, qdd = states(equations, p, count=3)
    path = force_path(equations, SimpleNamespace(t=t, q=q, qd=qd, qdd=qdd, outputs={}), p)
    part = {name: path.hull_force[:, c] / 400.0 for c, name in enumerate(path.names)}
    np.testing.assert_allclose(part["tyre"], 0.0, atol=1e-12)
    np.testing.assert_allclose(part["susp spring"], 2.0e4 * (q[:, 1] - q[:, 0]) / 400.0,
                               rtol=1e-12)
    np.testing.assert_allclose(part["susp damper"], 1.5e3 * (qd[:, 1] - qd[:, 0]) / 400.0,
                               rtol=1e-12)
    np.testing.assert_allclose(part["gravity"], -9.81, rtol=1e-9)
    np.testing.assert_allclose(part[VELOCITY_TERMS], 0.0, atol=1e-9)


def test_shares_of_the_peak_and_of_the_rms_sum_to_one():
    from ridsim_sym.solvers.force_path import ForcePath
    t = np.arange(100) / 100                        # one whole period: sin and cos orthogonal
    a, b = np.sin(2 * np.pi * t), 0.5 * np.cos(2 * np.pi * t)
    fp = ForcePath(t, ["a", "b"], np.zeros((100, 2)), np.zeros((100, 2)),
                   np.column_stack([a, b]), "seat")
    shares = fp.shares(fp.output)
    assert sum(v[0] for v in shares.values()) == pytest.approx(1.0)
    assert sum(v[1] for v in shares.values()) == pytest.approx(1.0)
    assert shares["a"][1] == pytest.approx(0.8)       # mean(a (a + b)) / mean((a + b)^2)
