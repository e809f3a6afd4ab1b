"""The Bioloid's messages: ``/foot_targets``, as ``gait_generator`` and ``ismpc_walker`` publish them.

Pose 0 is the left ankle in the left hip frame, pose 1 the right ankle in the right hip frame (m); the
orientation is ``Rz(hip yaw) Ry(foot pitch)``; ``header.frame_id`` is ``hips``. ``leg_ik`` reads them.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseArray

from bioloid_gait.gait.sinusoid import FootTarget
from bioloid_gait.kinematics.leg import quaternion_from_yaw_pitch

__all__ = ["foot_targets_message"]


def foot_targets_message(feet: tuple[FootTarget, FootTarget], stamp: Time) -> PoseArray:
    """The ``/foot_targets`` message of (left, right), stamped ``stamp``."""
    msg = PoseArray()
    msg.header.stamp, msg.header.frame_id = stamp, "hips"
    for foot in feet:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = foot.position
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = \
            quaternion_from_yaw_pitch(foot.yaw, foot.pitch)
        msg.poses.append(pose)
    return msg
