"""Node ``ismpc_planner``: IS-MPC CoM and ZMP references from a footstep plan, for any robot.

The robot's numbers are parameters (CoM height, foot size, step timing, step limits). Where the footsteps come
from (``plan_source``): ``default`` walks the default plan (``n_steps``, ``stride``, ``width``, ``step_time``,
``t_ss``, ``t_start``) from its first cycle; ``cmd_vel`` stands with the feet ``width`` apart at the origin
until ``/cmd_vel`` (geometry_msgs/Twist: linear.x, linear.y, angular.z) asks for a walk, whose steps are
clipped to ``max_step_length`` (``max_step_back`` backward), ``max_step_lateral`` and ``max_turn`` (logged and
counted) and replanned as the command changes
(:mod:`agh_biped_control.planning.velocity_steps`); a zero command, or silence for ``cmd_vel_timeout``, stops
with the feet together and the CoM at rest. In either mode a plan on ``/footsteps`` (nav_msgs/Path: pose i =
footstep i, its orientation the heading, header.stamp = the time its single support starts; see
:mod:`agh_biped_control.planning.footsteps`) replaces the plan, and a later ``/cmd_vel`` replans from it; a
malformed plan or command is refused whole and logged. The plan in use is published on ``/footstep_plan``
(same layout, latched) whenever it changes. Every ``dt`` (node clock; on sim time, at the first ``/clock`` at
or after each multiple of ``dt``) it solves the QP, in its own callback group, from its internal LIP state.
The plan follows the clock, not the count of cycles: each cycle is a slot of ``dt`` on the clock, and slots
that never ran (a late timer or a missed ``/clock``) are coasted over along the last plan before the next
solve, counted on ``/diagnostics`` (``late_cycles_coasted``).
With ``closed_loop`` it replans every cycle from the CoM measured on ``/odom`` and ``/imu``; with
``adapt_steps`` it moves the next footsteps when the measured capture point leaves the plan's by more than
``adapt_threshold_x/y`` (:mod:`agh_biped_control.planning.stepping`). The core's time is counted from the first
cycle since start-up or ``~/reset`` (integer ns to there, stamps the clock's): in float seconds of the clock, a
walk started 12.5 ms later rounded otherwise and, the walk being chaotic, walked otherwise. The measured CoM is
``com_offset`` (in ``base_link``) carried by the odometry's pose, its velocity the twist (``base_link``, REP-105)
plus ``/imu``'s angular velocity crossed with the offset; odometry older than ``odom_timeout`` is not used.
``~/reset`` (Trigger) starts again from the plan source at the next cycle (the command forgotten). Publishes
``/com_reference`` and ``/zmp_reference`` (geometry_msgs/PointStamped, ``odom``; the CoM at ``h_com``), the predicted
``/com_plan`` and ``/zmp_plan`` (nav_msgs/Path) and, at 1 Hz, ``/diagnostics`` (solve times,
failures, refused plans). A failed solve is counted and reported; the shifted previous plan is used. When
solves fail and the model's CoM is more than ``DIVERGED_M`` from the plan's ZMP box (the plan cannot be
followed from there: an unreachable plan makes the LIP run away exponentially), the model starts again at
rest over the box, counted and reported as a restart (ERROR on ``/diagnostics``).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.time import Time as RclTime
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger

from agh_biped_control.planning.footsteps import FootstepPlan, default_plan
from agh_biped_control.planning.ismpc import TAILS
from agh_biped_control.planning.stepping import SteppingPlanner, com_from_base
from agh_biped_control.planning.velocity_steps import StepLimits
from biped_msgs_py import diagnostics, topics
from biped_msgs_py.params import ParamBinding, param
from biped_msgs_py.path_cdr import path_cdr
from biped_msgs_py.spin import spin_node
from biped_msgs_py.stamps import from_ns, to_ns

FOOTSTEPS, COM_REF, ZMP_REF = topics.FOOTSTEPS, topics.COM_REFERENCE, topics.ZMP_REFERENCE
COM_PLAN, ZMP_PLAN, FOOTSTEP_PLAN = topics.COM_PLAN, topics.ZMP_PLAN, topics.FOOTSTEP_PLAN
ODOM_FRAME = "odom"  # REP-105
DIVERGED_M = 1.0  # after a failed solve, a CoM this far from the plan's ZMP box centre has run away
MAX_COAST = 100  # cycles (1 s at 100 Hz) the model coasts over at most; a longer gap is a stop of the clock
PLAN_SOURCES = ("default", "cmd_vel")


@dataclass(frozen=True)
class IsmpcPlannerConfig:
    """``ismpc_planner``'s parameters."""

    dt: float = param(0.01, "MPC sampling time and cycle period (node clock), s", 0.002, 0.1, read_only=True)
    horizon: float = param(2.0, "Prediction horizon, s", 0.1, 10.0, read_only=True)
    h_com: float = param(0.6, "CoM height, m", 0.05, 2.0, read_only=True)
    tail: str = param("anticipative", "Tail of the stability constraint", choices=TAILS, read_only=True)
    zmp_weight: float = param(100.0, "Weight of the ZMP-to-box-centre cost term (0: the thesis' cost)", 0.0, 1e6,
                              read_only=True)
    plan_source: str = param("default", "Footsteps at start: the default plan, or standing until /cmd_vel",
                             choices=PLAN_SOURCES, read_only=True)
    n_steps: int = param(20, "Default plan: number of steps", 1, 10000, read_only=True)
    stride: float = param(0.1, "Default plan: forward distance per step, m", -0.5, 0.5, read_only=True)
    width: float = param(0.2, "Lateral distance between the soles' centres, m", 0.02, 0.6, read_only=True)
    step_time: float = param(0.5, "Time per step, s", 0.2, 5.0, read_only=True)
    t_ss: float = param(0.3, "Single-support duration, s", 0.05, 4.0, read_only=True)
    t_start: float = param(1.0, "Initial double support of a walk, s", 0.1, 10.0, read_only=True)
    foot_size: float = param(0.1, "Side of the square ZMP box, m", 0.005, 0.5, read_only=True)
    max_step_length: float = param(0.1, "/cmd_vel: largest forward motion per step, m", 0.0, 1.0,
                                   read_only=True)
    max_step_back: float = param(0.1, "/cmd_vel: largest backward motion per step, m", 0.0, 1.0, read_only=True)
    max_step_lateral: float = param(0.05, "/cmd_vel: largest sideways motion per step, m", 0.0, 0.5, read_only=True)
    max_turn: float = param(0.3, "/cmd_vel: largest heading change per step, rad", 0.0, 1.5, read_only=True)
    cmd_vel_timeout: float = param(0.0, "Silence on /cmd_vel after which the walk stops, s (0: keep walking)",
                                   0.0, 60.0, read_only=True)
    closed_loop: bool = param(False, "Replan every cycle from the CoM measured on /odom and /imu", read_only=True)
    adapt_steps: bool = param(False, "Move the next footsteps when the measured capture point demands it",
                              read_only=True)
    adapt_threshold_x: float = param(0.05, "Step adaptation: forward capture-point error that moves the footsteps, m",
                                     0.001, 1.0, read_only=True)
    adapt_threshold_y: float = param(0.05, "Step adaptation: sideways capture-point error that moves the footsteps, m",
                                     0.001, 1.0, read_only=True)
    reach_length: float = param(0.2, "Step adaptation: largest landing offset from the support foot, forward, m",
                                0.0, 1.0, read_only=True)
    reach_width: float = param(0.3, "Step adaptation: largest landing offset from the support foot, sideways, m",
                               0.0, 1.0, read_only=True)
    com_offset_x: float = param(0.0, "The CoM in base_link, x (for the estimate from /odom), m", -1.0, 1.0,
                                read_only=True)
    com_offset_y: float = param(0.0, "The CoM in base_link, y, m", -1.0, 1.0, read_only=True)
    com_offset_z: float = param(0.0, "The CoM in base_link, z, m", -2.0, 2.0, read_only=True)
    odom_timeout: float = param(0.2, "Odometry older than this is ignored, s", 0.01, 10.0)

    def __post_init__(self) -> None:
        if self.t_ss >= self.step_time:
            raise ValueError("t_ss must be shorter than step_time (each step needs some double support)")

    def limits(self) -> StepLimits:
        """The step timing and limits."""
        return StepLimits(step_time=self.step_time, t_ss=self.t_ss, t_start=self.t_start, width=self.width,
                          max_length=self.max_step_length, max_back=self.max_step_back,
                          max_lateral=self.max_step_lateral,
                          max_turn=self.max_turn, foot_size=self.foot_size)


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _rotation(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class IsmpcPlanner(Node):
    """Wires :class:`~agh_biped_control.planning.stepping.SteppingPlanner` to ROS."""

    def __init__(self, **kwargs) -> None:
        super().__init__("ismpc_planner", **kwargs)
        self.params = ParamBinding(self, IsmpcPlannerConfig)
        p = self.cfg
        self.core = SteppingPlanner(limits=p.limits(), dt=p.dt, horizon=p.horizon, h_com=p.h_com, tail=p.tail,
                                    zmp_weight=p.zmp_weight, adapt=p.adapt_steps, reach_length=p.reach_length,
                                    reach_width=p.reach_width,
                                    adapt_threshold=(p.adapt_threshold_x, p.adapt_threshold_y))
        self.lock = threading.Lock()
        self.pending: tuple[FootstepPlan, np.ndarray] | None = None  # a /footsteps plan and its times in ns
        self.pending_cmd: tuple[float, float, float] | None = None
        self.last_cmd_time: float | None = None
        self.t_plan: int | None = None  # ns
        self.origin_ns: int | None = None  # the first cycle since start-up or ~/reset: time zero of the core
        self.odom: tuple[float, np.ndarray, np.ndarray] | None = None
        self.angular = np.zeros(3)
        self.published_version = -1
        self.refused = 0
        self.failures = 0
        self.restarts = 0
        self.clipped = 0
        self.last_status = "waiting for the first cycle"
        self.recent_ms: list[float] = []
        self.odom_cycles = {"used": 0, "stale": 0}  # closed-loop cycles replanned from /odom, or without it
        io, qp = MutuallyExclusiveCallbackGroup(), MutuallyExclusiveCallbackGroup()
        self.pubs = {name: self.create_publisher(kind, name, topics.STATE_QOS)
                     for name, kind in ((COM_REF, PointStamped), (ZMP_REF, PointStamped), (COM_PLAN, Path),
                                        (ZMP_PLAN, Path))}
        self.pub_steps = self.create_publisher(Path, FOOTSTEP_PLAN, topics.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.STATE_QOS)
        self.create_subscription(Path, FOOTSTEPS, self._on_footsteps, 10, callback_group=io)
        self.create_subscription(Twist, topics.CMD_VEL, self._on_cmd_vel, topics.STATE_QOS, callback_group=io)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, topics.STATE_QOS, callback_group=io)
        self.create_subscription(Imu, topics.IMU, self._on_imu, topics.STATE_QOS, callback_group=io)
        self._period_ns = round(p.dt * 1e9)
        self._last_slot: int | None = None
        self.caught_up = 0  # /clock slots this node missed and coasted over
        if self.get_parameter("use_sim_time").value:
            # on sim time it ticks on /clock itself, as gait_generator does (a sim-time timer can fire twice at
            # one lock-step stop and not at the next)
            self.create_subscription(ClockMsg, topics.CLOCK, self._on_clock, topics.CLOCK_QOS, callback_group=qp)
        else:
            self._timer_origin: int | None = None  # the first tick's time: the timer's phase on the slot grid
            self.create_timer(p.dt, self._on_timer, callback_group=qp)
        self.create_timer(1.0, self._diagnostics, callback_group=io)
        self.create_service(Trigger, "~/reset", self._on_reset, callback_group=qp)

    @property
    def cfg(self) -> IsmpcPlannerConfig:
        """The parameters in effect."""
        return self.params.config

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_reset(self, _req, resp: Trigger.Response) -> Trigger.Response:
        # in the QP's callback group: never between a cycle's solve and its publication
        with self.lock:
            self.pending, self.pending_cmd, self.last_cmd_time = None, None, None
        self.t_plan = self.origin_ns = None
        self.core.mpc = None  # the next cycle starts again from the plan source, at rest
        # the slot of the present stop stays done: the next cycle is the next stop's, not whichever of the clocks
        # between the stops arrives first (the walk's time zero fell on one of two such clocks, by timing)
        resp.success, resp.message = True, f"starting again from the {self.cfg.plan_source} plan at the next cycle"
        return resp

    def _on_clock(self, msg: ClockMsg) -> None:
        ns = RclTime.from_msg(msg.clock).nanoseconds
        self._tick(ns // self._period_ns, ns)

    def _on_timer(self) -> None:
        """A wall timer tick: its slot of ``dt`` on the node clock, so a late tick catches up (never a lag)."""
        now_ns = self.get_clock().now().nanoseconds
        if self._timer_origin is None:
            self._timer_origin = now_ns
        # the timer's nominal instants sit mid-slot: jitter up to dt / 2 either way keeps a tick in its slot
        k = (now_ns - self._timer_origin + self._period_ns // 2) // self._period_ns
        self._tick(k, self._timer_origin + k * self._period_ns)

    def _tick(self, slot: int, ns: int) -> None:
        """The cycle of ``slot`` (at ``ns``), once; slots never run (a late tick) are coasted over first."""
        if slot != self._last_slot:
            missed = 0 if self._last_slot is None else slot - self._last_slot - 1
            self._last_slot = slot
            if missed > 0 and self.core.mpc is not None and self.origin_ns is not None:
                # slots whose /clock this node never saw (it ran late): the model moves on along the last plan,
                # so the plan's time and the LIP state agree (they drifted apart and the QP went infeasible)
                self.core.coast(min(missed, MAX_COAST))
                self.caught_up += missed
                self.get_logger().warning(f"{missed} cycles late: the model coasted along the last plan "
                                          f"({self.caught_up} so far)", throttle_duration_sec=5.0)
            self._cycle(ns)

    def _on_footsteps(self, msg: Path) -> None:
        try:
            pos = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msg.poses], dtype=float)
            yaws = np.array([_yaw(ps.pose.orientation) for ps in msg.poses], dtype=float)
            times_ns = np.array([to_ns(ps.header.stamp) for ps in msg.poses], dtype=np.int64)
            plan = FootstepPlan(pos, times_ns * 1e-9, t_ss=self.cfg.t_ss, foot_size=self.cfg.foot_size, yaws=yaws)
        except ValueError as exc:
            self.refused += 1
            self.get_logger().error(f"refused footstep plan: {exc}")
            return
        with self.lock:
            self.pending = plan, times_ns
        self.get_logger().info(f"new footstep plan: {len(pos)} footsteps, {plan.times[0]:.2f}-{plan.times[-1]:.2f} s")

    def _on_cmd_vel(self, msg: Twist) -> None:
        cmd = (msg.linear.x, msg.linear.y, msg.angular.z)
        if not all(map(math.isfinite, cmd)):
            self.refused += 1
            self.get_logger().error("refused /cmd_vel with NaN or inf", throttle_duration_sec=1.0)
            return
        with self.lock:
            self.pending_cmd = cmd
            self.last_cmd_time = self._now()

    def _on_odom(self, msg: Odometry) -> None:
        p = self.cfg
        q = msg.pose.pose.orientation
        rot = _rotation(q)
        r = np.array([p.com_offset_x, p.com_offset_y, p.com_offset_z])
        base = np.array([msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z])
        v = np.array([msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z])
        with self.lock:
            w = self.angular.copy()
        pos, vel = com_from_base(base, rot, v, w, r)
        if np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)):
            with self.lock:
                self.odom = (self._now(), pos, vel)

    def _on_imu(self, msg: Imu) -> None:
        w = np.array([msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z])
        if np.all(np.isfinite(w)):
            with self.lock:
                self.angular = w

    def _start(self, t: float) -> None:
        p = self.cfg
        if p.plan_source == "default":
            self.core.reset(default_plan(n_steps=p.n_steps, stride=p.stride, width=p.width, step_time=p.step_time,
                                         t_ss=p.t_ss, t_start=p.t_start, foot_size=p.foot_size, start_time=t))
        else:
            self.core.stand(np.array([0.0, p.width / 2]), np.array([0.0, -p.width / 2]), 0.0, t)

    def _cycle(self, clock_ns: int) -> None:
        # the plan's time is the slot's: on /clock the clock message's stamp, exactly the instant a lock-stepped
        # bridge stops at and waits for a command stamped with; on a timer the tick's slot of the node clock. The
        # LIP state moves one dt a cycle and coasts over the slots that never ran, so plan and state agree
        now = self.get_clock().now().nanoseconds * 1e-9
        p = self.cfg
        self.t_plan = clock_ns
        if self.core.mpc is None or self.origin_ns is None:
            # the core counts time from its first cycle: the float arithmetic of a walk, and so the walk itself,
            # is then the same whenever it starts (a trial paused at 0.2125 s instead of 0.2 s walked otherwise)
            self.origin_ns = self.t_plan
        t = (self.t_plan - self.origin_ns) * 1e-9
        behind = now - self.t_plan * 1e-9
        if behind > 10 * p.dt:
            self.get_logger().warning(f"running {behind:.3f} s behind the clock", throttle_duration_sec=5.0)
        with self.lock:
            pending, self.pending = self.pending, None
            cmd, self.pending_cmd = self.pending_cmd, None
            odom, last_cmd = self.odom, self.last_cmd_time
        if self.core.mpc is None:
            self._start(t)
        if pending is not None:
            plan, times_ns = pending
            self.core.set_plan(replace(plan, times=(times_ns - self.origin_ns) * 1e-9))
            self.core.step_cmd = (0.0, 0.0, 0.0)  # the plan is followed as given until the next /cmd_vel
        if p.cmd_vel_timeout > 0.0 and last_cmd is not None and now - last_cmd > p.cmd_vel_timeout \
                and self.core.walking:
            cmd = (0.0, 0.0, 0.0)
            self.get_logger().warning("/cmd_vel went silent: stopping", throttle_duration_sec=5.0)
        if cmd is not None and self.core.command(*cmd, t):
            self.clipped += 1
            self.get_logger().warning(f"/cmd_vel {cmd} clipped to the step limits", throttle_duration_sec=1.0)
        fresh = odom is not None and now - odom[0] <= p.odom_timeout
        if p.closed_loop or p.adapt_steps:
            self.odom_cycles["used" if fresh else "stale"] += 1
        if p.closed_loop and fresh:
            self.core.state[:, 0], self.core.state[:, 1] = odom[1], odom[2]
        rep = self.core.step(t, (odom[1], odom[2]) if fresh else None)
        res = rep.result
        self.recent_ms.append(res.solve_ms)
        if not res.ok:
            self.failures += 1
            self.get_logger().error(f"QP failed ({res.status}) at t = {t:.2f} s: using the shifted previous plan",
                                    throttle_duration_sec=1.0)
        if rep.adapted:
            self.get_logger().info(f"capture point off the plan at t = {t:.2f} s: next footsteps moved "
                                   f"({self.core.adaptations} so far)", throttle_duration_sec=0.5)
        self.last_status = res.status
        centre = self.core.plan.centre(t + p.dt)
        state = self.core.state
        if not res.ok and not (np.all(np.isfinite(state)) and np.max(np.abs(state[:, 0] - centre)) <= DIVERGED_M):
            self.restarts += 1
            self.get_logger().error(f"the plan cannot be followed from the CoM at t = {t:.2f} s: starting again at "
                                    f"rest over its ZMP box ({self.restarts} so far)", throttle_duration_sec=1.0)
            self.core.state = np.zeros((2, 3))
            self.core.state[:, 0] = self.core.state[:, 2] = centre
            self.core.mpc.reset()
        self._publish(t, res.states)

    def _publish(self, t: float, pred: np.ndarray) -> None:
        p = self.cfg
        state = self.core.state
        stamp = self._stamp(t + p.dt)
        for name, xyz in ((COM_REF, (*state[:, 0], p.h_com)), (ZMP_REF, (*state[:, 2], 0.0))):
            msg = PointStamped()
            msg.header.stamp, msg.header.frame_id = stamp, ODOM_FRAME
            msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
            self.pubs[name].publish(msg)
        if self.core.plan_version != self.published_version:
            self.published_version = self.core.plan_version
            self.pub_steps.publish(self._plan_path(t))
        if not np.all(np.isfinite(pred)):
            return  # no prediction this cycle (the model had run away)
        t_ns = self.origin_ns + round(t * 1e9)
        stamps = np.array([self.origin_ns + round((t + j * p.dt) * 1e9) for j in range(len(pred))], dtype=np.int64)
        for name, col, z in ((COM_PLAN, 0, p.h_com), (ZMP_PLAN, 2, 0.0)):
            xyz = np.column_stack([pred[:, 0, col], pred[:, 1, col], np.full(len(pred), z)])
            # serialized from the arrays: as message objects the two paths took longer than the QP
            self.pubs[name].publish(path_cdr(t_ns, ODOM_FRAME, stamps, xyz))

    def _stamp(self, t: float):
        """The stamp of the core's time ``t`` (s since the first cycle; exact on the cycles' instants)."""
        return from_ns(self.origin_ns + round(t * 1e9))

    def _plan_path(self, t: float) -> Path:
        plan = self.core.plan
        path = Path()
        path.header.stamp, path.header.frame_id = self._stamp(t), ODOM_FRAME
        for (x, y), yaw, ti in zip(plan.positions, plan.yaws, plan.times, strict=True):
            ps = PoseStamped()
            ps.header.stamp, ps.header.frame_id = self._stamp(float(ti)), ODOM_FRAME  # before zero: sec < 0
            ps.pose.position.x, ps.pose.position.y = float(x), float(y)
            ps.pose.orientation.z, ps.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            path.poses.append(ps)
        return path

    def _diagnostics(self) -> None:
        ms, self.recent_ms = self.recent_ms, []
        values = {"solves_last_s": len(ms), "solve_p50_ms": float(np.median(ms)) if ms else 0.0,
                  "solve_max_ms": float(max(ms)) if ms else 0.0, "failures": self.failures,
                  "refused_plans": self.refused, "restarts": self.restarts, "last_status": self.last_status,
                  "odom_used_cycles": self.odom_cycles["used"], "odom_stale_cycles": self.odom_cycles["stale"],
                  "late_cycles_coasted": self.caught_up,
                  "step_adaptations": self.core.adaptations, "clipped_commands": self.clipped,
                  "walking": self.core.walking}
        level = diagnostics.OK if self.failures == 0 and self.refused == 0 else diagnostics.WARN
        if self.last_status not in ("solved", "waiting for the first cycle") or self.restarts:
            level = diagnostics.ERROR
        msg = "ok" if level == diagnostics.OK else f"{self.failures} failed solves, {self.refused} refused inputs"
        self.pub_diag.publish(diagnostics.diagnostic_array(self.get_clock().now().to_msg(),
                                                           diagnostics.status("ismpc_planner", level, msg, values)))


def main(args: list[str] | None = None) -> None:
    """Run the node, single-threaded (a solve takes well under a millisecond).

    The callback groups let a multi-threaded executor run the QP beside the subscriptions.
    """
    spin_node(IsmpcPlanner, args)


if __name__ == "__main__":
    main()
