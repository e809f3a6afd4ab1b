import math

import numpy as np
import pytest

from bioloid_gait.gait.footstep_gait import FootstepGait, StepPlan, smoothstep5
from bioloid_gait.kinematics.leg import LegGeometry, foot_pose
from bioloid_gait.kinematics.lut_ik import LegIK

# sole centres 0.084 apart (hips 0.074, each sole 5 mm outward), 4 cm steps every 0.35 s, the left foot first
POS = np.array([[0.0, 0.042], [0.0, -0.042], [0.04, 0.042], [0.08, -0.042], [0.08, 0.042]])
TIMES = np.array([0.0, 0.6, 0.95, 1.3, 1.65])
PLAN = StepPlan(POS, np.zeros(5), TIMES, 0.25, True)


def gait(**kw):
    return FootstepGait(hip_height=0.155, step_height=0.03, hip_width=0.074, sole_height=0.03,
                        sole_offset=(0.01, 0.005), **kw)


def test_smoothstep_is_clipped_and_flat_at_both_ends():
    assert smoothstep5(-1.0) == 0.0 and smoothstep5(2.0) == 1.0 and smoothstep5(0.5) == 0.5
    assert smoothstep5(1e-3) < 1e-8 and 1.0 - smoothstep5(1.0 - 1e-3) < 1e-8


def test_sides_are_read_from_the_first_two_footsteps():
    assert StepPlan.infer_sides(POS, np.zeros(5), TIMES, 0.25).first_left
    assert not StepPlan.infer_sides(POS * [1, -1], np.zeros(5), TIMES, 0.25).first_left


def test_standing_feet_sit_under_the_hips_where_the_soles_are():
    g = gait()
    left, right = g.step(PLAN, 0.1, np.array([0.0, 0.0]))
    # ankle = sole centre less the offset; hip frame at the hips' midpoint +- 0.037 m, 0.155 m up
    assert left.position == pytest.approx((-0.01, 0.0, -0.125), abs=1e-9)
    assert right.position == pytest.approx((-0.01, 0.0, -0.125), abs=1e-9)
    assert left.yaw == right.yaw == 0.0 and left.pitch == 0.0


def test_the_swing_foot_lifts_by_the_step_height_half_way_and_lands_on_the_next_footstep():
    g = gait()
    com = np.array([0.0, -0.03])
    mid = 0.6 + 0.125  # mid single support on f_1 (right): the left foot swings from f_0 to f_2
    left, right = g.step(PLAN, mid, com)
    assert left.position[2] == pytest.approx(-(0.125 - 0.03))
    assert right.position[2] == pytest.approx(-0.125)
    assert left.position[0] == pytest.approx(0.5 * 0.04 - 0.01 - 0.0, abs=1e-9)  # half-way forward
    left, _ = g.step(PLAN, 0.6 + 0.25 + 0.01, com)  # landed, double support
    assert left.position[2] == pytest.approx(-0.125)
    assert left.position[0] == pytest.approx(0.04 - 0.01)


def test_the_hips_follow_the_com_so_the_stance_foot_moves_back_in_the_hip_frame():
    g = gait()
    a, _ = g.step(PLAN, 0.7, np.array([0.0, 0.0]))
    _, b = g.step(PLAN, 0.7, np.array([0.02, 0.0]))
    _, r0 = g.step(PLAN, 0.7, np.array([0.0, 0.0]))
    assert b.position[0] == pytest.approx(r0.position[0] - 0.02)


def test_the_targets_are_inside_the_ik_table_and_the_exact_kinematics_agree():
    g, ik, geo = gait(), LegIK(), LegGeometry()
    for t in np.arange(0.0, 1.7, 0.05):
        for foot in g.step(PLAN, t, np.array([0.5 * 0.04 * max(t - 0.6, 0.0) / 0.35, 0.0])):
            q = ik.solve(foot.position, foot.yaw, foot.pitch)
            assert q is not None, (t, foot)
            pos, _ = foot_pose(q, geo)
            assert np.allclose(pos, foot.position, atol=2e-3)


def test_roll_compensation_tilts_the_stance_leg_outward_in_single_support_only():
    plain, comp = gait(), gait(roll_compensation=0.05)
    com = np.array([0.0, -0.03])
    _, r_plain = plain.step(PLAN, 0.725, com)
    _, r_comp = comp.step(PLAN, 0.725, com)
    assert r_comp.position[1] - r_plain.position[1] == pytest.approx(-0.125 * math.tan(0.05))  # right: outward -y
    assert comp.step(PLAN, 0.3, com)[1].position == pytest.approx(plain.step(PLAN, 0.3, com)[1].position)


def test_the_first_targets_start_from_the_start_pose_and_blend_in():
    from bioloid_gait.gait.sinusoid import FootTarget
    start = FootTarget((0.0, 0.0, -0.141), 0.0, 0.0)
    g = gait(start=(start, start), stance_time=0.5)
    first, _ = g.step(PLAN, 0.0, np.zeros(2))
    assert first.position == pytest.approx(start.position)
    done, _ = g.step(PLAN, 0.5, np.zeros(2))
    assert done.position == pytest.approx((-0.01, 0.0, -0.125), abs=1e-9)
    g.reset()
    assert g.step(PLAN, 0.9, np.zeros(2))[0].position == pytest.approx(start.position)


def test_com_ahead_reads_the_plan_later_by_the_lead():
    from bioloid_gait.gait.footstep_gait import com_ahead
    pred = np.array([[0.0, 0.0], [0.01, 0.0], [0.02, 0.01], [0.03, 0.02]])  # every 0.0125 s
    assert np.allclose(com_ahead(pred, 0.0125, 0.0), [0.01, 0.0])  # no lead: sample 1, the command's instant
    assert np.allclose(com_ahead(pred, 0.0125, 0.00625), [0.015, 0.005])  # half a sample on
    assert np.allclose(com_ahead(pred, 0.0125, 1.0), [0.03, 0.02])  # past the horizon: the last sample
