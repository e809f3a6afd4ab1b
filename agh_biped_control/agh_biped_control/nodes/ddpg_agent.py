"""Node ``ddpg_agent``: a trained walking policy (DDPG or TD3 actor) driving the AGH biped.

Loads ``actor`` (default: the committed ``config/walker_actor.npz``) and refuses to run, with a clear
error, if its observation or action layout differs from :data:`~agh_biped_control.walker_layout.OBS_LAYOUT`
(plus ``CONTACT_LAYOUT``, ``STANCE_LAYOUT`` and ``PHASE_LAYOUT`` for an actor trained with foot contacts,
the stance state of :class:`~agh_biped_control.gait_phase.GaitPhase` (run here on the contacts) or a gait clock) /
``ACT_LAYOUT``. Builds the observation from ``/joint_states`` and ``/odom``, and for contacts
``/foot_contact/left`` and ``/right`` (a foot is down while its normal force exceeds 5 N): torso pitch
from the orientation, its rate from the twist or, with ``use_imu``, from ``/imu``; ``x`` and ``z``
relative to the first odometry received, forward velocity in ``odom``; the gait clock, if any, runs on
the node clock from the first complete observation, as it ran from the start of a training episode.
It publishes effort ``/joint_commands`` every ``sample_time`` (default: the one the actor was trained
at) on the node clock, from the first complete observation on (until then it sends nothing, so the
simulator keeps holding the start pose). Zero torque once an input
goes missing or older than ``stale_timeout``. Diagnostics at 1 Hz.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from agh_biped_control.gait_phase import STANCE_LAYOUT, GaitPhase
from agh_biped_control.rl.agent import load_actor
from agh_biped_control.walker_layout import ACT_LAYOUT, CONTACT_FORCE, CONTACT_LAYOUT, extra_features, obs_layout
from biped_msgs_py import diagnostics, topics
from biped_msgs_py.convert import JointMessageError, JointVector, from_joint_state, to_joint_trajectory
from biped_msgs_py.params import Param, declare_parameters
from biped_msgs_py.resources import resolve_path
from biped_msgs_py.robots import AGH
from biped_msgs_py.spin import spin_node


def pitch_of(q) -> float:
    """Pitch (rad, about y) of a quaternion message."""
    return math.asin(max(-1.0, min(1.0, 2.0 * (q.w * q.y - q.z * q.x))))


class DdpgAgent(Node):
    """Wires a trained actor to ROS."""

    def __init__(self, **kwargs) -> None:
        super().__init__("ddpg_agent", **kwargs)
        p = declare_parameters(self, [
            Param("actor", "package://agh_biped_control/config/walker_actor.npz", "Trained actor (.npz)",
                  read_only=True),
            Param("sample_time", 0.0, "Control period in s (0: the actor's own)", 0.0, 1.0, read_only=True),
            Param("stale_timeout", 0.1, "Inputs older than this give zero torque, s", 0.005, 10.0),
            Param("use_imu", False, "Take the pitch rate from /imu instead of /odom", read_only=True),
        ])
        self.p = p
        self.net, meta = load_actor(resolve_path(p["actor"]))
        self.gait_period = float(meta.get("gait_period", 0.0))
        trained = tuple(meta.get("obs_layout", ()))
        self.contact_features, stance = CONTACT_LAYOUT[0] in trained, STANCE_LAYOUT[0] in trained
        self.use_contacts = self.contact_features or stance
        self.phase = GaitPhase(step_time=float(meta.get("stance_step_time", 0.38))) if stance else None
        layout = obs_layout(self.gait_period, self.contact_features, stance)
        if trained != layout or tuple(meta.get("act_layout", ())) != ACT_LAYOUT:
            raise SystemExit(f"ddpg_agent: {p['actor']} was trained with observation {meta.get('obs_layout')} and "
                             f"action {meta.get('act_layout')}; this node builds {list(layout)} -> "
                             f"{list(ACT_LAYOUT)}. Refusing to run.")
        self.limit = np.asarray(meta["torque_limit"], dtype=float)
        self.ts = p["sample_time"] or float(meta["sample_time"])
        self.joints: JointVector | None = None
        self.odom: Odometry | None = None
        self.imu_rate: float | None = None
        self.stamp = {"joints": -math.inf, "odom": -math.inf, "imu": -math.inf, "left": -math.inf,
                      "right": -math.inf}
        self.contact = {"left": 0.0, "right": 0.0}
        self.origin: tuple[float, float] | None = None
        self.clock_start: float | None = None  # node time of the first policy cycle (gait clock zero)
        self.stale = self.refused = self.cycles = 0
        self.pub = self.create_publisher(JointTrajectory, topics.JOINT_COMMANDS, topics.STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.STATE_QOS)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joints, topics.STATE_QOS)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, topics.STATE_QOS)
        if p["use_imu"]:
            self.create_subscription(Imu, topics.IMU, self._on_imu, topics.STATE_QOS)
        if self.use_contacts:
            for side, topic in (("left", topics.FOOT_CONTACT_LEFT), ("right", topics.FOOT_CONTACT_RIGHT)):
                self.create_subscription(WrenchStamped, topic, lambda m, side=side: self._on_contact(side, m),
                                         topics.STATE_QOS)
        self.create_timer(self.ts, self._tick)
        self.create_timer(1.0, self._diagnostics)
        clock = f", gait clock {self.gait_period:g} s" if self.gait_period else ""
        self.get_logger().info(f"{meta.get('algo', '?')} actor {p['actor']}, {1.0 / self.ts:.0f} Hz{clock}")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_joints(self, msg: JointState) -> None:
        try:
            self.joints = from_joint_state(msg, AGH)
        except JointMessageError as exc:
            self.refused += 1
            self.get_logger().error(f"refused /joint_states: {exc}", throttle_duration_sec=1.0)
            return
        self.stamp["joints"] = self._now()

    def _on_odom(self, msg: Odometry) -> None:
        self.odom = msg
        if self.origin is None:
            self.origin = (msg.pose.pose.position.x, msg.pose.pose.position.z)
        self.stamp["odom"] = self._now()

    def _on_contact(self, side: str, msg: WrenchStamped) -> None:
        self.contact[side] = float(msg.wrench.force.z > CONTACT_FORCE)
        self.stamp[side] = self._now()

    def _on_imu(self, msg: Imu) -> None:
        self.imu_rate = msg.angular_velocity.y
        self.stamp["imu"] = self._now()

    def observation(self) -> np.ndarray | None:
        """The policy's input, or None while an input is missing or stale."""
        needed = ["joints", "odom"] + (["imu"] if self.p["use_imu"] else []) + \
            (["left", "right"] if self.use_contacts else [])
        now = self._now()
        if any(now - self.stamp[k] > self.p["stale_timeout"] for k in needed) or self.joints is None:
            return None
        o = self.odom
        pitch = pitch_of(o.pose.pose.orientation)
        rate = self.imu_rate if self.p["use_imu"] else o.twist.twist.angular.y
        v = o.twist.twist.linear  # in base_link: rotate into odom
        vx = math.cos(pitch) * v.x + math.sin(pitch) * v.z
        q = self.joints.ordered("position", AGH.joint_names)
        qd = self.joints.ordered("velocity", AGH.joint_names, fill=0.0) if self.joints.velocity is not None \
            else np.zeros(4)
        x, z = o.pose.pose.position.x - self.origin[0], o.pose.pose.position.z - self.origin[1]
        if self.clock_start is None:
            self.clock_start = now
        extra = extra_features((self.contact["left"], self.contact["right"]), contacts=self.contact_features,
                               phase=self.phase, t=now - self.clock_start, gait_period=self.gait_period)
        obs = np.array([pitch, rate, x, z, vx, *q, *qd, *extra], dtype=np.float32)
        return obs if np.all(np.isfinite(obs)) else None

    def _tick(self) -> None:
        obs = self.observation()
        if obs is None and not self.cycles:
            return  # nothing sent before the first observation: the robot stays held in its start pose
        if obs is None:
            self.stale += 1
            effort = np.zeros(4)
        else:
            effort = np.clip(self.net(obs[None, :])[0], -1.0, 1.0) * self.limit
            self.cycles += 1
        self.pub.publish(to_joint_trajectory(JointVector(AGH.joint_names, effort=effort)))
        if self.phase is not None:
            self.phase.advance(self.ts)

    def _diagnostics(self) -> None:
        level = diagnostics.OK if self.cycles and not self.refused else diagnostics.WARN
        values = {"policy_cycles": self.cycles, "stale_cycles": self.stale, "refused_inputs": self.refused,
                  "sample_time_s": self.ts}
        self.pub_diag.publish(diagnostics.diagnostic_array(
            self.get_clock().now().to_msg(),
            diagnostics.status("ddpg_agent", level, "ok" if level == diagnostics.OK else "inputs missing or stale",
                               values)))


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    spin_node(DdpgAgent, args)


if __name__ == "__main__":
    main()
