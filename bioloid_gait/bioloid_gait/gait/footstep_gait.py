"""Foot targets from a CoM trajectory and a footstep plan: ZMP walking on the Bioloid (pure, no rclpy).

A planner (IS-MPC, :mod:`agh_biped_control.planning.ismpc`) moves the CoM against a footstep plan in the
layout of :mod:`agh_biped_control.planning.footsteps`: ``f_0`` is where the first swing foot starts, ``f_i``
(``0 < i < N``) supports the i-th single support (from ``t_i`` for ``t_ss``) while the other foot swings from
``f_{i-1}`` to ``f_{i+1}``, and feet alternate sides. Footsteps are the centres of the soles (where the ZMP
box is), with a heading each. :class:`FootstepGait` turns that into the layout ``gait_generator`` publishes
(ankle positions in the hip frames, hip yaw, foot pitch), which ``leg_ik``'s lookup table turns into servo
angles:

- the body (``base_link``) is upright at ``hip_height``, its heading the mean of the two feet's headings, its
  hips' midpoint where the CoM reference puts it: ``com - R(yaw) com_offset`` (``com_offset``: the CoM in
  ``base_link`` relative to the hips' midpoint, from the URDF masses at the walking posture);
- a stance foot is where the plan put it; a swing foot lifts by ``step_height`` (``sin^2``: no vertical speed
  at lift-off and touch-down) and travels on a minimum-jerk curve from its last footstep to the next while it
  is lifted (in the middle ``1 - 2 lift_margin`` of the single support);
- the ankle is ``sole_offset`` behind/inside the sole's centre (the foot is longer forward, and wider outward).

Frames: the plan and the CoM in ``odom``; the targets in each hip frame (x forward, y left, z up, aligned with
``base_link``). Units m, rad, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bioloid_gait.gait.sinusoid import FootTarget

__all__ = ["FootstepGait", "StepPlan", "com_ahead", "smoothstep5"]


def smoothstep5(s: float) -> float:
    """Minimum-jerk blend of ``s`` in [0, 1] (clipped): zero speed and acceleration at both ends."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def com_ahead(predicted: np.ndarray, dt: float, lead: float) -> np.ndarray:
    """The CoM a plan predicts ``lead`` s after its second sample (linear between samples; the last one held).

    ``predicted`` (n, 2): the CoM (x, y) at ``t + j dt``; sample 1 is the instant the command is for. A lead
    makes the hips go where the plan will be a little later: the servos follow their goals with a lag, and a
    body placed on the plan's present CoM trails it.
    """
    predicted = np.asarray(predicted, dtype=float).reshape(-1, 2)
    k = min(1.0 + max(lead, 0.0) / dt, len(predicted) - 1.0)
    i = min(int(k), len(predicted) - 2)
    u = k - i
    return (1.0 - u) * predicted[i] + u * predicted[i + 1]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class StepPlan:
    """A footstep plan with headings: ``positions`` (N+1, 2) m, ``yaws`` (N+1,) rad, ``times`` (N+1,) s.

    ``first_left`` says whether ``f_0`` (the first swing foot) is the left foot; sides alternate.
    """

    positions: np.ndarray
    yaws: np.ndarray
    times: np.ndarray
    t_ss: float
    first_left: bool

    def side_of(self, i: int) -> int:
        """0 for the left foot, 1 for the right foot of footstep ``i``."""
        return (0 if self.first_left else 1) ^ (i % 2)

    @classmethod
    def infer_sides(cls, positions: np.ndarray, yaws: np.ndarray, times: np.ndarray, t_ss: float) -> StepPlan:
        """Build a plan whose first swing foot's side is read from the first two footsteps' lateral offset."""
        positions, yaws = np.asarray(positions, float).reshape(-1, 2), np.asarray(yaws, float).ravel()
        d = positions[0] - positions[1]
        lateral = -math.sin(yaws[1]) * d[0] + math.cos(yaws[1]) * d[1]  # f_0 in f_1's heading frame
        return cls(positions, yaws, np.asarray(times, float).ravel(), t_ss, lateral > 0.0)


class FootstepGait:
    """Turns the CoM at an instant and a :class:`StepPlan` into both feet's targets.

    Parameters
    ----------
    hip_height
        Height of the hip frames above the ground, m.
    step_height
        Lift of a swing foot, m.
    hip_width
        Lateral distance between the hip frames, m.
    sole_height
        Ankle axes above the sole, m.
    sole_offset
        Sole centre relative to the ankle in the foot frame: (forward, outward), m.
    com_offset
        The CoM in ``base_link`` relative to the hips' midpoint, (x, y), m.
    lift_margin
        Fraction of the single support at each end during which the swing foot moves only vertically.
    pitch
        Foot pitch in the leg plane, rad (0: the body upright, feet flat).
    roll_compensation
        Hip roll added to the stance leg in single support, rad, outward (lifts the body's swing side): the
        stance hip roll servo sags under the whole robot's weight, and that sag would lower the swing foot.
    stance_time
        After :meth:`reset`, time over which the feet move from ``start`` to the plan's, s.
    start
        (left, right) targets the feet start from (the robot's start pose), or ``None`` to start on the plan.
    """

    def __init__(self, *, hip_height: float = 0.155, step_height: float = 0.02, hip_width: float = 0.074,
                 sole_height: float = 0.030, sole_offset: tuple[float, float] = (0.01, 0.005),
                 com_offset: tuple[float, float] = (0.0, 0.0), lift_margin: float = 0.1,
                 pitch: float = 0.0, roll_compensation: float = 0.0, stance_time: float = 0.5,
                 start: tuple[FootTarget, FootTarget] | None = None) -> None:
        if not 0.0 <= lift_margin < 0.5:
            raise ValueError("lift_margin must be in [0, 0.5)")
        self.hip_height, self.step_height, self.hip_width = hip_height, step_height, hip_width
        self.sole_height, self.sole_offset = sole_height, tuple(sole_offset)
        self.com_offset, self.lift_margin, self.pitch = np.asarray(com_offset, float), lift_margin, pitch
        self.stance_time, self.start, self.roll_compensation = stance_time, start, roll_compensation
        self.reset()

    def reset(self) -> None:
        """Start again: the first :meth:`step` begins the move from ``start`` to the plan's feet."""
        self.last_body: tuple[float, float, float] | None = None
        self.t0: float | None = None

    def stance_blend(self, t: float) -> float:
        """How far (0..1) the move from the start pose to the plan's feet is at ``t``."""
        if self.start is None or self.t0 is None or self.stance_time <= 0.0:
            return 1.0
        return min(max((t - self.t0) / self.stance_time, 0.0), 1.0)

    def feet_world(self, plan: StepPlan, t: float) -> list[tuple[np.ndarray, float, float]]:
        """Sole centre (x, y), heading and lift of [left, right] at ``t`` in ``odom``."""
        times, n = plan.times, len(plan.times)
        out: list = [None, None]
        k = int(np.searchsorted(times, t, side="right")) - 1  # last footstep whose time has come
        if k < 1:  # before the first single support: standing on f_0 and f_1
            for i in (0, 1):
                out[plan.side_of(i)] = (plan.positions[i].copy(), float(plan.yaws[i]), 0.0)
            return out
        if k >= n - 1:  # after the last landing: on f_{N-1} and f_N
            for i in (n - 2, n - 1):
                out[plan.side_of(i)] = (plan.positions[i].copy(), float(plan.yaws[i]), 0.0)
            return out
        # single or double support of step k: f_k supports; the other foot goes f_{k-1} -> f_{k+1}
        out[plan.side_of(k)] = (plan.positions[k].copy(), float(plan.yaws[k]), 0.0)
        s = (t - times[k]) / plan.t_ss
        if s >= 1.0:  # double support after the swing: landed on f_{k+1}
            out[plan.side_of(k + 1)] = (plan.positions[k + 1].copy(), float(plan.yaws[k + 1]), 0.0)
            return out
        m = self.lift_margin
        b = smoothstep5((s - m) / (1.0 - 2.0 * m))
        a, c = plan.positions[k - 1], plan.positions[k + 1]
        yaw = plan.yaws[k - 1] + b * _wrap(plan.yaws[k + 1] - plan.yaws[k - 1])
        out[plan.side_of(k + 1)] = ((1.0 - b) * a + b * c, float(yaw), self.step_height * math.sin(math.pi * s) ** 2)
        return out

    def body(self, plan: StepPlan, t: float, com: np.ndarray) -> tuple[float, float, float]:
        """Hips' midpoint (x, y) and heading of ``base_link`` at ``t`` for the CoM at ``com`` (x, y)."""
        feet = self.feet_world(plan, t)
        yaw = feet[0][1] + 0.5 * _wrap(feet[1][1] - feet[0][1])
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy = self.com_offset
        return float(com[0] - (c * ox - s * oy)), float(com[1] - (s * ox + c * oy)), yaw

    def step(self, plan: StepPlan, t: float, com: np.ndarray) -> tuple[FootTarget, FootTarget]:
        """Targets of (left, right) at ``t`` (s) with the CoM reference at ``com`` (x, y in ``odom``, m)."""
        feet = self.feet_world(plan, t)
        bx, by, yaw = self.body(plan, t, com)
        self.last_body = (bx, by, yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        targets = []
        for side, (sole, foot_yaw, lift) in enumerate(feet):
            out = 1.0 if side == 0 else -1.0  # outward is +y for the left foot
            fc, fs = math.cos(foot_yaw), math.sin(foot_yaw)
            fx, fy = self.sole_offset[0], out * self.sole_offset[1]
            ax, ay = sole[0] - (fc * fx - fs * fy), sole[1] - (fs * fx + fc * fy)  # the ankle in odom
            hx, hy = bx - s * out * self.hip_width / 2, by + c * out * self.hip_width / 2  # this hip in odom
            dx, dy = ax - hx, ay - hy
            depth = self.hip_height - self.sole_height - lift
            pos = [c * dx + s * dy, -s * dx + c * dy, -depth]
            other_lift = feet[1 - side][2]
            if other_lift > 0.0 and self.step_height > 0.0:  # the stance leg of a single support
                roll = self.roll_compensation * other_lift / self.step_height
                pos[1] += out * depth * math.tan(roll)
            targets.append(FootTarget(tuple(pos), _wrap(foot_yaw - yaw), self.pitch))
        if self.t0 is None:
            self.t0 = t
        b = smoothstep5(self.stance_blend(t))
        if b < 1.0:
            targets = [FootTarget(tuple((1 - b) * u + b * v for u, v in zip(a.position, g.position, strict=True)),
                                  (1 - b) * a.yaw + b * g.yaw, (1 - b) * a.pitch + b * g.pitch)
                       for a, g in zip(self.start, targets, strict=True)]
        return targets[0], targets[1]
