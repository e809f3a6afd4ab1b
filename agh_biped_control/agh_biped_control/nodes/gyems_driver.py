"""Node ``gyems_driver``: the AGH biped's four X8 Pro motors on CAN behind ``/joint_commands`` / ``/joint_states``.

Lifecycle node (``autostart`` configures and activates it): configure opens the CAN interface, reads
every motor's status (a missing motor is reported by id) and switches every motor off; activate switches
them off again, reads the absolute angles (and arms the V3 motor watchdog); deactivate and shutdown (and
SIGINT/SIGTERM) switch the motors off (0x80). Each cycle a motor with a fresh command gets it once (0xA1
torque from ``effort`` in N m at the joint, current clipped to ``max_current``; or 0xA4 position from
``positions`` with ``velocities`` as max speeds, at most ``max_velocity`` and never 0, which the motor
takes as "no limit"; the motor keeps it until the next), every other motor a 0x9C read; the replies give
``/joint_states``. A command is never sent twice, except after a frame that got no reply, so only the
controller's own commands feed the V3 motors' watchdog. One 0x9A status per cycle (round robin) feeds
``/diagnostics``.

Safety, on a steady clock whatever ``use_sim_time`` says: the watchdog is per joint and armed at
activation; a joint without a fresh command for ``command_timeout`` is switched off (or held where it is,
``watchdog_action``) whatever the other joints get; a new ``command_timeout`` also re-arms the V3 motors'
watchdog (at twice the value) in the next cycle. The position frames carry no current limit, so a motor in
position mode whose reply shows more than ``max_current`` is switched off and reported. A motor that does
not answer is published as NaN from its first missed reply, named on ``/diagnostics``, and
``missed_replies_limit`` cycles in a row are a failure (motors off, error processing).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import can
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from agh_biped_control.gyems.chain import GyemsChain, MotorConfig
from biped_msgs_py import diagnostics, topics
from biped_msgs_py.buses.gyems_protocol import FrameError
from biped_msgs_py.convert import JointVector, to_joint_state
from biped_msgs_py.driver.driver_node import DriverNode
from biped_msgs_py.driver.watchdog import JointWatchdog
from biped_msgs_py.params import ParamBinding, param
from biped_msgs_py.robots import AGH
from biped_msgs_py.spin import spin_node


@dataclass(frozen=True)
class GyemsDriverConfig:
    """``gyems_driver``'s parameters."""

    interface: str = param("socketcan", "python-can interface: socketcan, slcan, virtual, pcan, ...",
                           read_only=True)
    channel: str = param("can0", "CAN channel (can0, /dev/ttyACM0 for slcan, ...)", read_only=True)
    bitrate: int = param(1_000_000, "CAN bit rate, bit/s", 10_000, 1_000_000, read_only=True)
    interface_options: str = param("", "Extra python-can keyword arguments, key=value separated by commas, "
                                       "e.g. sleep_after_open=0.1 for slcan", read_only=True)
    protocol: str = param("v3", "Motor firmware generation", read_only=True, choices=("v2", "v3"))
    rate: float = param(500.0, "Cycle rate, Hz", 1.0, 2000.0, read_only=True)
    reply_timeout: float = param(0.005, "Timeout of one reply, s", 0.0005, 1.0, read_only=True)
    command_timeout: float = param(0.1, "Watchdog: longest silence of one joint's commands, s", 0.005, 60.0)
    watchdog_action: str = param("torque_off", "What the watchdog does to a joint: motor off (0x80), or hold its "
                                               "present angle (0xA4 at max_velocity; a V3 motor's own watchdog ends "
                                               "it after 2 x command_timeout)", choices=("torque_off", "hold"))
    missed_replies_limit: int = param(25, "Cycles in a row a motor may leave unanswered before the driver fails "
                                          "(motors off, error processing)", 1, 100_000,
                                      read_only=True)
    max_velocity: float = param(2.0, "Speed limit of every position move at the joint, rad/s (a command's own "
                                     "velocities may only lower it)", 0.01, 25.0)
    autostart: bool = param(True, "Configure and activate at start", read_only=True)
    joint_names: tuple[str, ...] = param(list(AGH.joint_names), "Joint of each motor", read_only=True)
    motor_ids: tuple[int, ...] = param(list(AGH.bus_ids), "CAN id (1..32) of each motor", read_only=True)
    gear_ratio: float = param(6.2, "Motor gear ratio (V2 X8 Pro 9:1, V3 X8-Pro-H 6.2:1)", 1.0, 100.0,
                              read_only=True)
    torque_constant: float = param(2.6, "Torque constant at the output shaft, N m/A", 0.01, 20.0, read_only=True)
    belt_ratios: tuple[float, ...] = param([1.0, 1.0, 1.0, 1.0], "Output turns per joint turn (knee belt)",
                                           read_only=True)
    directions: tuple[int, ...] = param(list(AGH.bus_directions), "+1 or -1 per motor (mounting)", read_only=True)
    offsets: tuple[float, ...] = param([0.0, 0.0, 0.0, 0.0], "Joint angle at output angle 0 per motor, rad",
                                       read_only=True)
    max_current: float = param(20.0, "Largest phase current, A: clips torque commands; a position move whose "
                                     "reply shows more is switched off", 0.1, 33.0)

    def motors(self) -> list[MotorConfig]:
        """One :class:`MotorConfig` per joint (raises ``ValueError`` for lists that do not match)."""
        n = len(self.joint_names)
        if not (len(self.motor_ids) == len(self.belt_ratios) == len(self.directions) == len(self.offsets) == n):
            raise ValueError("joint_names, motor_ids, belt_ratios, directions, offsets need the same length")
        unknown = [j for j in self.joint_names if j not in AGH.index]
        if unknown:
            raise ValueError(f"joint_names not in the AGH description: {unknown}")
        return [MotorConfig(j, i, self.gear_ratio, self.torque_constant, b, d, o) for j, i, b, d, o in zip(
            self.joint_names, self.motor_ids, self.belt_ratios, self.directions, self.offsets, strict=True)]

    def __post_init__(self) -> None:
        self.motors()


class GyemsDriver(DriverNode):
    """Wires :class:`~agh_biped_control.gyems.chain.GyemsChain` to ROS, failing safe."""

    BUS_ERRORS = (can.CanError, OSError)

    def __init__(self, bus_factory=None, **kwargs) -> None:
        super().__init__("gyems_driver", **kwargs)
        self.params = ParamBinding(self, GyemsDriverConfig, on_change=self._on_config)
        p = self.params.config
        self.configs = p.motors()
        self.bus_factory = bus_factory or self._open_bus
        self.watchdog = JointWatchdog(p.command_timeout)
        self.missed_limit = p.missed_replies_limit
        self.chain: GyemsChain | None = None
        self.present: list[str] = []
        self.pending: dict[str, tuple[str, float, float]] = {}  # fresh commands not yet sent, per joint
        self.mode: dict[str, str] = {}  # what each motor was last told: off, effort, position
        self._rearm = False
        self.counts["motor_timeouts"] = 0
        self.counts["current_limit_trips"] = 0
        self._rr = 0
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, topics.STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.STATE_QOS)
        self.create_command_subscription(JointTrajectory, topics.JOINT_COMMANDS, self._on_command, topics.STATE_QOS)
        self.create_steady_timer(1.0 / p.rate, self.tick)
        self.create_steady_timer(1.0, self._diagnostics)
        self.autostart(p.autostart)

    @property
    def cfg(self) -> GyemsDriverConfig:
        """The parameters in effect."""
        return self.params.config

    def _on_config(self, old: GyemsDriverConfig, new: GyemsDriverConfig) -> None:
        self.watchdog.timeout = new.command_timeout  # the present silence is measured against it from now
        self._rearm = new.command_timeout != old.command_timeout  # the motors' own watchdog, next cycle

    def _open_bus(self):
        options = {k.strip(): yaml.safe_load(v) for k, v in
                   (item.split("=", 1) for item in self.cfg.interface_options.split(",") if "=" in item)}
        return can.Bus(interface=self.cfg.interface, channel=self.cfg.channel, bitrate=self.cfg.bitrate, **options)

    # --- driver hooks (DriverNode wires them to the lifecycle and fails safe) -------------------
    def open_device(self) -> None:
        """Open the interface and read every motor's status; missing ones are reported by id and left out."""
        self.chain = GyemsChain(self.bus_factory(), self.cfg.protocol, self.configs, timeout=self.cfg.reply_timeout)
        missing = self.chain.probe()
        self.present = [c.joint for c in self.configs if c.joint not in missing]
        if missing:
            ids = [c.motor_id for c in self.configs if c.joint in missing]
            self.fault = f"motors not answering: ids {ids} ({', '.join(missing)})"
            self.get_logger().error(self.fault)

    def start_device(self) -> None:
        """Read absolute angles (fresh); arm the V3 motor watchdog at twice the command timeout, and ours."""
        self.chain.start(self.present, self._motor_watchdog_ms())
        self.watchdog.arm(self.present, time.monotonic())

    def _motor_watchdog_ms(self) -> int:
        return round(2000 * self.cfg.command_timeout) if self.cfg.protocol == "v3" else 0

    def clear_commands(self) -> None:
        """Forget every command not yet sent; nothing is watched until the next activation."""
        self.pending.clear()
        self.watchdog.disarm()

    def stop_actuators(self) -> None:
        """Motors off (see :meth:`_off`)."""
        self._off()

    def close_device(self) -> None:
        """Shut the bus down."""
        if self.chain is not None:
            try:
                self.chain.bus.shutdown()
            except Exception:  # noqa: BLE001
                pass
            self.chain = None

    def _off(self, joints: list[str] | None = None) -> None:
        """Motors off (``joints``, default every present one).

        A motor that does not confirm gets a second try and is reported.
        """
        if self.chain is None:
            return
        joints = list(self.present) if joints is None else joints
        for joint in joints:
            self.mode[joint] = "off"
        try:
            failed = self.chain.off(joints)
            failed = self.chain.off(failed) if failed else []
        except Exception:  # noqa: BLE001 - best effort while failing safe
            failed = list(joints)
        for joint in failed:
            self.chain.state[joint].timeouts += 1
            self.counts["motor_timeouts"] += 1
        if failed:
            note = f"motor off not confirmed: {', '.join(failed)}"
            self.get_logger().error(note, throttle_duration_sec=1.0)
            # the reason the motors were switched off (a lost port, ...) stays first
            if not self.fault.startswith(self.SEVERE):
                self.fault = note
            elif note not in self.fault:
                self.fault = f"{self.fault}; {note}"

    # --- ROS callbacks ---------------------------------------------------------------------------
    def _on_command(self, msg: JointTrajectory) -> None:
        cmd = self.accept_command(msg, AGH, self.present)
        if cmd is None:
            return
        for i, name in enumerate(cmd.names):
            if cmd.effort is not None:
                self.pending[name] = ("effort", float(cmd.effort[i]), 0.0)
            else:
                speed = self.cfg.max_velocity if cmd.velocity is None else min(float(cmd.velocity[i]),
                                                                                self.cfg.max_velocity)
                self.pending[name] = ("position", float(cmd.position[i]), speed)
        self.watchdog.feed(cmd.names, time.monotonic())

    def _watchdog(self) -> None:
        expired = self.watchdog.check(time.monotonic())
        if not expired:
            return
        self.counts["watchdog_trips"] += len(expired)
        for joint in expired:
            self.pending.pop(joint, None)
        hold = self.cfg.watchdog_action == "hold"
        held = [j for j in expired if hold and math.isfinite(self.chain.state[j].position)]
        for joint in held:  # served by the motor's own position loop, at the speed limit
            self.pending[joint] = ("position", self.chain.state[joint].position, self.cfg.max_velocity)
        off = [j for j in expired if j not in held]
        if off:
            self._off(off)
        self.get_logger().warning(f"no command for {self.watchdog.timeout:g} s: {', '.join(expired)} "
                                  f"{'held' if held else 'off'}")

    def _stale(self, joint: str) -> None:
        """No (valid) reply: the joint is NaN until the next one; too many in a row is a failure."""
        st = self.chain.state[joint]
        st.timeouts += 1
        st.position = st.velocity = st.effort = math.nan
        self.counts["motor_timeouts"] += 1
        self.reply_missed(joint)

    def _check_current(self, joint: str) -> None:
        st = self.chain.state[joint]
        if self.mode.get(joint) == "position" and abs(st.effort) > self._effort_limit(joint):
            self.counts["current_limit_trips"] += 1
            self._off([joint])
            self.get_logger().error(f"{joint}: position move above max_current {self.cfg.max_current:g} A: motor "
                                    "off until its next command", throttle_duration_sec=1.0)

    def _effort_limit(self, joint: str) -> float:
        m = self.chain.motors[joint]
        return self.cfg.max_current * m.torque_constant * m.belt_ratio

    def cycle(self) -> None:
        """Watchdog, each fresh command once (a read for the other motors), one status read, /joint_states."""
        if self.chain is None:
            return
        self._watchdog()
        if self._rearm:
            try:
                self.chain.arm_watchdog(self.present, self._motor_watchdog_ms())
                self._rearm = False
            except (TimeoutError, FrameError):
                self.counts["motor_timeouts"] += 1  # tried again next cycle
        for joint in self.present:
            kind, value, speed = self.pending.get(joint, ("read", 0.0, 0.0))
            try:
                if kind == "effort":
                    self.chain.command_effort(joint, value, self.cfg.max_current)
                elif kind == "position":
                    self.chain.command_position(joint, value, speed)
                else:
                    self.chain.read(joint)
                self.pending.pop(joint, None)  # sent: the motor keeps it until the next command
                if kind != "read":
                    self.mode[joint] = kind
                self.reply_seen(joint)
                self._check_current(joint)
            except (TimeoutError, FrameError):
                self._stale(joint)
            except self.BUS_ERRORS as exc:
                self.bus_failed(exc)
                return
            if self.failed:
                return
        if self.present:
            joint = self.present[self._rr % len(self.present)]
            self._rr += 1
            try:
                self.chain.read_status(joint)
            except (TimeoutError, FrameError):
                self.chain.state[joint].timeouts += 1
            except self.BUS_ERRORS as exc:
                self.bus_failed(exc)
                return
        self.counts["cycles"] += 1
        st = self.chain.state
        vec = JointVector(tuple(self.present), [st[j].position for j in self.present],
                          [st[j].velocity for j in self.present], [st[j].effort for j in self.present])
        self.pub_js.publish(to_joint_state(vec, self.get_clock().now().to_msg()))

    def _diagnostics(self) -> None:
        statuses = []
        for c in self.configs:
            s = self.chain.state[c.joint] if self.chain else None
            missing = c.joint not in self.present
            silent = self.missed.get(c.joint, 0)
            errors = list(s.status.errors) if s and s.status else []
            level = diagnostics.ERROR if missing or silent or errors else \
                diagnostics.WARN if s and s.timeouts else diagnostics.OK
            msg = "not answering" if missing else f"not answering ({silent} cycles in a row)" if silent else \
                ", ".join(errors) or "ok"
            statuses.append(diagnostics.status(
                f"gyems_driver: {c.joint}", level, msg,
                {"motor_id": c.motor_id, "temperature_c": s.temperature if s else float("nan"),
                 "voltage_v": s.status.voltage if s and s.status else float("nan"), "errors": ",".join(errors),
                 "timeouts": s.timeouts if s else 0}, hardware_id=f"x8pro/{c.motor_id}"))
        bus = dict(self.chain.stats) if self.chain else {}
        silent = self.silent()
        level = self.driver_level(self.chain is not None,
                                  bool(self.counts["refused"] or self.watchdog.tripped or silent))
        statuses.append(diagnostics.status("gyems_driver", level, self.fault or "ok",
                                           {**self.counts, **bus, "active": self.active, "state": self.lifecycle_state,
                                            "watchdog_tripped": ",".join(sorted(self.watchdog.tripped)),
                                            "silent": ",".join(silent)},
                                           hardware_id=f"{self.cfg.interface}:{self.cfg.channel}"))
        self.pub_diag.publish(diagnostics.diagnostic_array(self.get_clock().now().to_msg(), *statuses))


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    spin_node(GyemsDriver, args)


if __name__ == "__main__":
    main()
