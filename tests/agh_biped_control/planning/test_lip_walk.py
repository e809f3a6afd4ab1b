"""Closed-loop LIP walks (thesis ch. 4.4): what a walk records, pushes, and when it counts as bounded."""

import numpy as np
import pytest

from agh_biped_control.planning.footsteps import default_plan
from agh_biped_control.planning.ismpc import ISMPC
from agh_biped_control.planning.lip_walk import Walk, walk


def test_a_walk_records_every_sampling_time_until_it_settles():
    plan = default_plan(n_steps=4)
    w = walk(ISMPC(plan=plan, horizon=1.5), settle=1.0)
    dt = 0.01
    assert w.t.size == round((plan.end_time + 1.0 - plan.times[0]) / dt)
    np.testing.assert_allclose(np.diff(w.t), dt, atol=1e-9)
    assert w.com.shape == w.zmp.shape == w.com_velocity.shape == (w.t.size, 2)
    assert w.ok and len(w.solve_ms) == w.t.size  # one solve per sampling time


def test_a_push_is_a_com_velocity_jump_at_its_time():
    plan = default_plan(n_steps=6)
    calm = walk(ISMPC(plan=plan, horizon=1.5))
    pushed = walk(ISMPC(plan=plan, horizon=1.5), pushes={1.0: np.array([0.0, 0.05])})
    k = int(np.searchsorted(calm.t, 1.0 + 1e-9))  # the sample at 1.0 s + dt: the first after the push
    np.testing.assert_allclose(pushed.com[:k], calm.com[:k], atol=1e-12)  # nothing before it
    assert pushed.com_velocity[k, 1] - calm.com_velocity[k, 1] == pytest.approx(0.05, abs=0.002)
    assert pushed.ok  # 5 cm/s sideways: IS-MPC recovers
    assert not walk(ISMPC(plan=plan, horizon=1.5), pushes={1.0: np.array([0.0, 0.15])}).ok  # 15: it does not


def test_the_bounded_criteria():
    base = dict(t=np.zeros(1), com=np.zeros((1, 2)), com_velocity=np.zeros((1, 2)), zmp=np.zeros((1, 2)))
    assert Walk(**base, failures=0, zmp_violation_m=0.0, final_offset_m=0.0, final_speed_m_s=0.0).ok
    assert not Walk(**base, failures=1, zmp_violation_m=0.0, final_offset_m=0.0, final_speed_m_s=0.0).ok
    assert not Walk(**base, failures=0, zmp_violation_m=0.002, final_offset_m=0.0, final_speed_m_s=0.0).ok
    assert not Walk(**base, failures=0, zmp_violation_m=0.0, final_offset_m=0.06, final_speed_m_s=0.0).ok
    assert not Walk(**base, failures=0, zmp_violation_m=0.0, final_offset_m=0.0, final_speed_m_s=0.05).ok


def test_a_walk_that_diverges_stops_early():
    plan = default_plan(n_steps=6)
    w = walk(ISMPC(plan=plan, horizon=1.5), pushes={0.5: np.array([5.0, 0.0])}, max_com_error=0.3)
    assert not w.ok
    assert w.t.size < round((plan.end_time + 2.0 - plan.times[0]) / 0.01)
