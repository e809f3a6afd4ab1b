"""Wieber's standard gait MPC (2006): the LIP on the CoM jerk, and why IS-MPC needs a shorter horizon."""

import numpy as np
import pytest

from agh_biped_control.planning.footsteps import default_plan
from agh_biped_control.planning.ismpc import ISMPC
from agh_biped_control.planning.lip import omega_of
from agh_biped_control.planning.lip_walk import walk
from agh_biped_control.planning.standard_mpc import StandardMPC


def test_the_zmp_is_the_com_less_its_acceleration_over_omega_squared():
    mpc = StandardMPC(plan=default_plan(n_steps=4), h_com=0.6)
    state = np.array([[0.10, 0.3, 2.0], [-0.05, 0.0, -1.0]])
    w2 = omega_of(0.6) ** 2  # g / h
    assert w2 == pytest.approx(9.81 / 0.6, rel=1e-3)
    np.testing.assert_allclose(mpc.zmp(state), [0.10 - 2.0 / w2, -0.05 + 1.0 / w2])


def test_a_constant_jerk_integrates_exactly():
    mpc = StandardMPC(plan=default_plan(n_steps=4), dt=0.01)
    state = np.array([[0.0, 0.2, 0.0], [0.0, 0.0, 0.0]])
    jerk = np.array([3.0, -1.0])
    for _ in range(50):
        state = mpc.advance(state, jerk)
    t = 0.5
    np.testing.assert_allclose(state[:, 2], jerk * t, atol=1e-12)  # xdd = j t
    np.testing.assert_allclose(state[:, 1], [0.2, 0.0] + jerk * t ** 2 / 2, atol=1e-12)
    np.testing.assert_allclose(state[:, 0], [0.2 * t, 0.0] + jerk * t ** 3 / 6, atol=1e-12)


def test_a_first_solution_keeps_the_zmp_inside_the_foot():
    plan = default_plan(n_steps=4)
    mpc = StandardMPC(plan=plan, horizon=2.0)
    state = np.zeros((2, 3))
    state[:, 0] = plan.start_zmp
    res = mpc.step(state, float(plan.times[0]))
    assert res.ok and res.input.shape == (2,) and np.all(np.isfinite(res.input))
    nxt = mpc.advance(state, res.input)
    lo, hi = plan.bounds(float(plan.times[0]) + mpc.dt)
    assert np.all(mpc.zmp(nxt) >= lo - 1e-3) and np.all(mpc.zmp(nxt) <= hi + 1e-3)


def test_standard_mpc_needs_a_longer_horizon_than_ismpc():
    plan = default_plan(n_steps=8)
    assert walk(ISMPC(plan=plan, horizon=2.0)).ok
    assert not walk(StandardMPC(plan=plan, horizon=2.0, jerk_weight=1e-6)).ok
    assert walk(StandardMPC(plan=plan, horizon=4.0, jerk_weight=1e-6)).ok
