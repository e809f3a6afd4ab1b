"""Node ``sim_bridge``: the simulated robot behind the same topics as the hardware drivers.

``ros2 run biped_sim_bridge sim_bridge --ros-args -p robot:=bioloid|agh``. Publishes ``/clock`` every physics
step (or at ``clock_rate``: every node on sim time takes each clock message, which at 1 kHz is a tenth of a core
per node), ``/joint_states`` at ``publish_rate`` and ``/odom``, ``/imu``, ``/foot_contact/{left,right}`` at
``body_publish_rate`` (default the same; sim time) with ``odom -> base_link`` on ``/tf`` (as Gazebo's bridge
does; ``state_publisher`` adds the links), ``/fallen`` and ``/robot_description`` (latched) and
``/diagnostics`` (1 Hz wall time); takes ``/joint_commands``; service ``~/reset``. A state due at a step goes out
before that step's clock, so a node woken by the clock finds the state of that instant. A command stamped with the
stamp of the state it answers (``mrac_controller``, ``ddpg_agent`` do) tells the bridge its latency: the sim time
from that state to the command's arrival, whose p50/p99/max over the last 2,000 commands go to ``/diagnostics``
(``command_latency_*_ms``; free-running only, a lock-step stop waits for its command by construction).

Lock-step (``lockstep_period`` > 0 s, off by default; :mod:`biped_sim_bridge.lockstep`): the bridge
stops at the first physics step at or after every multiple of the period (where a timer of that period
on ``/clock`` fires), publishes that instant's state and clock, and waits for the command stamped with
that instant (or an unstamped one); commands stamped otherwise are stale and dropped (counted). Once the
robot has been commanded it never moves on without the command, so a controller at that period acts on
every state with no latency, as in :class:`~agh_biped_control.learning.walker_env.WalkerEnv`, and the run is the
same however loaded the machine is. After ``lockstep_timeout`` wall seconds at a stop the bridge reports
the wait and sends the stop's state and clock again (a controller that started late, or whose command was
lost while it was being discovered, answers that); while the robot is still held (nothing commanded since
start-up or a reset: it does not move) a second timeout moves on to the next stop. Before the first stop
only ``/clock`` is published.

Device mode (``interface:=dynamixel`` for the Bioloid, ``interface:=gyems`` for the AGH;
:mod:`biped_sim_bridge.devices.device_mode`): the robot's actuators are served on an emulated bus on a pty
(symlinked at ``device_link``) for the real driver (``dynamixel_driver port:=...``, ``gyems_driver
interface:=slcan channel:=...``), which then publishes ``/joint_states`` and takes ``/joint_commands``, as on the
robot PC; the bridge publishes neither and keeps the rest. The start pose is held until the driver's first
command. ``~/unplug`` (std_srvs/Trigger) pulls the cable. Not with lock-step (the driver keeps wall time).

``~/push`` (geometry_msgs/WrenchStamped) pushes the robot: ``wrench.force`` (N) on ``base_link``'s centre of
mass for ``push_duration`` s, from the physics step at or after ``header.stamp`` (sim time; zero: the next step),
in ``odom`` (``header.frame_id`` ``odom`` or empty) or ``base_link`` (turned into ``odom`` as the base stands
when the push arrives). A push with a torque, a non-finite value or another frame is refused and logged; pushes
are counted on ``/diagnostics``. Stamped pushes sent ahead of time act at the same step on every run, so a
seeded run stays deterministic.

``~/pause`` (std_srvs/SetBool) stops the simulation, no steps and no ``/clock``, until it is called with
``false``; latched ``~/paused`` (std_msgs/Bool) says when a pause is in effect. In lock-step a pause takes
effect at a stop once that stop's command has arrived, so every clock published has been acted on, and at
a stop where the steps between stops and the publications start their pattern again
(:attr:`~biped_sim_bridge.lockstep.LockStep.aligned`);
a ``~/reset`` then ends that stop without the command, and the held robot's first command after the resume
is the next stop's. That is how ``course_referee`` starts a trial the same way every time.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import SetBool, Trigger
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory

from biped_msgs_py import diagnostics, topics
from biped_msgs_py.convert import JointMessageError, JointVector, from_joint_trajectory
from biped_msgs_py.params import ParamBinding, param
from biped_msgs_py.robots import ROBOTS
from biped_msgs_py.spin import spin_node
from biped_msgs_py.stamps import to_ns, to_time
from biped_msgs_py.timing import TimingWindow
from biped_sim_bridge.devices.device_mode import DEVICE_ROBOT, INTERFACES, DeviceMode
from biped_sim_bridge.lockstep import LockStep, Offer, step_cycle
from biped_sim_bridge.state_messages import StateMessages
from biped_sim_bridge.world import DEFAULT_PUBLISH_RATE, BipedWorld, WorldState

TICK_S = 0.002       # longest wall-clock period of the stepping timer (one physics step, if that is shorter)
MAX_BATCH_S = 0.002  # most wall time spent stepping in one tick: commands in between are taken at once
DEVICE_SWITCH_INTERVAL_S = 0.0002  # device mode: the GIL changes hands this often (the bus thread waits no longer)


@dataclass(frozen=True)
class SimBridgeConfig:
    """``sim_bridge``'s parameters."""

    robot: str = param("bioloid", "Robot to simulate", read_only=True, choices=sorted(ROBOTS))
    physics_rate: float = param(0.0, "Physics steps per second, Hz (0: the robot's own, the rate it is stable at: "
                                     "bioloid 240, agh 1000)", 0.0, 5000.0, read_only=True)
    publish_rate: float = param(0.0, "Rate of joint states, odometry, IMU and contacts, Hz of sim time, rounded to "
                                     "a divisor of physics_rate (0: the robot's own: bioloid 120, agh 100)",
                                0.0, 1000.0, read_only=True)
    body_publish_rate: float = param(0.0, "Rate of /odom, /imu and the contacts, Hz of sim time, a divisor of "
                                          "publish_rate (0: publish_rate); the joint states keep publish_rate",
                                     0.0, 1000.0, read_only=True)
    clock_rate: float = param(0.0, "Rate of /clock, Hz of sim time, a divisor of physics_rate (0: every physics step); "
                                   "a node on sim time wakes no more often than this", 0.0, 5000.0, read_only=True)
    real_time_factor: float = param(1.0, "Sim seconds per wall second: 1 wall clock, larger faster, 0 as fast as "
                                         "possible", 0.0, 1000.0)
    seed: int = param(0, "Seed of the perturbations (start pose, friction, actuator noise)", 0, 2**31 - 1,
                      read_only=True)
    ground_friction: float = param(1.0, "Foot-ground Coulomb friction coefficient", 0.05, 3.0, read_only=True)
    fixed_base: bool = param(False, "Hang the robot in the air by its base (identification rig)", read_only=True)
    lockstep_period: float = param(0.0, "Stop at every multiple of this sim time until that instant's command "
                                        "arrives, s (0: never)", 0.0, 1.0, read_only=True)
    compliance_margin: int = param(1, "Bioloid: the AX-12A compliance margin of every servo, position units of "
                                      "0.29 deg (registers 26/27; dynamixel_driver takes the same)", 0, 255,
                                   read_only=True)
    compliance_slope: int = param(32, "Bioloid: the AX-12A compliance slope of every servo (registers 28/29; acts "
                                      "in power-of-two steps: 25 acts as 16)", 0, 254, read_only=True)
    punch: int = param(32, "Bioloid: the AX-12A punch, minimum drive in 1/1023 of the maximum torque (register 48)",
                       32, 1023, read_only=True)
    interface: str = param("topics", "Where the actuators are: topics (/joint_commands, /joint_states) or an emulated "
                                     "bus on a pty for the real driver: dynamixel (bioloid), gyems (agh)",
                           read_only=True, choices=INTERFACES)
    device_link: str = param("", "Device mode: the emulated bus's pty is linked here, the driver's port or channel "
                                 "(empty: no link, the pty's own path is logged)", read_only=True)
    push_duration: float = param(0.1, "Duration of each push on ~/push, s (sim time)", 0.0, 10.0, read_only=True)
    lockstep_timeout: float = param(1.0, "A lock-step wait this long is reported and the stop's state sent again; "
                                         "the wait goes on, wall s", 0.001, 60.0)

    def __post_init__(self) -> None:
        if 0.0 < self.physics_rate < 100.0:
            raise ValueError("physics_rate must be 0 (the robot's own) or at least 100 Hz")
        if 0.0 < self.publish_rate < 1.0:
            raise ValueError("publish_rate must be 0 (the robot's own) or at least 1 Hz")
        if 0.0 < self.clock_rate < 1.0:
            raise ValueError("clock_rate must be 0 (every physics step) or at least 1 Hz")
        if 0.0 < self.body_publish_rate < 1.0:
            raise ValueError("body_publish_rate must be 0 (publish_rate) or at least 1 Hz")
        if self.interface != "topics":
            if DEVICE_ROBOT[self.interface] != self.robot:
                raise ValueError(f"interface {self.interface} carries the {DEVICE_ROBOT[self.interface]}'s actuators, "
                                 f"not the {self.robot}'s")
            if self.lockstep_period > 0:
                raise ValueError("lock-step needs interface topics: a driver on a bus keeps wall time")


class SimBridge(Node):
    """Wraps :class:`~biped_sim_bridge.world.BipedWorld` in ROS topics, paced against wall time."""

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_bridge", **kwargs)
        self.params = ParamBinding(self, SimBridgeConfig, on_change=self._on_config)
        cfg = self.params.config
        robot = cfg.robot
        self.world = BipedWorld(robot=robot, physics_rate=cfg.physics_rate or None, seed=cfg.seed,
                                ground_friction=cfg.ground_friction, fixed_base=cfg.fixed_base)
        self.spec = self.world.spec
        if robot == "bioloid":  # the servos' registers, as the driver writes them on the robot
            self.world.servos.compliance.set(slice(None), margin=cfg.compliance_margin, slope=cfg.compliance_slope,
                                             punch=cfg.punch)
        publish_rate = cfg.publish_rate or DEFAULT_PUBLISH_RATE[robot]
        self.publish_every = max(1, round(self.world.physics_rate / publish_rate))
        body_rate = min(cfg.body_publish_rate or publish_rate, publish_rate)
        self.body_every = self.publish_every * max(1, round(publish_rate / body_rate))
        self.msgs = StateMessages(self.spec.joint_names)
        self.clock_every = max(1, round(self.world.physics_rate / cfg.clock_rate)) if cfg.clock_rate else 1
        self.lock: LockStep[JointVector] | None = (
            LockStep(round(cfg.lockstep_period * 1e9),
                     step_cycle(cfg.lockstep_period, self.world.physics_rate,
                                math.lcm(self.publish_every, self.body_every, self.clock_every)))
            if cfg.lockstep_period > 0 else None)
        self._waiting_since: float | None = None  # wall time the bridge began waiting at a stop
        self._repeats = 0  # how often this stop's state went out again
        self._started = self.lock is None  # lock-step: nothing but /clock before the first stop
        self.paused = False
        self._pause_requested = False

        if cfg.interface != "topics":
            # the emulated bus answers from a thread of this process: with Python's default 5 ms switch interval
            # each reply can wait that long behind the physics for the GIL, which a real bus never does
            sys.setswitchinterval(DEVICE_SWITCH_INTERVAL_S)
        self.device = (DeviceMode(self.world, cfg.interface, link=cfg.device_link, seed=cfg.seed)
                       if cfg.interface != "topics" else None)

        q = topics.STATE_QOS
        self.pub_clock = self.create_publisher(ClockMsg, topics.CLOCK, topics.CLOCK_QOS)
        # in device mode the driver publishes the joint states and takes the commands
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, q) if self.device is None else None
        self.pub_odom = self.create_publisher(Odometry, topics.ODOM, q)
        self.pub_tf = self.create_publisher(TFMessage, topics.TF, topics.TF_QOS)
        self.pub_imu = self.create_publisher(Imu, topics.IMU, q)
        self.pub_contact = {
            "left": self.create_publisher(WrenchStamped, topics.FOOT_CONTACT_LEFT, q),
            "right": self.create_publisher(WrenchStamped, topics.FOOT_CONTACT_RIGHT, q)}
        self.pub_fallen = self.create_publisher(Bool, topics.FALLEN, topics.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, q)
        self.pub_paused = self.create_publisher(Bool, "~/paused", topics.LATCHED_QOS)
        self.pub_paused.publish(Bool(data=False))
        self.create_publisher(String, topics.ROBOT_DESCRIPTION, topics.LATCHED_QOS).publish(
            String(data=self.world.urdf_text))
        if self.device is None:
            self.create_subscription(JointTrajectory, topics.JOINT_COMMANDS, self._on_command, q)
        else:
            self.create_service(Trigger, "~/unplug", self._on_unplug)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self.create_subscription(WrenchStamped, "~/push", self._on_push, q)

        self.counts = {"accepted": 0, "refused": 0, "clamped": 0, "resets": 0, "lockstep_stale": 0,
                       "lockstep_long_waits": 0, "pushes": 0, "refused_pushes": 0}
        self.latency = TimingWindow(2000)  # sim s from a stamped command's state to its arrival (free-running)
        self.last_problem = ""
        self._fallen_sent: bool | None = None
        self._anchor()
        self._rtf_window = (time.monotonic(), self.world.time)
        self.measured_rtf = 0.0
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(min(TICK_S, self.world.dt), self._tick, clock=wall)
        self.create_timer(1.0, self._publish_diagnostics, clock=wall)
        if self._started:
            self._publish_state(self.world.state())
        self.get_logger().info(
            f"simulating {robot} at {self.world.physics_rate:.0f} Hz, publishing every "
            f"{self.publish_every} steps, real-time factor {cfg.real_time_factor:g}")
        if self.device is not None:
            self.get_logger().info(f"{cfg.interface} bus on {cfg.device_link or self.device.port} "
                                   f"({self.device.port}): the driver publishes /joint_states, takes /joint_commands")

    # --- parameters, commands, reset ------------------------------------------------------------
    def _on_config(self, old: SimBridgeConfig, new: SimBridgeConfig) -> None:
        if new.real_time_factor != old.real_time_factor:
            self._anchor()  # the new pace counts from now

    def _on_command(self, msg: JointTrajectory) -> None:
        try:
            cmd = from_joint_trajectory(msg, self.spec)
            if self.spec.command_mode == "position" and cmd.position is None:
                raise JointMessageError("AX-12A servos take positions, not efforts")
        except JointMessageError as exc:
            self.counts["refused"] += 1
            self.last_problem = f"refused: {exc}"
            self.get_logger().error(f"refused command: {exc}", throttle_duration_sec=1.0)
            return
        stamp_ns = to_ns(msg.header.stamp)
        if self.lock is None:
            if stamp_ns:  # the stamp of the state it answers: how late in sim time it came
                self.latency.add(self.world.time - stamp_ns * 1e-9)
            self._apply(cmd)
            return
        if self.lock.offer(cmd, stamp_ns) == Offer.STALE:
            self.counts["lockstep_stale"] += 1
            self.last_problem = (f"lock-step: dropped a command stamped {stamp_ns * 1e-9:.4f} s "
                                 f"at t={self.world.time:.4f} s (not the present stop)")
            self.get_logger().warning(self.last_problem, throttle_duration_sec=1.0)
        elif self.lock.ready:
            self._tick()  # the stop's command is here: move on now, not at the next timer tick

    def _apply(self, cmd: JointVector) -> None:
        reports = self.world.apply_command(cmd)
        self.counts["accepted"] += 1
        if reports:
            self.counts["clamped"] += len(reports)
            self.last_problem = "clamped: " + "; ".join(map(str, reports))
            self.get_logger().warning(self.last_problem, throttle_duration_sec=1.0)

    def _on_push(self, msg: WrenchStamped) -> None:
        f, tq = msg.wrench.force, msg.wrench.torque
        force = np.array([f.x, f.y, f.z])
        frame = msg.header.frame_id or "odom"
        problem = None
        if not (np.all(np.isfinite(force)) and all(map(math.isfinite, (tq.x, tq.y, tq.z)))):
            problem = "non-finite force or torque"
        elif tq.x or tq.y or tq.z:
            problem = "a push is a force at the base's centre of mass: torque must be zero"
        elif frame not in ("odom", "base_link"):
            problem = f"frame {frame!r}: use odom or base_link"
        if problem is not None:
            self.counts["refused_pushes"] += 1
            self.last_problem = f"refused push: {problem}"
            self.get_logger().error(self.last_problem, throttle_duration_sec=1.0)
            return
        if frame == "base_link":
            orn = self.world.state().base_orientation
            force = np.array(self.world.pb.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3) @ force
        stamp = to_ns(msg.header.stamp) * 1e-9
        duration = self.params.config.push_duration
        try:
            self.world.push(force, duration, max(stamp, self.world.time) if stamp else None)
        except ValueError as exc:  # stamped far ahead, or too many pending: refused, memory stays bounded
            self.counts["refused_pushes"] += 1
            self.last_problem = f"refused push: {exc}"
            self.get_logger().error(self.last_problem, throttle_duration_sec=1.0)
            return
        self.counts["pushes"] += 1
        self.get_logger().info(f"push of {np.round(force, 3).tolist()} N for {duration:g} s "
                               f"from t={max(stamp, self.world.time):.3f} s")

    def _on_unplug(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        resp.success = not self.device.unplugged
        resp.message = "already unplugged" if self.device.unplugged else f"{self.device.port} unplugged"
        self.device.unplug()
        self.last_problem = f"{self.params.config.interface} bus unplugged at t={self.world.time:.3f} s"
        self.get_logger().warning(self.last_problem)
        return resp

    def _on_reset(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self.world.reset()
        if self.device is not None:
            self.device.reset()
        self.counts["resets"] += 1
        self._anchor()
        if self.lock is None:
            self._publish_state(self.world.state())
        else:
            self.lock.consume()  # the held robot waits for the next stop's command
            self._waiting_since = None
        resp.success = True
        resp.message = f"{self.spec.name} back in its start pose at t={self.world.time:.3f} s"
        return resp

    def _on_pause(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        resp.success = True
        if not req.data:
            self._pause_requested = False
            if self.paused:
                self._set_paused(False)
            resp.message = f"running from t={self.world.time:.4f} s"
        elif self.paused:
            resp.message = f"already paused at t={self.world.time:.4f} s"
        elif self.lock is None:
            self._set_paused(True)
            resp.message = f"paused at t={self.world.time:.4f} s"
        else:
            self._pause_requested = True
            self._tick()  # at a stop with its command in hand the pause takes effect at once
            resp.message = (f"paused at t={self.world.time:.4f} s" if self.paused
                            else "pausing at the next lock-step stop once its command has arrived")
        return resp

    def _set_paused(self, paused: bool) -> None:
        self.paused = paused
        self._anchor()
        self.pub_paused.publish(Bool(data=paused))
        self.get_logger().info(f"{'paused' if paused else 'running'} at t={self.world.time:.4f} s")

    # --- stepping ------------------------------------------------------------------------------
    def _anchor(self) -> None:
        self._wall0, self._sim0 = time.monotonic(), self.world.time

    def _tick(self) -> None:
        if self.paused:
            return
        w = self.world
        start = time.monotonic()
        rtf = self.params.config.real_time_factor
        if rtf > 0:
            due = int((self._sim0 + (start - self._wall0) * rtf - w.time) / w.dt)
        else:
            due = 1 << 30
        ok = self.context.ok
        lock = self.lock
        while ok():
            if lock is not None and lock.at_stop:
                if not lock.ready:
                    self._wait_at_stop()
                    return
                if self._pause_requested and lock.aligned:  # every clock published so far has been acted on
                    self._pause_requested = False
                    self._set_paused(True)
                    return
            if due <= 0 or time.monotonic() - start >= MAX_BATCH_S:
                break
            if lock is not None and lock.at_stop:
                for cmd in lock.leave():
                    self._apply(cmd)
                self._waiting_since = None
            if self.device is not None:
                self.device.before_step()
            w.step()
            if self.device is not None:
                self.device.after_step()
            due -= 1
            t = to_time(w.time)
            t_ns = to_ns(t)
            stop = lock is not None and lock.is_stop(t_ns)
            if stop:
                lock.arrive(t_ns)
                self._started = True
            if stop or (self._started and w.steps % self.body_every == 0):
                self._publish_state(w.state())
            elif self._started and self.pub_js is not None and w.steps % self.publish_every == 0:
                js = w.joint_vector()
                self.pub_js.publish(self.msgs.joints(w.time, js.position, js.velocity, js.effort))
            if stop or w.steps % self.clock_every == 0:
                self.pub_clock.publish(self.msgs.clock_at(w.time))
            if stop:
                self._waiting_since, self._repeats = time.monotonic(), 0
        if due > 0 and rtf > 0:
            self._anchor()  # cannot keep up: slip instead of piling up debt

    def _wait_at_stop(self) -> None:
        """At a stop without its command: wait (never move on), report long waits, repeat the stop's state."""
        self._anchor()  # waiting is not lagging: no debt to catch up afterwards
        now = time.monotonic()
        if self._waiting_since is None:
            self._waiting_since, self._repeats = now, 0
        elif now - self._waiting_since >= self.params.config.lockstep_timeout:
            self._waiting_since = now
            if self.world.held and self._repeats >= 1:
                # nothing commanded yet (a controller still starting, or its first command lost while it was
                # being discovered): the held robot does not move, so going on to the next stop changes nothing
                self.lock.consume()
                return
            self._repeats += 1
            self.counts["lockstep_long_waits"] += 1
            self.last_problem = (f"lock-step: no command for the stop at t={self.world.time:.4f} s "
                                 f"after {self.params.config.lockstep_timeout:g} s (still waiting)")
            self.get_logger().warning(self.last_problem, throttle_duration_sec=5.0)
            self._publish_state(self.world.state())  # again, for a controller that started late or lost it
            self.pub_clock.publish(self.msgs.clock_at(self.world.time))

    def _publish_state(self, s: WorldState) -> None:
        """Everything of ``s``: joints, odometry, IMU, contacts, and the fall flag when it changes."""
        m = self.msgs
        if self.pub_js is not None:
            self.pub_js.publish(m.joints(s.time, s.position, s.velocity, s.effort))
        odom, imu, contact, tf = m.body(s)
        self.pub_odom.publish(odom)
        self.pub_tf.publish(tf)
        self.pub_imu.publish(imu)
        for side, msg in contact.items():
            self.pub_contact[side].publish(msg)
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
        problem = self.counts["refused"] or self.counts["clamped"] or self.counts["lockstep_long_waits"] \
            or self.counts["lockstep_stale"] or self.counts["refused_pushes"] \
            or (self.device is not None and self.device.unplugged)
        values = {"sim_time_s": f"{self.world.time:.4f}", "real_time_factor": f"{self.measured_rtf:.2f}",
                  "held": self.world.held, "fallen": self.world.fallen, "paused": self.paused,
                  "waiting_for_command": self.lock is not None and self.lock.at_stop and not self.lock.ready,
                  **{f"commands_{k}" if k in ("accepted", "refused", "clamped") else k: v
                     for k, v in self.counts.items()}, **self.latency.summary("command_latency")}
        if self.device is not None:
            values.update(interface=self.params.config.interface, device_port=self.device.port,
                          device_link=self.device.link, device_unplugged=self.device.unplugged,
                          actuators_on=self.device.torque_on)
        st = diagnostics.status("sim_bridge: " + self.spec.name, diagnostics.WARN if problem else diagnostics.OK,
                                self.last_problem or "ok", values, hardware_id="pybullet")
        self.pub_diag.publish(diagnostics.diagnostic_array(to_time(self.world.time), st))

    def release(self) -> None:
        """Stop the emulated bus (device mode) and close the PyBullet world (idempotent)."""
        if self.device is not None:
            self.device.close()
        self.world.close()

    def destroy_node(self) -> None:
        """:meth:`release`, then destroy the node."""
        self.release()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the node until SIGINT/SIGTERM."""
    spin_node(SimBridge, args)


if __name__ == "__main__":
    main()
