"""Node ``sim_bridge``: the simulated robot behind the same topics as the hardware drivers.

``ros2 run biped_sim_bridge sim_bridge --ros-args -p robot:=bioloid|agh``. Publishes ``/clock`` every
physics step, ``/joint_states``, ``/odom``, ``/imu``, ``/foot_contact/{left,right}`` at ``publish_rate``
(sim time), ``/fallen`` and ``/robot_description`` (latched) and ``/diagnostics`` (1 Hz wall time);
takes ``/joint_commands``; service ``~/reset``. A state due at a step goes out before that step's clock,
so a node woken by the clock finds the state of that instant.

Lock-step (``lockstep_period`` > 0 s, off by default): once the first command has released the start
pose, the bridge stops at every multiple of the period, after publishing the state and the clock of
that instant, until a command arrives (or ``lockstep_timeout`` wall seconds pass, counted in the
diagnostics), so a controller running at that period acts on every state with no latency, as in
:class:`~agh_biped_control.walker_env.WalkerEnv`, however slow the machine.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from biped_msgs_py import diagnostics, topics
from biped_msgs_py.convert import JointMessageError, JointVector, from_joint_trajectory, to_joint_state
from biped_msgs_py.params import Param, declare_parameters
from biped_msgs_py.robots import ROBOTS
from biped_msgs_py.spin import spin_node
from biped_msgs_py.stamps import to_time
from biped_sim_bridge.world import DEFAULT_PHYSICS_RATE, DEFAULT_PUBLISH_RATE, BipedWorld, WorldState

TICK_S = 0.002      # wall-clock period of the stepping timer
MAX_BATCH_S = 0.02  # most wall time spent stepping in one tick, so commands are never starved


class SimBridge(Node):
    """Wraps :class:`~biped_sim_bridge.world.BipedWorld` in ROS topics, paced against wall time."""

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_bridge", **kwargs)
        robot = declare_parameters(self, [Param(
            "robot", "bioloid", "Robot to simulate", read_only=True, choices=sorted(ROBOTS))])["robot"]
        p = declare_parameters(self, [
            Param("physics_rate", float(DEFAULT_PHYSICS_RATE[robot]),
                  "Physics steps per second in Hz (bioloid 240, agh 1000 are stable)", 100.0, 5000.0,
                  read_only=True),
            Param("publish_rate", float(DEFAULT_PUBLISH_RATE[robot]),
                  "Rate of joint states, odometry, IMU, contacts in Hz (sim time), rounded to a divisor "
                  "of physics_rate",
                  1.0, 1000.0, read_only=True),
            Param("real_time_factor", 1.0,
                  "Sim seconds per wall second: 1.0 wall clock, larger faster, 0 as fast as possible",
                  0.0, 1000.0),
            Param("seed", 0, "Seed of the perturbations (initial pose, friction, actuator noise)",
                  0, 2**31 - 1, read_only=True),
            Param("ground_friction", 1.0, "Foot-ground Coulomb friction coefficient", 0.05, 3.0,
                  read_only=True),
            Param("fixed_base", False, "Hang the robot in the air by its base (identification rig)",
                  read_only=True),
            Param("lockstep_period", 0.0, "Wait for a command at every multiple of this sim time, s (0: never)",
                  0.0, 1.0, read_only=True),
            Param("lockstep_timeout", 1.0, "Longest wait for a lock-step command, wall s", 0.001, 60.0),
        ])
        self.world = BipedWorld(robot=robot, physics_rate=p["physics_rate"], seed=p["seed"],
                                ground_friction=p["ground_friction"], fixed_base=p["fixed_base"])
        self.spec = self.world.spec
        self.rtf = p["real_time_factor"]
        self.publish_every = max(1, round(self.world.physics_rate / p["publish_rate"]))
        self.lock_every = round(p["lockstep_period"] * self.world.physics_rate) if p["lockstep_period"] else 0
        self.lock_timeout = p["lockstep_timeout"]
        self._waiting_since: float | None = None  # wall time the bridge began waiting for a command
        self.add_on_set_parameters_callback(self._on_set)

        q = topics.STATE_QOS
        self.pub_clock = self.create_publisher(ClockMsg, topics.CLOCK, topics.CLOCK_QOS)
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, q)
        self.pub_odom = self.create_publisher(Odometry, topics.ODOM, q)
        self.pub_imu = self.create_publisher(Imu, topics.IMU, q)
        self.pub_contact = {
            "left": self.create_publisher(WrenchStamped, topics.FOOT_CONTACT_LEFT, q),
            "right": self.create_publisher(WrenchStamped, topics.FOOT_CONTACT_RIGHT, q)}
        self.pub_fallen = self.create_publisher(Bool, topics.FALLEN, topics.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, q)
        self.create_publisher(String, topics.ROBOT_DESCRIPTION, topics.LATCHED_QOS).publish(
            String(data=self.world.urdf_text))
        self.create_subscription(JointTrajectory, topics.JOINT_COMMANDS, self._on_command, q)
        self.create_service(Trigger, "~/reset", self._on_reset)

        self.counts = {"accepted": 0, "refused": 0, "clamped": 0, "resets": 0, "lockstep_timeouts": 0}
        self.last_problem = ""
        self._fallen_sent: bool | None = None
        self._anchor()
        self._rtf_window = (time.monotonic(), self.world.time)
        self.measured_rtf = 0.0
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(TICK_S, self._tick, clock=wall)
        self.create_timer(1.0, self._publish_diagnostics, clock=wall)
        self._publish_state(self.world.state())
        self.get_logger().info(
            f"simulating {robot} at {self.world.physics_rate:.0f} Hz, publishing every "
            f"{self.publish_every} steps, real-time factor {self.rtf:g}")

    # --- parameters, commands, reset ------------------------------------------------------------
    def _on_set(self, changes) -> SetParametersResult:
        for c in changes:
            if c.name == "real_time_factor":
                self.rtf = float(c.value)
                self._anchor()
            elif c.name == "lockstep_timeout":
                self.lock_timeout = float(c.value)
        return SetParametersResult(successful=True)

    def _on_command(self, msg: JointTrajectory) -> None:
        try:
            reports = self.world.apply_command(from_joint_trajectory(msg, self.spec))
        except (JointMessageError, ValueError) as exc:
            self.counts["refused"] += 1
            self.last_problem = f"refused: {exc}"
            self.get_logger().error(f"refused command: {exc}", throttle_duration_sec=1.0)
            return
        self.counts["accepted"] += 1
        self._waiting_since = None
        if reports:
            self.counts["clamped"] += len(reports)
            self.last_problem = "clamped: " + "; ".join(map(str, reports))
            self.get_logger().warning(self.last_problem, throttle_duration_sec=1.0)

    def _on_reset(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self.world.reset()
        self.counts["resets"] += 1
        self._anchor()
        self._publish_state(self.world.state())
        resp.success = True
        resp.message = f"{self.spec.name} back in its start pose at t={self.world.time:.3f} s"
        return resp

    # --- stepping ------------------------------------------------------------------------------
    def _anchor(self) -> None:
        self._wall0, self._sim0 = time.monotonic(), self.world.time

    def _tick(self) -> None:
        w = self.world
        start = time.monotonic()
        if self.rtf > 0:
            due = int((self._sim0 + (start - self._wall0) * self.rtf - w.time) / w.dt)
        else:
            due = 1 << 30
        ok = self.context.ok
        while due > 0 and time.monotonic() - start < MAX_BATCH_S and ok():
            if self._waiting_since is not None:
                if time.monotonic() - self._waiting_since < self.lock_timeout:
                    self._anchor()  # waiting is not lagging: no debt to catch up afterwards
                    return
                self.counts["lockstep_timeouts"] += 1
                self.last_problem = f"no command within {self.lock_timeout:g} s of a lock-step stop"
                self.get_logger().warning(self.last_problem, throttle_duration_sec=5.0)
                self._waiting_since = None
            w.step()
            due -= 1
            lock = bool(self.lock_every) and not w.held and w.steps % self.lock_every == 0
            if lock or w.steps % self.publish_every == 0:
                self._publish_state(w.state())
            self.pub_clock.publish(ClockMsg(clock=to_time(w.time)))
            if lock:
                self._waiting_since = time.monotonic()
        if due > 0 and self.rtf > 0:
            self._anchor()  # cannot keep up: slip instead of piling up debt

    def _publish_state(self, s: WorldState) -> None:
        stamp = to_time(s.time)
        self.pub_js.publish(to_joint_state(JointVector(s.names, s.position, s.velocity, s.effort), stamp))
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, "odom", "base_link"
        pose, tw = odom.pose.pose, odom.twist.twist
        pose.position.x, pose.position.y, pose.position.z = map(float, s.base_position)
        o = pose.orientation
        o.x, o.y, o.z, o.w = map(float, s.base_orientation)
        tw.linear.x, tw.linear.y, tw.linear.z = map(float, s.base_linear_velocity)
        tw.angular.x, tw.angular.y, tw.angular.z = map(float, s.base_angular_velocity)
        self.pub_odom.publish(odom)
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, "base_link"
        imu.orientation = o
        av, la = imu.angular_velocity, imu.linear_acceleration
        av.x, av.y, av.z = map(float, s.base_angular_velocity)
        la.x, la.y, la.z = map(float, s.imu_linear_acceleration)
        self.pub_imu.publish(imu)
        for side, f in s.contact_force.items():
            m = WrenchStamped()
            m.header.stamp, m.header.frame_id = stamp, "odom"
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = map(float, f)
            self.pub_contact[side].publish(m)
        if s.fallen != self._fallen_sent:
            self.pub_fallen.publish(Bool(data=s.fallen))
            self._fallen_sent = s.fallen
            if s.fallen:
                self.get_logger().warning(f"robot fell at t={s.time:.3f} s")

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall0, sim0 = self._rtf_window
        if now > wall0:
            self.measured_rtf = (self.world.time - sim0) / (now - wall0)
        self._rtf_window = (now, self.world.time)
        problem = self.counts["refused"] or self.counts["clamped"] or self.counts["lockstep_timeouts"]
        values = {"sim_time_s": f"{self.world.time:.4f}", "real_time_factor": f"{self.measured_rtf:.2f}",
                  "held": self.world.held, "fallen": self.world.fallen,
                  **{f"commands_{k}" if k in ("accepted", "refused", "clamped") else k: v
                     for k, v in self.counts.items()}}
        st = diagnostics.status("sim_bridge: " + self.spec.name, diagnostics.WARN if problem else diagnostics.OK,
                                self.last_problem or "ok", values, hardware_id="pybullet")
        self.pub_diag.publish(diagnostics.diagnostic_array(to_time(self.world.time), st))

    def destroy_node(self) -> None:
        """Close the PyBullet world, then the node."""
        self.world.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the node until SIGINT/SIGTERM."""
    spin_node(SimBridge, args)


if __name__ == "__main__":
    main()
