"""Node ``fnac_optimizer``: FNAC over the ROS graph, trial by trial, with the trial log on disk.

For each trial it sets the nine gait parameters on ``gait_generator`` through its parameter service,
starts a trial on ``course_referee`` (``~/start_trial``), waits for ``/trial_result``, and updates the
policy (the loop of :mod:`bioloid_gait.fnac.trial_loop`, in a worker thread so the executor keeps serving the
service responses and results). Publishes ``/fnac/policy`` (std_msgs/Float64MultiArray: the nine
means then the nine standard deviations, SI units), ``/fnac/best`` (the best nine parameters then the
travel time in s) and ``/fnac/progress`` (std_msgs/String, one JSON object per trial). At the end it
writes the best parameters as a ``gait_generator`` YAML. A restart with the same ``log_path`` resumes.

Each ``/trial_result`` is matched to the trial this node started: the referee answers ``~/start_trial``
with the trial's number (``starting trial N``) and puts it in the result (value ``trial``); a result of any
other trial (a late one, another client's) is ignored and counted. Stopping mid-trial logs nothing for the
unfinished trial. An answer to ``~/start_trial`` can be lost (Fast DDS drops a response whose client it has
not matched yet, ros2/rmw_fastrtps#390): without one within ``START_RESEND_S`` the request is sent again, and
the referee's refusal of it, ``trial N is running`` (or pausing, resetting, arming), names the trial the first
request started (another client starting a trial in those seconds would be taken for it).

Before each trial the servos may rest (:mod:`bioloid_gait.fnac.cool_down`): when one that ``/diagnostics``
reports (``temperature_c``) is hotter than ``cool_down_above``, the node switches the driver's torque off
(``driver_node``'s ``~/relax``; the driver keeps reading), waits until every servo is at or below
``cool_down_to``, brings the torque back and only then starts the trial; each rest is logged and counted in
``/fnac/progress`` (``rests``, ``rest_s``).
"""

from __future__ import annotations

import json
import math
import re
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.srv import SetParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool, Trigger

from bioloid_gait.course.judge import TrialResult
from bioloid_gait.fnac.cool_down import CoolDown
from bioloid_gait.fnac.trial_loop import FnacLoop, best_yaml
from bioloid_gait.gait.sinusoid import GaitParams
from biped_msgs_py import topics
from biped_msgs_py.diagnostics import values_of
from biped_msgs_py.durable import write_atomic
from biped_msgs_py.params import ParamBinding, param
from biped_msgs_py.resources import resolve_path
from biped_msgs_py.spin import spin_node

FLAGS = ("completed", "fell", "left_lane", "timed_out")


def parse_result(msg: DiagnosticStatus) -> tuple[int, TrialResult]:
    """The trial number and result of a ``/trial_result``; ``ValueError`` (the reason) for a malformed one."""
    v = values_of(msg)
    missing = [k for k in ("trial", "travel_time_s", "distance_m", *FLAGS) if k not in v]
    if missing:
        raise ValueError(f"missing {missing}")
    try:
        trial_f, travel, distance = float(v["trial"]), float(v["travel_time_s"]), float(v["distance_m"])
    except ValueError:
        raise ValueError("trial, travel_time_s and distance_m must be numbers") from None
    if not (math.isfinite(trial_f) and trial_f == int(trial_f) and trial_f >= 0):
        raise ValueError(f"trial {v['trial']!r} is not a trial number")
    if not (math.isfinite(travel) and travel >= 0 and math.isfinite(distance)):
        raise ValueError(f"travel_time_s {v['travel_time_s']!r} / distance_m {v['distance_m']!r} not finite")
    if any(v[k] not in ("True", "False") for k in FLAGS):
        raise ValueError(f"flags {[v[k] for k in FLAGS]} must be True or False")
    return int(trial_f), TrialResult(travel, distance_m=distance, **{k: v[k] == "True" for k in FLAGS})


@dataclass(frozen=True)
class FnacOptimizerConfig:
    """``fnac_optimizer``'s parameters."""

    trials: int = param(200, "Trials in all (a resumed log counts)", 1, 100000, read_only=True)
    log_path: str = param("fnac_trials.jsonl", "Trial log (JSON lines); an existing one is resumed", read_only=True)
    output_yaml: str = param("", "Best parameters as YAML (default: best.yaml next to the log)", read_only=True)
    start: str = param("package://bioloid_gait/config/hand_tuned.yaml",
                       "gait_generator YAML the initial policy is centred on ('': the centre of the box)",
                       read_only=True)
    warm_trials: int = param(20, "Initial exploration trials before the first update", 1, 10000, read_only=True)
    seed: int = param(0, "Seed of the sampling", 0, 2**31 - 1, read_only=True)
    trial_timeout: float = param(300.0, "Longest wait for one trial result, wall s", 1.0, 36000.0)
    exit_when_done: bool = param(False, "Exit after the last trial")
    gait_node: str = param("/gait_generator", "Node whose gait parameters are set", read_only=True)
    referee_node: str = param("/course_referee", "Node that runs the trials", read_only=True)
    cool_down_above: float = param(60.0, "Before a trial, a servo hotter than this on /diagnostics makes the robot "
                                         "rest first, degC (0: never; AX-12A shut down at 70)", 0.0, 150.0,
                                   read_only=True)
    cool_down_to: float = param(50.0, "A rest lasts until every servo is at or below this, degC", 0.0, 150.0,
                                read_only=True)
    driver_node: str = param("/dynamixel_driver", "Driver whose ~/relax takes the torque off during a rest "
                                                  "('': rest with the torque on)", read_only=True)

    def __post_init__(self) -> None:
        CoolDown(self.cool_down_above, self.cool_down_to)  # raises ValueError for thresholds the wrong way round


FRESH_TEMPS_S = 2.5  # before a trial, how long the rest decision waits for a reading newer than the last trial
START_RESEND_S = 2.0  # a start_trial answer not back by then is taken as lost, and the request sent again


class TrialCancelledError(Exception):
    """The node is stopping: the trial in flight is not logged."""


def started_trial(message: str) -> int:
    """The trial number in the referee's answer to ``~/start_trial`` (``starting trial N``)."""
    m = re.search(r"trial (\d+)", message)
    if m is None:
        raise RuntimeError(f"the referee did not say which trial it started: {message!r}")
    return int(m.group(1))


def busy_trial(message: str) -> int | None:
    """The trial a referee's refusal says is under way (``trial N is running``), or ``None``."""
    m = re.fullmatch(r"trial (\d+) is (pausing|resetting|arming|running)", message)
    return int(m.group(1)) if m else None


class FnacOptimizer(Node):
    """Runs :class:`~bioloid_gait.fnac.trial_loop.FnacLoop` with trials on the graph."""

    def __init__(self, **kwargs) -> None:
        super().__init__("fnac_optimizer", **kwargs)
        self.params = ParamBinding(self, FnacOptimizerConfig)
        p = self.params.config
        group = ReentrantCallbackGroup()
        self.set_params = self.create_client(SetParameters, f"{p.gait_node}/set_parameters", callback_group=group)
        self.start_trial = self.create_client(Trigger, f"{p.referee_node}/start_trial", callback_group=group)
        self.create_subscription(DiagnosticStatus, topics.TRIAL_RESULT, self._on_result, topics.STATE_QOS,
                                 callback_group=group)
        self.pub_policy = self.create_publisher(Float64MultiArray, "/fnac/policy", topics.STATE_QOS)
        self.pub_best = self.create_publisher(Float64MultiArray, "/fnac/best", topics.STATE_QOS)
        self.pub_progress = self.create_publisher(String, "/fnac/progress", topics.STATE_QOS)
        self.cool = CoolDown(p.cool_down_above, p.cool_down_to)
        self.rests, self.rest_s = 0, 0.0
        self._temps_at: float | None = None  # monotonic s of the latest temperature reading
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics, 50, callback_group=group)
        self.relax = self.create_client(SetBool, f"{p.driver_node}/relax", callback_group=group) \
            if p.driver_node else None
        self._result: DiagnosticStatus | None = None
        self._result_ready = threading.Event()
        self._lock = threading.Lock()
        self._expected: int | None = None  # the referee's number of the trial in flight
        self._early: dict[int, DiagnosticStatus] = {}  # results that came before the referee's answer
        self.unmatched = self.refused_results = 0
        start = None
        if p.start:
            doc = yaml.safe_load(resolve_path(p.start).read_text())
            start = GaitParams(**doc["gait_generator"]["ros__parameters"])
        self.log_path = Path(p.log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self.loop = FnacLoop(self.evaluate, self.log_path, start=start, warm_trials=p.warm_trials, seed=p.seed,
                             log=self.get_logger().warning)
        self._stop = threading.Event()
        self.worker = threading.Thread(target=self._work, daemon=True)
        self.worker.start()

    @property
    def cfg(self) -> FnacOptimizerConfig:
        """The parameters in effect."""
        return self.params.config

    def _wait_event(self, event: threading.Event) -> bool:
        """Wait for ``event`` up to ``trial_timeout``, read afresh as it goes (a new value counts at once)."""
        start = time.monotonic()
        while not event.wait(0.05):
            if self._stop.is_set() or time.monotonic() - start > self.cfg.trial_timeout:
                return event.is_set()
        return True

    @staticmethod
    def _answer_within(client, request, seconds: float):
        """``client``'s answer to ``request`` if it comes within ``seconds``, else ``None`` (the request withdrawn)."""
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if done.wait(seconds) and future.result() is not None:
            return future.result()
        client.remove_pending_request(future)
        return None

    def _wait(self, future, what: str) -> object:
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not self._wait_event(done) or future.result() is None:
            if self._stop.is_set():
                raise TrialCancelledError
            raise TimeoutError(f"no answer from {what}")
        return future.result()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            for kv in st.values:
                if kv.key == "temperature_c":
                    try:
                        celsius = float(kv.value)
                    except ValueError:
                        continue
                    with self._lock:  # "dynamixel_driver: r_knee" is r_knee
                        self.cool.observe(st.name.split(": ", 1)[-1], celsius)
                        self._temps_at = time.monotonic()

    def _set_relaxed(self, relaxed: bool) -> bool:
        """The driver's torque off (``True``) or back (``False``); whether it said it did."""
        if self.relax is None or not self.relax.wait_for_service(timeout_sec=5.0):
            return False
        resp = None
        for _ in range(5):  # idempotent: asked again when a request or its answer was lost to discovery
            resp = self._answer_within(self.relax, SetBool.Request(data=relaxed), START_RESEND_S)
            if resp is not None or self._stop.is_set():
                break
        if resp is None or not resp.success:
            self.get_logger().error(f"{self.relax.srv_name} {relaxed}: {resp.message if resp else 'no answer'}")
            return False
        return True

    def _rest(self) -> None:
        """Before a trial: while a servo is too hot, torque off and wait until every one has cooled."""
        asked = time.monotonic()  # on temperatures read after the last trial (a driver reports every second)
        while self._temps_at is not None and self._temps_at < asked and time.monotonic() - asked < FRESH_TEMPS_S \
                and not self._stop.wait(0.05):
            pass
        with self._lock:
            hot = self.cool.hottest() if self.cool.needs_rest() else None
        if hot is None:
            return
        c = self.cfg
        self.rests += 1
        start = time.monotonic()
        self.get_logger().warning(f"{hot[0]} at {hot[1]:.0f} degC (> {c.cool_down_above:g}): resting until every "
                                  f"servo is at or below {c.cool_down_to:g} degC")
        relaxed = self._set_relaxed(True)
        if not relaxed:
            self.get_logger().warning("resting with the torque on (no driver took it off)")
        said = None
        try:
            while not self._stop.wait(0.5):
                with self._lock:
                    if self.cool.rested():
                        break
                    hot = self.cool.hottest()
                if (hot[0], round(hot[1])) != said:  # a line per degree: servos cool by about one in 10 s
                    said = hot[0], round(hot[1])
                    self.get_logger().info(f"resting: {hot[0]} at {hot[1]:.0f} degC")
        finally:
            if relaxed and not self._set_relaxed(False) and not self._stop.is_set():
                raise RuntimeError("the driver did not take the torque back after the rest")
        self.rest_s += time.monotonic() - start
        if self._stop.is_set():
            raise TrialCancelledError
        self.get_logger().info(f"rested {time.monotonic() - start:.0f} s: trial next")

    def evaluate(self, params: GaitParams, n: int) -> TrialResult:
        """Rest the servos if they are hot, set the parameters, run one trial on the graph, return its result."""
        self._rest()
        for client in (self.set_params, self.start_trial):
            if not client.wait_for_service(timeout_sec=30.0):
                raise TimeoutError(f"service {client.srv_name} not available")
        req = SetParameters.Request(parameters=[Parameter(k, value=float(v)).to_parameter_msg()
                                                for k, v in asdict(params).items()])
        results = self._wait(self.set_params.call_async(req), self.set_params.srv_name).results
        refused = [r.reason for r in results if not r.successful]
        if refused:
            raise RuntimeError(f"gait_generator refused the parameters: {refused}")
        with self._lock:
            self._expected, self._result = None, None
            self._early.clear()
            self._result_ready.clear()
        deadline = time.monotonic() + max(30.0, self.cfg.trial_timeout)
        lost = False
        while True:  # the referee refuses while its own clients are still discovering the reset services
            if self._stop.is_set():
                raise TrialCancelledError
            resp = self._answer_within(self.start_trial, Trigger.Request(), START_RESEND_S)
            if resp is None:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no answer from {self.start_trial.srv_name}")
                lost = True
                self.get_logger().warning(f"no answer to {self.start_trial.srv_name} within {START_RESEND_S:g} s: "
                                          "asking again", throttle_duration_sec=5.0)
                continue
            if resp.success:
                trial = started_trial(resp.message)
                break
            if lost and (trial := busy_trial(resp.message)) is not None:
                self.get_logger().info(f"the answer to the start of trial {trial} was lost: following it")
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"trial not started: {resp.message}")
            time.sleep(0.2)
        with self._lock:
            self._expected = trial
            early, self._early = self._early, {}
            for k, msg in early.items():  # a result may overtake the referee's answer
                self._match(k, msg)
        if not self._wait_event(self._result_ready) and not self._stop.is_set():
            raise TimeoutError(f"no /trial_result for trial {self._expected}")
        if self._stop.is_set():
            raise TrialCancelledError
        return parse_result(self._result)[1]

    def _on_result(self, msg: DiagnosticStatus) -> None:
        try:
            trial, _ = parse_result(msg)
        except ValueError as exc:  # learning data is never made of a malformed result
            self.refused_results += 1
            self.get_logger().warning(f"ignored a /trial_result: {exc}", throttle_duration_sec=1.0)
            return
        with self._lock:
            if self._expected is None:  # between the start request and its answer: keep it for a moment
                self._early[trial] = msg
                while len(self._early) > 16:
                    self._early.pop(next(iter(self._early)))
                return
            self._match(trial, msg)

    def _match(self, trial: int, msg: DiagnosticStatus) -> None:
        """Take ``msg`` if it is the result of the trial in flight (called with the lock held)."""
        if trial == self._expected and self._result is None:
            self._result = msg
            self._result_ready.set()
            return
        self.unmatched += 1
        self.get_logger().warning(f"ignored /trial_result of trial {trial}: not the trial this node started "
                                  f"({self._expected})")

    def _work(self) -> None:
        try:
            while len(self.loop.records) < self.cfg.trials and not self._stop.is_set():
                r = self.loop.step()
                self._publish(r)
        except TrialCancelledError:
            self.get_logger().info("stopped mid-trial: the unfinished trial is not logged")
            return
        except Exception as exc:  # noqa: BLE001 - reported; the log keeps every finished trial
            self.get_logger().error(f"FNAC stopped: {exc!r} (restart with the same log_path to resume)")
            if self.cfg.exit_when_done:
                self._exit()
            return
        best = self.loop.best
        out = Path(self.cfg.output_yaml) if self.cfg.output_yaml else self.log_path.with_name("best.yaml")
        if best is not None:
            write_atomic(out, best_yaml(GaitParams(**best["params"]), best["travel_time_s"]))
            self.get_logger().info(f"done: best {best['travel_time_s']:.3f} s -> {out}")
        if self.cfg.exit_when_done:
            self._exit()

    def _exit(self) -> None:
        """Shut down once the last progress messages have been delivered (a recorder has them)."""
        for pub in (self.pub_policy, self.pub_best, self.pub_progress):
            pub.wait_for_all_acked(Duration(seconds=2.0))
        self.context.try_shutdown()

    def _publish(self, r: dict) -> None:
        self.pub_policy.publish(Float64MultiArray(data=[*r["policy_mean"], *r["policy_std"]]))
        best = self.loop.best
        if best is not None:
            self.pub_best.publish(Float64MultiArray(data=[*best["p"], best["travel_time_s"]]))
        progress = {k: r[k] for k in ("trial", "travel_time_s", "completed", "fell", "left_lane", "reward",
                                      "objective", "updated")}
        progress["best_travel_time_s"] = best["travel_time_s"] if best else None
        progress["rests"], progress["rest_s"] = self.rests, round(self.rest_s, 1)
        self.pub_progress.publish(String(data=json.dumps(progress)))
        self.get_logger().info(f"trial {r['trial'] + 1}/{self.cfg.trials}: "
                               + (f"{r['travel_time_s']:.2f} s" if r["completed"] else "failed")
                               + (f", best {best['travel_time_s']:.2f} s" if best else ""))

    def release(self) -> None:
        """Stop now: the trial in flight is not logged (every finished one is); waits for the worker."""
        self._stop.set()
        self._result_ready.set()
        if self.worker.is_alive() and threading.current_thread() is not self.worker:
            self.worker.join(timeout=5.0)

    def destroy_node(self) -> None:
        """:meth:`release`, then destroy the node."""
        self.release()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    from rclpy.executors import MultiThreadedExecutor

    spin_node(FnacOptimizer, args, lambda: MultiThreadedExecutor(num_threads=2))


if __name__ == "__main__":
    main()
