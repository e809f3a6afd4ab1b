"""The walker's observation and action layout, shared by the environment, checkpoints and ``ddpg_agent``.

Kept apart from :mod:`agh_biped_control.walker_env` so the policy node needs no simulator.
"""

from __future__ import annotations

import math

from agh_biped_control.gait_phase import STANCE_LAYOUT, GaitPhase

__all__ = ["ACT_LAYOUT", "CONTACT_FORCE", "CONTACT_LAYOUT", "OBS_LAYOUT", "PHASE_LAYOUT", "extra_features",
           "gait_clock", "obs_layout"]

OBS_LAYOUT = ("torso_pitch", "torso_pitch_rate", "x", "z", "v_x", "l_hip", "l_knee", "r_hip", "r_knee",
              "l_hip_rate", "l_knee_rate", "r_hip_rate", "r_knee_rate")
"""Torso pitch (rad) and rate (rad/s), distance and height change since the start (m), forward
velocity in ``odom`` (m/s), hip/knee angles (rad) then rates (rad/s), left leg first."""

ACT_LAYOUT = ("l_hip_effort", "l_knee_effort", "r_hip_effort", "r_knee_effort")
"""Joint torques in [-1, 1] of the (scaled) motor limit."""

PHASE_LAYOUT = ("gait_phase_sin", "gait_phase_cos")
"""The gait clock appended when a gait period is set: sin and cos of ``2 pi t / gait_period``, ``t`` the time
since the episode (or, on the robot, the policy) started."""


CONTACT_FORCE = 5.0
"""Normal force in N above which a foot counts as on the ground (contact flags, periodic contact reward)."""

CONTACT_LAYOUT = ("l_foot_contact", "r_foot_contact")
"""Foot contact flags appended when asked for: 1 while the foot carries more than 5 N, else 0 (on the
robot: ``/foot_contact/left`` and ``/right``)."""


def obs_layout(gait_period: float = 0.0, contacts: bool = False, stance: bool = False) -> tuple[str, ...]:
    """Return the observation layout.

    :data:`OBS_LAYOUT`, then :data:`CONTACT_LAYOUT` with ``contacts``, then
    :data:`~agh_biped_control.gait_phase.STANCE_LAYOUT` with ``stance``, then :data:`PHASE_LAYOUT` when
    ``gait_period`` > 0 s.
    """
    return (OBS_LAYOUT + (CONTACT_LAYOUT if contacts else ()) + (STANCE_LAYOUT if stance else ())
            + (PHASE_LAYOUT if gait_period > 0.0 else ()))


def gait_clock(t: float, gait_period: float) -> tuple[float, float]:
    """The :data:`PHASE_LAYOUT` entries at time ``t`` s of a clock with period ``gait_period`` s."""
    angle = 2.0 * math.pi * t / gait_period
    return math.sin(angle), math.cos(angle)


def extra_features(feet: tuple[float, float], *, contacts: bool, phase: GaitPhase | None, t: float,
                   gait_period: float) -> tuple[float, ...]:
    """The entries after the thesis' 13, in :func:`obs_layout`'s order, for the environment and the node alike.

    ``feet`` are the left/right contact flags, ``phase`` the stance machine (``None``: no stance entries;
    it is first updated with the swing foot's flag), ``t`` the time in s since the clock started.
    """
    stance = ()
    if phase is not None:
        phase.observe(bool(feet[phase.swing]))
        stance = phase.features()
    return (*(feet if contacts else ()), *stance, *(gait_clock(t, gait_period) if gait_period > 0.0 else ()))
