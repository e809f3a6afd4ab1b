"""Footstep plans and the ZMP constraint they imply (thesis ch. 4.4, Scianca et al. 2016). Pure numpy.

A plan is a list of footstep positions ``f_0 .. f_N`` (x, y in m, frame ``odom``) with one time each:

- ``f_0`` is where the first swing foot starts, at the plan's start time ``t_0``; the robot starts at
  rest in double support with its ZMP midway between ``f_0`` and ``f_1``;
- ``f_i`` (``0 < i < N``) is the support foot of the i-th single support, which starts at ``t_i`` and
  lasts ``t_ss``; while on ``f_i`` the other foot swings from ``f_{i-1}`` to ``f_{i+1}``;
- between two single supports the robot is in double support and the ZMP box moves linearly from
  one foot to the next (the first double support, from the start midpoint, lasts ``t_1 - t_0``);
- ``f_N`` is the last landing; the final double support takes the box to the midpoint of ``f_{N-1}``
  and ``f_N``, reached at ``t_N``, where it stays: the CoM comes to rest over the feet.

The ZMP must stay in a square of side ``foot_size`` around the moving centre (axis-aligned: on a turn the
square is taken in ``odom``, which a foot longer than ``foot_size`` in every direction contains). Each footstep
has a heading (``yaws``, rad) and feet alternate sides; ``first_left`` says whether ``f_0`` is the left foot
(read from the first two footsteps when not given). The same layout is used on ``/footsteps`` and
``/footstep_plan`` (nav_msgs/Path: pose i = ``f_i``, its orientation the heading, its header.stamp = ``t_i``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FootstepPlan", "default_plan"]


@dataclass
class FootstepPlan:
    """Footsteps ``positions`` (N+1, 2) in m and their ``times`` (N+1,) in s; see the module docstring.

    Parameters
    ----------
    positions
        ``f_0 .. f_N``.
    times
        ``t_0 .. t_N``, strictly increasing, with ``t_{i+1} - t_i > t_ss`` for the single supports.
    t_ss
        Single-support duration in s.
    foot_size
        Side of the square ZMP box in m.
    yaws
        Heading of each footstep in rad (``None``: all 0).
    first_left
        ``f_0`` is the left foot (``None``: the side of ``f_0`` seen from ``f_1``, heading included).
    """

    positions: np.ndarray
    times: np.ndarray
    t_ss: float = 0.3
    foot_size: float = 0.1
    yaws: np.ndarray | None = None
    first_left: bool | None = None

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=float).reshape(-1, 2)
        self.times = np.asarray(self.times, dtype=float).ravel()
        n = len(self.positions)
        if n < 3 or len(self.times) != n:
            raise ValueError("a plan needs at least 3 footsteps (start, one support, last landing), one time each")
        self.yaws = np.zeros(n) if self.yaws is None else np.asarray(self.yaws, dtype=float).ravel()
        if len(self.yaws) != n:
            raise ValueError("one heading per footstep")
        if not (np.all(np.isfinite(self.positions)) and np.all(np.isfinite(self.times))
                and np.all(np.isfinite(self.yaws))):
            raise ValueError("footstep positions, headings and times must be finite")
        if self.first_left is None:
            d = self.positions[0] - self.positions[1]
            self.first_left = bool(-np.sin(self.yaws[1]) * d[0] + np.cos(self.yaws[1]) * d[1] > 0.0)
        gaps = np.diff(self.times)
        if np.any(gaps[1:-1] <= self.t_ss) or gaps[0] <= 0 or gaps[-1] <= self.t_ss:
            raise ValueError(f"each single support ({self.t_ss} s) must end before the next footstep's time")
        # knots of the piecewise-linear box centre
        kt, kc = [self.times[0]], [0.5 * (self.positions[0] + self.positions[1])]
        for i in range(1, n - 1):
            kt += [self.times[i], self.times[i] + self.t_ss]
            kc += [self.positions[i], self.positions[i]]
        kt.append(self.times[-1])
        kc.append(0.5 * (self.positions[-2] + self.positions[-1]))
        self._kt, self._kc = np.array(kt), np.array(kc)

    @property
    def start_zmp(self) -> np.ndarray:
        """Where the robot starts, at rest: midway between ``f_0`` and ``f_1``."""
        return self._kc[0].copy()

    @property
    def end_zmp(self) -> np.ndarray:
        """Where the robot stops: midway between the last two footsteps."""
        return self._kc[-1].copy()

    @property
    def end_time(self) -> float:
        """``t_N``: the final double support ends."""
        return float(self.times[-1])

    def centre(self, t: np.ndarray | float) -> np.ndarray:
        """Centre of the ZMP box at times ``t`` (s), shape ``t.shape + (2,)``; held before and after."""
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self._kt, self._kc[:, a]) for a in range(2)], axis=-1)

    def bounds(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper ZMP bounds (m) at times ``t``: the box around :meth:`centre`."""
        c = self.centre(t)
        return c - self.foot_size / 2, c + self.foot_size / 2

    def support(self, t: float) -> str:
        """``"single"`` or ``"double"`` support at time ``t``."""
        for i in range(1, len(self.times) - 1):
            if self.times[i] <= t < self.times[i] + self.t_ss:
                return "single"
        return "double"


def default_plan(*, n_steps: int = 20, stride: float = 0.1, width: float = 0.2, step_time: float = 0.5,
                 t_ss: float = 0.3, t_start: float = 1.0, foot_size: float = 0.1, first: str = "right",
                 start_time: float = 0.0) -> FootstepPlan:
    """The thesis' walk: ``n_steps`` single supports every ``step_time`` s (``t_ss`` of them single).

    Parameters
    ----------
    n_steps
        Number of single supports (steps taken).
    stride
        Forward distance between consecutive footsteps in m (a full gait cycle covers two).
    width
        Lateral distance between the feet in m.
    step_time
        Time from one single support's start to the next in s.
    t_ss
        Single-support duration in s (the rest of ``step_time`` is double support).
    t_start
        Initial double support in s: long enough to move the CoM over the first support foot.
    foot_size
        Side of the square foot in m.
    first
        Which foot supports first (``"right"``: the left foot swings first).
    start_time
        Time of ``f_0`` in s.
    """
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    side = 1.0 if first == "left" else -1.0  # y sign of the first support foot
    pos = [(0.0, -side * width / 2)]  # f_0: the first swing foot, beside the first support
    for i in range(n_steps + 1):
        x = 0.0 if i == 0 else min(i, n_steps) * stride
        if i == n_steps:
            x = pos[-1][0]  # the last landing closes the stance beside the last support foot
        pos.append((x, (side if i % 2 == 0 else -side) * width / 2))
    times = [start_time] + [start_time + t_start + i * step_time for i in range(n_steps)]
    times.append(times[-1] + step_time)
    return FootstepPlan(np.array(pos), np.array(times), t_ss=t_ss, foot_size=foot_size, first_left=first != "left")
