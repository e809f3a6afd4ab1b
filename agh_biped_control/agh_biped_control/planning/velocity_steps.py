"""Footstep plans from a velocity command (``/cmd_vel``), replanned as it changes. Pure numpy.

Plans use the layout of :mod:`agh_biped_control.planning.footsteps` (``f_0`` the first swing foot's start,
``f_i`` the support of the i-th single support, sides alternating), with a heading per footstep. A footstep is
the centre of a sole; the body point between the feet is the footstep moved ``width / 2`` towards the other
side. Per step the body point moves ``stride`` forward and ``lateral`` to the left in the heading half-way
through the turn, and the heading turns by ``turn`` (a unicycle sampled once per step): ``stride = vx T``,
``lateral = vy T``, ``turn = wz T`` with ``T = step_time``, each clipped to :class:`StepLimits` (what the legs
reach and the IK table covers).

- :func:`standing_plan`: feet where they are, the ZMP box at their midpoint, every time in the past.
- :func:`replan`: keeps what is committed at time ``t`` (the footsteps of the present swing: its start,
  its support, its landing), drops older ones, and appends steps for the command. A zero command appends one
  step that brings the swing foot beside the last support and ends the plan (the CoM comes to rest over the
  feet). Starting from standing, the first swing is the foot on the side the command leans to (left when it
  does not), after ``t_start`` of double support.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agh_biped_control.planning.footsteps import FootstepPlan

__all__ = ["StepLimits", "clip_command", "replan", "standing_plan"]


@dataclass(frozen=True)
class StepLimits:
    """Step timing (s) and the largest step (m, rad) a robot takes.

    ``max_length``: forward motion of the body per step; ``max_back``: backward (``None``: ``max_length``);
    ``max_lateral``: sideways per step; ``max_turn``: heading change per step; ``width``: lateral distance
    between the soles' centres.
    """

    step_time: float = 0.5
    t_ss: float = 0.3
    t_start: float = 1.0
    width: float = 0.2
    max_length: float = 0.1
    max_lateral: float = 0.05
    max_turn: float = 0.3
    foot_size: float = 0.1
    max_back: float | None = None


def clip_command(vx: float, vy: float, wz: float, lim: StepLimits) -> tuple[tuple[float, float, float], bool]:
    """Per-step ``(stride, lateral, turn)`` for the command (m/s, m/s, rad/s), and whether any was clipped."""
    want = (vx * lim.step_time, vy * lim.step_time, wz * lim.step_time)
    back = lim.max_length if lim.max_back is None else lim.max_back
    lows, highs = (-back, -lim.max_lateral, -lim.max_turn), (lim.max_length, lim.max_lateral, lim.max_turn)
    got = tuple(min(max(v, lo), hi) for v, lo, hi in zip(want, lows, highs, strict=True))
    return got, any(abs(a - b) > 1e-12 for a, b in zip(want, got, strict=True))


def _rot(a: float, v: tuple[float, float]) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def standing_plan(left: np.ndarray, right: np.ndarray, yaw: float, t: float, lim: StepLimits,
                  first_left: bool = True) -> FootstepPlan:
    """Both feet down at ``left`` and ``right`` (sole centres, m), heading ``yaw``: a plan that ended before ``t``."""
    a, b = (left, right) if first_left else (right, left)
    dt = lim.step_time
    return FootstepPlan(np.array([a, b, a], float), np.array([t - 3 * dt, t - 2 * dt, t - dt]), t_ss=lim.t_ss,
                        foot_size=lim.foot_size, yaws=np.full(3, yaw))


def _side(plan: FootstepPlan, i: int) -> float:
    """+1 when footstep ``i`` is a left foot, -1 for a right foot."""
    return 1.0 if plan.first_left == (i % 2 == 0) else -1.0


def replan(plan: FootstepPlan, t: float, step: tuple[float, float, float], lim: StepLimits,
           steps_ahead: int) -> FootstepPlan:
    """A new plan at time ``t``: what ``plan`` has committed, then ``steps_ahead`` steps of ``step``.

    ``step`` is ``(stride, lateral, turn)`` per step (see :func:`clip_command`); all zeros stops. A plan that
    has ended (standing) starts walking from its last two footsteps, or stays standing for a zero step.
    """
    moving = any(abs(v) > 1e-9 for v in step)
    times, pos, yaws = plan.times, plan.positions, plan.yaws
    n = len(times)
    k = int(np.searchsorted(times, t, side="right")) - 1  # the last footstep whose time has come
    if k >= n - 1 or (k == 0 and not moving and t - times[0] < 1e-9):
        # standing (or not yet started): both feet are down on the last two (or first two) footsteps
        i, j = (n - 2, n - 1) if k >= n - 1 else (0, 1)
        feet = {_side(plan, i): (pos[i], yaws[i]), _side(plan, j): (pos[j], yaws[j])}
        if not moving:
            return standing_plan(feet[1.0][0], feet[-1.0][0], float(feet[1.0][1]), t, lim)
        first_left = step[1] > 0 or (step[1] == 0 and step[2] >= 0)  # the foot on the side the command leans to
        swing, support = (1.0, -1.0) if first_left else (-1.0, 1.0)
        kp = [feet[swing][0], feet[support][0]]
        ky = [float(feet[swing][1]), float(feet[support][1])]
        kt = [t, t + lim.t_start]
    else:
        first = max(k - 1, 0)
        last = min(k + 1, n - 1) if k >= 1 else 1  # before the first single support only f_0, f_1 are fixed
        if k >= 1 and last == n - 1:  # the plan's last landing is under way: keep it
            return plan
        kp = [pos[i] for i in range(first, last + 1)]
        ky = [float(yaws[i]) for i in range(first, last + 1)]
        kt = [float(times[i]) for i in range(first, last + 1)]
        first_left = _side(plan, first) > 0
    side = (1.0 if first_left else -1.0) * (1.0 if len(kp) % 2 == 1 else -1.0)  # side of the last kept footstep
    body = kp[-1] - _rot(ky[-1], (0.0, side * lim.width / 2))
    yaw = ky[-1]
    stride, lateral, turn = step
    for _ in range(steps_ahead if moving else 0):
        body = body + _rot(yaw + turn / 2, (stride, lateral))
        yaw += turn
        side = -side
        kp.append(body + _rot(yaw, (0.0, side * lim.width / 2)))
        ky.append(yaw)
        kt.append(kt[-1] + (lim.step_time if len(kt) > 1 else lim.t_start))
    # close: the next foot lands beside the last support, and the CoM comes to rest between them
    side = -side
    kp.append(body + _rot(yaw, (0.0, side * lim.width / 2)))
    ky.append(yaw)
    kt.append(kt[-1] + lim.step_time)
    return FootstepPlan(np.array(kp), np.array(kt), t_ss=lim.t_ss, foot_size=lim.foot_size, yaws=np.array(ky),
                        first_left=first_left)
