"""Node ``dynamixel_driver``: AX-12A servos on a Protocol 1.0 bus behind ``/joint_commands`` and ``/joint_states``.

Lifecycle node: configure opens the port, pings every servo (a missing servo is reported by id and
left out) and disables torque on all; activate disables torque, reads every servo afresh, makes each goal
the position just read and enables torque on the servos that answered (one that cannot be read is left
with its torque off, reported, and not driven until the next activation); deactivate disables torque,
forgetting every command and state; shutdown (and SIGINT/SIGTERM) disables torque and closes the port.
With ``autostart`` (default) it configures and activates itself.

The bus is driven one transaction at a time, from a wall-clock timer (:data:`BUS_TICK_S`), so a command is
never kept waiting behind a whole pass of reads: a fresh command goes out as one SYNC_WRITE (goal position +
moving speed) at the next transaction, then the reads go on. A pass, started at most ``rate`` times a second,
is one READ per servo and one health READ (round robin) and ends with ``/joint_states``. A Protocol 1.0 bus of
12 AX-12A reads about 55-75 passes a second (each READ waits for the USB adapter's 1 ms latency timer); a gait
at 50 Hz still has every one of its commands written within a READ (~1.5 ms), where a pass that wrote first and
then read everything wrote at most one command per pass and merged the rest. ``/diagnostics`` at 1 Hz with
each servo's voltage, temperature, error bits and timeouts. Watchdog, per joint and on a steady clock
(armed at activation): a joint without a fresh command for ``command_timeout`` holds its present position or
loses torque (``watchdog_action``), whatever the other joints get. A servo whose READ goes unanswered is
published as NaN from that pass on, named on ``/diagnostics``, and ``missed_replies_limit`` passes in a row
are a failure (torque off, error processing). ``~/recover`` (Trigger) only clears an overload or heat
shutdown (rewrites the torque limit with torque off); torque comes back only through an activation.
``~/relax`` (SetBool, while active): ``true`` switches every servo's torque off and keeps reading them (states,
temperatures: servos cool, as when an operator carries the robot between trials), commands are dropped
(counted, ``dropped_while_relaxed``) and the watchdog rests; ``false`` brings torque back as an activation does,
every goal the position read afresh.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from bioloid_gait.dynamixel.bus import DxlError, DynamixelBus
from bioloid_gait.dynamixel.chain import DynamixelChain, ServoMap, ServoState
from bioloid_gait.dynamixel.transport import SerialTransport, TransportError
from biped_msgs_py import diagnostics, topics
from biped_msgs_py.convert import JointVector, to_joint_state
from biped_msgs_py.driver.driver_node import DriverNode
from biped_msgs_py.driver.watchdog import JointWatchdog
from biped_msgs_py.params import ParamBinding, param
from biped_msgs_py.robots import BIOLOID
from biped_msgs_py.spin import spin_node

_DEFAULT = ServoMap(BIOLOID.joint_names, BIOLOID.bus_ids, (0.0,) * 12, BIOLOID.bus_directions)
SHUTDOWN_ERRORS = {"overload", "overheating"}
BUS_TICK_S = 0.001  # wall-clock period of the bus timer: one transaction per tick (a READ takes longer)
HEALTH = "<health>"  # the health READ's place in a pass


@dataclass(frozen=True)
class DynamixelDriverConfig:
    """``dynamixel_driver``'s parameters."""

    port: str = param("/dev/ttyUSB0", "Serial port of the bus adapter", read_only=True)
    baud_rate: int = param(1_000_000, "Bus speed in bit/s", 9600, 3_000_000, read_only=True)
    rate: float = param(100.0, "Read passes (every servo's state, then /joint_states) per second at most, Hz; "
                               "commands are written as they come", 1.0, 500.0, read_only=True)
    read_timeout: float = param(0.01, "Timeout of one status packet in s", 0.001, 1.0, read_only=True)
    status_return_level: int = param(1, "The servos' status return level (0, 1, 2)", 0, 2, read_only=True)
    command_timeout: float = param(0.5, "Watchdog: longest silence of one joint's commands in s", 0.01, 60.0)
    missed_replies_limit: int = param(25, "Passes in a row a servo may leave unanswered before the driver fails "
                                          "(torque off, error processing)", 1, 10_000,
                                      read_only=True)
    watchdog_action: str = param("hold", "What the watchdog does", choices=("hold", "torque_off"))
    autostart: bool = param(True, "Configure and activate at start (no lifecycle CLI needed)", read_only=True)
    compliance_margin: int = param(1, "AX-12A compliance margin written to every servo at configure, position units "
                                      "of 0.29 deg (registers 26/27; sim_bridge takes the same)", 0, 255,
                                   read_only=True)
    compliance_slope: int = param(32, "AX-12A compliance slope written at configure (registers 28/29; acts in "
                                      "power-of-two steps: 25 acts as 16)", 0, 254, read_only=True)
    punch: int = param(32, "AX-12A punch written at configure, minimum drive in 1/1023 of the maximum torque "
                           "(register 48)", 32, 1023, read_only=True)
    joint_names: tuple[str, ...] = param(list(_DEFAULT.joint_names), "Joint of each servo", read_only=True)
    servo_ids: tuple[int, ...] = param(list(_DEFAULT.ids), "Bus id of each servo", read_only=True)
    offsets: tuple[float, ...] = param(list(_DEFAULT.offsets), "Joint angle at position 512 for each servo, rad",
                                       read_only=True)
    directions: tuple[int, ...] = param(list(_DEFAULT.directions), "+1 or -1 per servo (mounting)", read_only=True)

    def servo_map(self) -> ServoMap:
        """The joints' servos (raises ``ValueError`` for lists that do not match or joints the robot lacks)."""
        m = ServoMap(self.joint_names, self.servo_ids, self.offsets, self.directions)
        unknown = [n for n in m.joint_names if n not in BIOLOID.index]
        if unknown:
            raise ValueError(f"joint_names not in the Bioloid description: {unknown}")
        return m

    def __post_init__(self) -> None:
        self.servo_map()


class DynamixelDriver(DriverNode):
    """Wires :class:`~bioloid_gait.dynamixel.chain.DynamixelChain` to ROS, failing safe."""

    BUS_ERRORS = (TransportError,)

    def __init__(self, transport_factory=None, **kwargs) -> None:
        super().__init__("dynamixel_driver", **kwargs)
        self.params = ParamBinding(self, DynamixelDriverConfig, on_change=self._on_config)
        p = self.params.config
        self.servo_map = p.servo_map()
        self.transport_factory = transport_factory or (lambda: SerialTransport(p.port, p.baud_rate))
        self.watchdog = JointWatchdog(p.command_timeout)
        self.missed_limit = p.missed_replies_limit
        self.chain: DynamixelChain | None = None
        self.present: list[str] = []  # servos that answered at configure (read every pass)
        self.driven: list[str] = []  # servos read at activation, torque on: the ones commands may name
        self.pending: dict[str, tuple[float, float]] = {}
        self.watchdog_torque_off: set[str] = set()  # joints whose torque the watchdog switched off
        self.states: dict[str, ServoState] = {}
        self.health: dict[str, dict] = {n: {"timeouts": 0, "errors": (), "error_counts": Counter()}
                                        for n in self.servo_map.joint_names}
        self._health_rr = 0
        self._to_read: list[str] = []  # what is left of the present pass
        self._next_pass = 0.0  # monotonic s: when the next pass may start
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES, topics.STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, topics.STATE_QOS)
        self.create_command_subscription(JointTrajectory, topics.JOINT_COMMANDS, self._on_command, topics.STATE_QOS)
        self.create_service(Trigger, "~/recover", self._on_recover)
        self.relaxed = False  # torque off on every servo by ~/relax, the driver active and reading
        self.counts["dropped_while_relaxed"] = 0
        self.create_service(SetBool, "~/relax", self._on_relax)
        self.create_steady_timer(BUS_TICK_S, self.tick)
        self.create_steady_timer(1.0, self._diagnostics)
        self.autostart(p.autostart)

    @property
    def cfg(self) -> DynamixelDriverConfig:
        """The parameters in effect."""
        return self.params.config

    def _on_config(self, old: DynamixelDriverConfig, new: DynamixelDriverConfig) -> None:
        self.watchdog.timeout = new.command_timeout  # the present silence is measured against it from now

    # --- driver hooks (DriverNode wires them to the lifecycle and fails safe) -------------------
    def open_device(self) -> None:
        """Open the port and ping every servo; missing ones are reported by id and left out."""
        bus = DynamixelBus(self.transport_factory(), timeout=self.cfg.read_timeout,
                           status_return_level=self.cfg.status_return_level)
        self.chain = DynamixelChain(bus, self.servo_map)
        missing = set(self.chain.probe())
        self.present = [n for n, i in zip(self.servo_map.joint_names, self.servo_map.ids, strict=True)
                        if i not in missing]
        if missing:
            self.fault = f"servos not answering: {sorted(missing)}"
            self.get_logger().error(self.fault)
        cfg = self.cfg  # the same servo settings the simulated robot walks with
        self.chain.set_compliance(cfg.compliance_margin, cfg.compliance_slope, cfg.punch,
                                  [i for i in self.servo_map.ids if i not in missing])
        self.get_logger().info(f"{len(self.present)} of {len(self.servo_map.ids)} servos on {self.cfg.port}")

    def start_device(self) -> None:
        """Read every servo afresh; goals = the positions just read, torque on for those; the rest stay limp."""
        for _ in range(3):  # one lost status packet must not leave a servo limp for the whole session
            self._read_all([n for n in self.present if n not in self.states])
        self.driven = [n for n in self.present if n in self.states]
        unread = [n for n in self.present if n not in self.states]
        if unread:
            self.fault = f"not read at activation, torque left off: {', '.join(unread)}"
            self.get_logger().error(self.fault)
        self.chain.hold_present({n: self.states[n] for n in self.driven})
        self.chain.set_torque(True, self._ids(self.driven))
        self.watchdog.arm(self.driven, self._now())
        self.watchdog_torque_off = set()

    def _ids(self, names) -> list[int]:
        return [self.servo_map.ids[self.chain.index[n]] for n in names]

    def clear_commands(self) -> None:
        """Forget the goals not yet written and every state read before (the next pass starts afresh)."""
        self.pending.clear()
        self.states.clear()
        self.driven = []
        self.watchdog.disarm()
        self._to_read = []
        self.relaxed = False

    def stop_actuators(self) -> None:
        """Torque off on every servo (one SYNC_WRITE); best effort."""
        if self.chain is not None:
            try:
                self.chain.set_torque(False)
            except (TransportError, OSError):
                pass

    def close_device(self) -> None:
        """Close the port."""
        if self.chain is not None:
            self.chain.bus.transport.close()
            self.chain = None

    def _read_all(self, names: list[str] | None = None) -> None:
        for name in self.present if names is None else names:
            try:
                s = self.chain.read_state(name)
            except (TimeoutError, DxlError) as exc:
                self.health[name]["timeouts"] += 1
                self.health[name]["last_error"] = str(exc)
                self.states.pop(name, None)  # never shown as fresh: NaN from this pass on
                if self.active:
                    self.reply_missed(name)
                continue
            self.reply_seen(name)
            self.states[name] = s
            self._note_errors(name, s.errors)
            if SHUTDOWN_ERRORS & set(s.errors) and not self.health[name].get("shutdown"):
                self.health[name]["shutdown"] = True
                self.get_logger().error(f"{name}: {', '.join(s.errors)} shutdown: torque limit zeroed; "
                                        "call ~/recover when safe")

    def _note_errors(self, name: str, errors: tuple[str, ...]) -> None:
        self.health[name]["errors"] = errors
        self.health[name]["error_counts"].update(errors)

    # --- ROS callbacks ---------------------------------------------------------------------------
    def _now(self) -> float:
        return time.monotonic()

    def _on_command(self, msg: JointTrajectory) -> None:
        if self.relaxed and self.active:
            self.counts["dropped_while_relaxed"] += 1
            return
        cmd = self.accept_command(msg, BIOLOID, self.driven, positions_only=True)
        if cmd is None:
            return
        speeds = cmd.velocity if cmd.velocity is not None else \
            [BIOLOID.velocity_limit[BIOLOID.index[n]] for n in cmd.names]
        for name, q, v in zip(cmd.names, cmd.position, speeds, strict=True):
            self.pending[name] = (float(q), float(v))
        self.watchdog.feed(cmd.names, self._now())
        back = [n for n in cmd.names if n in self.watchdog_torque_off]
        if back:  # the watchdog switched these off: a fresh command brings them back, from where they are
            held = {n: self.states[n] for n in back if n in self.states}
            if self.guard(lambda: self.chain.hold_present(held)) and \
                    self.guard(lambda: self.chain.set_torque(True, self._ids(back))):
                self.watchdog_torque_off -= set(back)

    def cycle(self) -> None:
        """One bus transaction: the watchdog, then a pending command's SYNC_WRITE or the pass's next READ.

        The READ that ends a pass also publishes ``/joint_states``; the next pass starts ``1 / rate`` s after the
        previous one did (at once if the bus is slower than that).
        """
        if self.chain is None:
            return
        now = self._now()
        expired = self.watchdog.check(now)
        if expired:
            self.counts["watchdog_trips"] += len(expired)
            for n in expired:
                self.pending.pop(n, None)
            if self.cfg.watchdog_action == "torque_off":
                if self.guard(lambda: self.chain.set_torque(False, self._ids(expired))):
                    self.watchdog_torque_off |= set(expired)
            else:
                self.guard(lambda: self.chain.hold_present({n: self.states[n] for n in expired if n in self.states}))
            self.get_logger().warning(f"no command for {self.watchdog.timeout:g} s: {self.cfg.watchdog_action} "
                                      f"({', '.join(expired)})")
        if self.pending:
            goals, self.pending = self.pending, {}
            self.guard(lambda: self.chain.write_goals(goals))
            return
        if not self._to_read:
            if now < self._next_pass or not self.present:
                return
            self._next_pass = max(self._next_pass + 1.0 / self.cfg.rate, now)
            self._to_read = [*self.present, HEALTH]
        name = self._to_read.pop(0)
        if name == HEALTH:
            if not self.guard(self._read_health):
                return
        elif not self.guard(lambda: self._read_all([name])):
            return
        if not self._to_read:
            self._publish_states()

    def run_pass(self) -> None:
        """Transactions until the present pass (or the next one) has published its states, or the driver stops."""
        done = self.counts["cycles"]
        self._next_pass = min(self._next_pass, self._now())
        while self.active and self.chain is not None and self.present and self.counts["cycles"] == done:
            self.cycle()

    def _read_health(self) -> None:
        name = self.present[self._health_rr % len(self.present)]
        self._health_rr += 1
        try:
            volts, temp, errors = self.chain.read_health(name)
            self.health[name].update(voltage=volts, temperature=temp)
            self._note_errors(name, errors)
        except (TimeoutError, DxlError):
            self.health[name]["timeouts"] += 1

    def _publish_states(self) -> None:
        """Every present servo; one whose last READ went unanswered is NaN (stale, never shown as fresh)."""
        self.counts["cycles"] += 1
        nan = ServoState(math.nan, math.nan, math.nan, ())
        st = [self.states.get(n, nan) for n in self.present]
        vec = JointVector(tuple(self.present), [s.position for s in st], [s.velocity for s in st],
                          [s.effort for s in st])
        self.pub_js.publish(to_joint_state(vec, self.get_clock().now().to_msg()))

    def _on_relax(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        """Torque off on every servo, reads going on (``true``); torque back as at activation (``false``)."""
        if not self.active or self.chain is None:
            resp.success, resp.message = False, f"not active ({self.lifecycle_state})"
            return resp
        if req.data:
            self.pending.clear()
            self.watchdog.disarm()
            self.relaxed = True
            resp.success = self.guard(lambda: self.chain.set_torque(False))
            resp.message = "relaxed: torque off on every servo, still reading them" if resp.success else self.fault
        elif self.relaxed:
            self.states.clear()  # every goal from a fresh read, as at activation
            resp.success = self.guard(self.start_device)
            self.relaxed = not resp.success
            resp.message = f"torque on: {len(self.driven)} servos at the positions just read" if resp.success \
                else self.fault
        else:
            resp.success, resp.message = True, "not relaxed"
        return resp

    def _on_recover(self, _req, resp: Trigger.Response) -> Trigger.Response:
        """Clear overload / heat shutdowns: torque off on the servo, its torque limit rewritten. Never drives.

        A servo recovered while the driver is active stays limp (not driven) until the next activation, which
        makes its goal its present position before torque comes back.
        """
        if self.chain is None:
            resp.success, resp.message = False, "not configured"
            return resp
        done, failed = [], []
        for name in self.present:
            if self.health[name].get("shutdown") or SHUTDOWN_ERRORS & set(self.health[name]["errors"]):
                try:
                    self.chain.recover(name)
                except (TimeoutError, DxlError, *self.BUS_ERRORS) as exc:
                    failed.append(f"{name} ({exc})")
                    continue
                self.health[name]["shutdown"] = False
                done.append(name)
                if name in self.driven:
                    self.driven.remove(name)
                    self.watchdog.last.pop(name, None)
        resp.success = not failed
        resp.message = (f"shutdown cleared on {done or 'no servo (none shut down)'}, torque off"
                        + ("; activate the driver to drive them again" if done else "")
                        + (f"; failed: {', '.join(failed)}" if failed else ""))
        return resp

    def _diagnostics(self) -> None:
        statuses = []
        for name, i in zip(self.servo_map.joint_names, self.servo_map.ids, strict=True):
            h = self.health[name]
            missing = name not in self.present
            silent = self.missed.get(name, 0)
            limp = self.active and not missing and name not in self.driven and not self.relaxed
            errs = list(h["errors"])
            level = diagnostics.ERROR if missing or silent or SHUTDOWN_ERRORS & set(errs) else \
                diagnostics.WARN if errs or h["timeouts"] or limp else diagnostics.OK
            msg = "not answering" if missing else f"not answering ({silent} passes in a row)" if silent else \
                ", ".join(errs) or ("not driven: torque off until the next activation" if limp else
                                    f"{h['timeouts']} timeouts" if h["timeouts"] else "ok")
            statuses.append(diagnostics.status(
                f"dynamixel_driver: {name}", level, msg,
                {"id": i, "voltage_v": h.get("voltage", float("nan")),
                 "temperature_c": h.get("temperature", float("nan")), "errors": ",".join(errs),
                 "error_counts": ",".join(f"{k}={v}" for k, v in sorted(h["error_counts"].items())),
                 "timeouts": h["timeouts"], "last_error": h.get("last_error", "")},
                hardware_id=f"ax12a/{i}"))
        bus = self.chain.bus.stats.as_dict(self.chain.bus.parser) if self.chain else {}
        silent = self.silent()
        level = self.driver_level(self.chain is not None,
                                  bool(self.counts["refused"] or self.watchdog.tripped or silent))
        statuses.append(diagnostics.status("dynamixel_driver", level, self.fault or "ok",
                                           {**self.counts, **bus, "active": self.active, "relaxed": self.relaxed,
                                            "state": self.lifecycle_state,
                                            "watchdog_tripped": ",".join(sorted(self.watchdog.tripped)),
                                            "silent": ",".join(silent), "driven": ",".join(self.driven)},
                                           hardware_id=self.cfg.port))
        self.pub_diag.publish(diagnostics.diagnostic_array(self.get_clock().now().to_msg(), *statuses))


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    spin_node(DynamixelDriver, args)


if __name__ == "__main__":
    main()
