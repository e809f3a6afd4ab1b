"""The walker's observation and action layout, shared by the environment, checkpoints and ``ddpg_agent``.

Kept apart from :mod:`agh_biped_control.walker_env` so the policy node needs no simulator.
"""

from __future__ import annotations

from agh_biped_control.gait_phase import STANCE_LAYOUT

__all__ = ["ACT_LAYOUT", "CONTACT_FORCE", "CONTACT_LAYOUT", "OBS_LAYOUT", "PHASE_LAYOUT", "obs_layout"]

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
