import math

import numpy as np
import pytest

from agh_biped_control.planning.footsteps import FootstepPlan, default_plan
from agh_biped_control.planning.ismpc import ISMPC, TAILS
from agh_biped_control.planning.lip_walk import walk


def start_state(plan):
    s = np.zeros((2, 3))
    s[:, 0] = s[:, 2] = plan.start_zmp
    return s


@pytest.mark.parametrize("tail", TAILS)
def test_a_walk_keeps_the_zmp_in_the_box_and_ends_at_rest(tail):
    plan = default_plan(n_steps=8)
    w = walk(ISMPC(plan=plan, tail=tail, horizon=1.5))
    assert w.failures == 0
    assert w.zmp_violation_m < 1e-4  # solver tolerance
    assert w.ok
    assert w.com[-1] == pytest.approx(plan.end_zmp, abs=0.051)
    assert w.com[:, 0].max() > 0.6  # it really walked


def test_stability_constraint_is_the_capture_point_condition():
    """The first solution satisfies x_c + xd_c / omega = omega int e^{-omega t} z dt (truncated tail)."""
    plan = default_plan(n_steps=8)
    mpc = ISMPC(plan=plan, tail="truncated", horizon=2.0)
    s = start_state(plan)
    s[:, 1] = [0.05, -0.03]  # moving
    res = mpc.step(s, 0.3)
    assert res.ok
    z = res.states[:, :, 2]  # (n + 1, 2): ZMP positions along the horizon, piecewise linear, then held
    w, dt = mpc.omega, mpc.dt
    fine = np.linspace(0.0, 12.0, 600_001)
    for ax in range(2):
        zf = np.interp(fine, dt * np.arange(len(z)), z[:, ax])  # held at z_N after the horizon
        f = w * np.exp(-w * fine) * zf
        integral = float(np.sum((f[1:] + f[:-1]) / 2 * np.diff(fine)))
        assert s[ax, 0] + s[ax, 1] / w == pytest.approx(integral, abs=1e-5)
    # the constraint row itself: the ZMP displacement v_j = dt u_j weighs e^{-w j dt} (1 - e^{-w dt}) / (w dt)
    still = ISMPC(plan=plan, tail="truncated")
    row = still.A[still.rows - 1].toarray().ravel()[: still.n]
    j = np.arange(still.n)
    expected = np.exp(-w * j * dt) * (1.0 - np.exp(-w * dt)) / (w * dt)  # from the integral, not from the code
    np.testing.assert_allclose(row, expected, rtol=1e-12)
    assert row.sum() == pytest.approx((1.0 - np.exp(-w * still.n * dt)) / (w * dt), rel=1e-9)
    # and its right side: the capture point's distance from the ZMP, as an equality
    lo, hi, _, _ = still._bounds(np.array([[0.1, 0.4, 0.1], [0.0, 0.0, 0.0]]), 0.0)
    assert lo[still.rows - 1] == hi[still.rows - 1] == pytest.approx(0.4 / still.omega)


def test_sparse_and_condensed_forms_give_the_same_plan():
    plan = default_plan(n_steps=6)
    s = start_state(plan)
    s[:, 1] = [0.02, 0.01]
    a = ISMPC(plan=plan, form="sparse", eps=1e-7).step(s, 0.0)
    b = ISMPC(plan=plan, form="condensed", eps=1e-7).step(s, 0.0)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.states[:, :, 2], b.states[:, :, 2], atol=2e-4)


def test_an_impossible_footstep_is_detected_and_handled():
    """A plan whose first footsteps are 1 m from a robot standing still cannot be reached."""
    pos = [[1.0, -0.1], [1.0, 0.1], [1.1, -0.1], [1.1, 0.1]]
    plan = FootstepPlan(np.array(pos), np.array([0.0, 0.3, 0.8, 1.3]))
    mpc = ISMPC(plan=plan, horizon=1.0)
    res = mpc.step(np.zeros((2, 3)), 0.0)  # at rest at the origin
    assert not res.ok and "infeasible" in res.status
    assert mpc.stats.failures == 1
    assert np.all(np.isfinite(res.input)) and np.all(res.input == 0.0)  # no plan yet: stand still
    assert mpc.step(np.array([[1.0, 0.0, 1.0], [0.0, 0.0, 0.0]]), 0.0).ok  # from a reachable state it solves


def test_failed_solve_returns_the_shifted_previous_plan():
    plan = default_plan(n_steps=4)
    mpc = ISMPC(plan=plan)
    s = start_state(plan)
    good = mpc.step(s, 0.0)
    assert good.ok
    bad = s.copy()
    bad[0, 1] = 50.0  # no ZMP inside the feet can catch this
    res = mpc.step(bad, 0.01)
    assert not res.ok and res.status != "solved"
    assert res.input == pytest.approx(mpc.previous[:, 1])  # the old plan, one step on
    assert mpc.stats.failures == 1


def test_bad_options_are_refused():
    plan = default_plan(n_steps=2)
    with pytest.raises(ValueError):
        ISMPC(plan=plan, tail="forever")
    with pytest.raises(ValueError):
        ISMPC(plan=plan, form="dense")
    with pytest.raises(ValueError, match="h_com"):
        ISMPC(plan=plan, h_com=0.0)
    assert ISMPC(plan=plan, h_com=0.6).omega == pytest.approx(math.sqrt(9.81 / 0.6))  # the LIP's natural frequency


def test_non_finite_data_never_reaches_the_solver():
    plan = default_plan(n_steps=4)
    mpc = ISMPC(plan=plan, dt=0.01, horizon=1.0)
    state = np.zeros((2, 3))
    state[:, 0] = state[:, 2] = plan.start_zmp
    good = mpc.step(state, 0.0)
    bad = state.copy()
    bad[0, 0] = np.inf  # a state that has run away
    res = mpc.step(bad, 0.01)
    assert not res.ok and res.status == "non-finite problem data"
    assert np.all(np.isfinite(res.input))  # the shifted previous plan, not garbage
    np.testing.assert_allclose(res.input, mpc.previous[:, 1])
    assert mpc.stats.failures == 1
    again = mpc.step(state, 0.0)  # and the solver is unharmed
    assert again.ok and np.allclose(again.input, good.input, atol=1e-6)
