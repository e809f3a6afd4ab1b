import math

import numpy as np

from agh_biped_control.planning.velocity_steps import StepLimits, clip_command, replan, standing_plan

LIM = StepLimits(step_time=0.35, t_ss=0.25, t_start=0.6, width=0.084, max_length=0.04, max_lateral=0.02,
                 max_turn=0.25, foot_size=0.04)


def stand(t=0.0):
    return standing_plan(np.array([0.0, 0.042]), np.array([0.0, -0.042]), 0.0, t, LIM)


def test_commands_beyond_the_limits_are_clipped_per_step_and_said_so():
    (stride, lateral, turn), clipped = clip_command(1.0, -1.0, 0.1, LIM)
    assert clipped and stride == 0.04 and lateral == -0.02 and math.isclose(turn, 0.035)
    assert clip_command(0.1, 0.0, 0.0, LIM)[1] is False


def test_standing_plan_holds_the_zmp_between_the_feet_forever():
    plan = stand(5.0)
    assert np.allclose(plan.centre(5.0), [0.0, 0.0]) and np.allclose(plan.centre(100.0), [0.0, 0.0])
    assert plan.end_time < 5.0


def test_a_forward_command_walks_alternating_feet_the_width_apart_and_the_stride_on():
    plan = replan(stand(), 1.0, (0.04, 0.0, 0.0), LIM, steps_ahead=6)
    assert plan.first_left  # no lean: the left foot swings first
    assert plan.times[0] == 1.0 and math.isclose(plan.times[1], 1.6)
    assert np.allclose(np.diff(plan.times[1:]), 0.35)
    ys = plan.positions[:, 1]
    assert np.allclose(np.abs(ys), 0.042) and np.all(np.sign(ys[:-1]) != np.sign(ys[1:]))  # sides alternate
    xs = plan.positions[1:-1, 0]
    assert np.allclose(np.diff(xs), 0.04)  # the body point moves a stride per step
    assert math.isclose(plan.positions[-1, 0], plan.positions[-2, 0])  # the last landing closes the stance
    assert np.allclose(plan.end_zmp, [xs[-1], 0.0])


def test_a_zero_command_keeps_the_present_swing_and_brings_the_feet_together():
    walking = replan(stand(), 0.0, (0.04, 0.0, 0.0), LIM, steps_ahead=8)
    t = walking.times[3] + 0.1  # in the single support on f_3: the swing from f_2 to f_4 is committed
    stop = replan(walking, t, (0.0, 0.0, 0.0), LIM, steps_ahead=8)
    assert np.allclose(stop.positions[:3], walking.positions[2:5])  # f_2 .. f_4 kept, older dropped
    assert len(stop.positions) == 4  # one more landing, beside the last support
    assert math.isclose(stop.positions[3, 0], stop.positions[2, 0])
    assert math.isclose(abs(stop.positions[3, 1] - stop.positions[2, 1]), 0.084)
    assert np.allclose(stop.centre(stop.end_time + 1.0), 0.5 * (stop.positions[2] + stop.positions[3]))
    # a plan that has ended stays standing for a zero command
    later = replan(stop, stop.end_time + 1.0, (0.0, 0.0, 0.0), LIM, steps_ahead=8)
    assert np.allclose(later.centre(stop.end_time + 5.0), stop.end_zmp)


def test_a_turn_on_the_spot_turns_each_footstep_and_keeps_the_feet_apart():
    plan = replan(stand(), 0.0, (0.0, 0.0, 0.2), LIM, steps_ahead=8)
    assert np.allclose(np.diff(plan.yaws[1:-1]), 0.2)
    assert np.all(np.linalg.norm(plan.positions, axis=1) < 0.05)  # on the spot: around the start
    for a, b in zip(plan.positions[1:-1], plan.positions[2:], strict=False):
        assert 0.07 < np.linalg.norm(a - b) < 0.09


def test_a_leftward_command_swings_the_left_foot_first():
    plan = replan(stand(), 0.0, (0.0, 0.02, 0.0), LIM, steps_ahead=4)
    assert plan.first_left
    assert replan(stand(), 0.0, (0.0, -0.02, 0.0), LIM, steps_ahead=4).first_left is False


def test_backward_steps_are_clipped_to_their_own_limit():
    from dataclasses import replace
    lim = replace(LIM, max_back=0.0)
    (stride, _, _), clipped = clip_command(-0.05, 0.0, 0.0, lim)
    assert stride == 0.0 and clipped
    assert clip_command(0.2, 0.0, 0.0, lim)[0][0] == 0.04  # forward keeps max_length
    assert clip_command(-0.2, 0.0, 0.0, LIM)[0][0] == -0.04  # by default backward = forward limit
