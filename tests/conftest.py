"""Shared fixtures: environment, a private ROS domain and context per test, a spinning harness."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
if "biped_msgs_py" not in os.environ.get("AMENT_PREFIX_PATH", "") and (REPO / ".ament").exists():
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(
        p for p in (str(REPO / ".ament"), str(REPO / ".venv"), os.environ.get("AMENT_PREFIX_PATH")) if p)

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402


# Each test gets its own domain id in 0..101; the start depends on the pid so that two test sessions
# on one machine rarely collide.
def _domain_range() -> list[int]:
    """Domain ids the tests may use: 1..101, or ``BIPED_TEST_DOMAINS=lo-hi`` (two test runs side by side need
    disjoint ranges: a test that records "every topic" would see the other run's traffic)."""
    lo, _, hi = os.environ.get("BIPED_TEST_DOMAINS", "1-101").partition("-")
    ids = list(range(int(lo), int(hi or lo) + 1))
    if not ids or ids[0] < 0 or ids[-1] > 101:
        raise ValueError("BIPED_TEST_DOMAINS must be a range inside 0-101")
    k = os.getpid() % len(ids)
    return ids[k:] + ids[:k]


_DOMAINS = itertools.cycle(_domain_range())


@pytest.fixture
def domain_id() -> int:
    """A ROS domain id for this test alone."""
    return next(_DOMAINS)


class RosHarness:
    """A context on the test's domain with an executor spinning in a background thread."""

    def __init__(self, domain: int) -> None:
        self.domain_id = domain
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Node] = []
        self.error: Exception | None = None
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        """Spin until the context is shut down.

        A test destroys entities from its own thread. One destroyed while the executor is building its wait set
        raises ``InvalidHandle`` there (reproduced: a subscription made and destroyed every 5 ms killed
        ``executor.spin()`` within seconds); that wait is given up and the next one no longer holds it. The
        thread used to end on it silently, and every later service call of the test timed out. Any other
        error is kept in :attr:`error` and fails the test's next wait or call.
        """
        from rclpy.exceptions import InvalidHandle

        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.1)
            except InvalidHandle:
                continue
            except Exception as exc:  # noqa: BLE001 - kept for the test; the context is shut down at the end
                if not self.context.ok():
                    return
                self.error = exc
                return

    def _check(self) -> None:
        if self.error is not None:
            pytest.fail(f"the harness' executor stopped: {self.error!r}")

    def add(self, node: Node) -> Node:
        """Spin ``node`` (created with ``context=harness.context``)."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name: str = "test_probe") -> Node:
        """A plain node for publishing, subscribing and calling services."""
        return self.add(Node(name, context=self.context))

    def wait_for(self, predicate: Callable[[], bool], timeout: float = 15.0, what: str = "condition") -> None:
        """Wait until ``predicate()`` is true; fail the test after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return
            self._check()
            time.sleep(0.01)
        pytest.fail(f"timed out after {timeout} s waiting for {what}")

    def call(self, client, request, timeout: float = 15.0, resend_s: float | None = None):
        """Call a service and return its response.

        A service's first answer to a new client can be lost: Fast DDS drops a response when the service has not
        matched the client's response reader within 100 ms (ros2/rmw_fastrtps#390), which a loaded machine
        exceeds. An idempotent request (a get, an empty set) may pass ``resend_s``: it is sent again after that
        long without an answer; any other request gets one answer or fails after ``timeout``.
        """
        assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
        deadline = time.monotonic() + timeout
        while True:
            future = client.call_async(request)
            wait = timeout if resend_s is None else min(resend_s, max(0.0, deadline - time.monotonic()))
            end = time.monotonic() + wait
            while not future.done() and time.monotonic() < end:
                self._check()
                time.sleep(0.01)
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                pytest.fail(f"timed out after {timeout} s waiting for the response of {client.srv_name}")

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=5.0)
        for n in self.nodes:
            n.destroy_node()
        self.context.try_shutdown()
        self._thread.join(timeout=5.0)


@pytest.fixture
def ros(domain_id: int):
    """A :class:`RosHarness` on a private domain; everything is shut down after the test."""
    harness = RosHarness(domain_id)
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture
def ros_env(domain_id: int) -> dict[str, str]:
    """Environment for child processes: the test's domain, loopback only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


class Child(subprocess.Popen):
    """A node process whose output a thread reads all the time, so a chatty node never blocks on a full pipe."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        super().__init__(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._drain, daemon=True)
        self._reader.start()

    def _drain(self) -> None:
        for line in iter(self.stdout.readline, ""):
            self.lines.append(line)

    def output(self, timeout: float) -> str:
        """Wait up to ``timeout`` s for the process to end; return everything it printed."""
        self.wait(timeout=timeout)
        self._reader.join(timeout=5.0)
        return "".join(self.lines)


def _stop_after(proc: subprocess.Popen, marker: str, sig: int = signal.SIGINT,
                timeout: float = 20.0) -> tuple[list[str], str]:
    """Read ``proc``'s output until a line containing ``marker`` (or its end: an event, not a sleep), then send
    ``sig``; return the lines read and the rest of the output. A process still running after ``timeout`` s is
    killed (never left behind)."""
    lines = []
    try:
        for line in iter(proc.stdout.readline, ""):
            lines.append(line)
            if marker in line:
                break
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
    return lines, out


@pytest.fixture
def stop_after():
    """:func:`_stop_after`: read a process's output up to a marker line, then signal it and collect the rest."""
    return _stop_after


@pytest.fixture
def start_node(ros_env):
    """Start a node module as its own process (as deployed): ``start_node(module, *arguments, name=value, ...)``.

    Every process is stopped with SIGINT after the test and must exit cleanly (status 0).
    """
    procs: list[Child] = []

    def start(module: str, *arguments: str, **params) -> Child:
        args = [sys.executable, "-m", module, *arguments, "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        procs.append(Child(args, ros_env))
        return procs[-1]

    yield start
    hung = []
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        try:
            out = p.output(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()  # never leave a process behind
            hung.append(p.output(timeout=10))
            continue
        assert p.returncode == 0, out
    assert not hung, f"node did not stop on SIGINT within 20 s: {hung[0][-2000:]}"


class Lifecycle:
    """Client of a lifecycle node's ``~/get_state`` and ``~/change_state`` services, as ``ros2 lifecycle`` is."""

    def __init__(self, ros: RosHarness, node: str) -> None:
        from lifecycle_msgs.srv import ChangeState, GetState

        self.ros, self._types = ros, (ChangeState, GetState)
        probe = ros.node(f"lifecycle_probe_{node.strip('/').replace('/', '_')}")
        self._get = probe.create_client(GetState, f"{node}/get_state")
        self._change = probe.create_client(ChangeState, f"{node}/change_state")

    def state(self) -> str:
        """Label of the node's present state."""
        return self.ros.call(self._get, self._types[1].Request(), resend_s=1.0).current_state.label

    def change(self, transition: str) -> bool:
        """Trigger ``transition`` (``configure``, ``activate``, ``deactivate``, ``cleanup``, ...); its success."""
        req = self._types[0].Request()
        req.transition.label = transition
        return self.ros.call(self._change, req).success


@pytest.fixture
def lifecycle(ros):
    """``lifecycle("/gyems_driver")``: a :class:`Lifecycle` client on the test's domain."""
    return lambda node: Lifecycle(ros, node)


class ParamClient:
    """``ros2 param`` for one node: ``set(name, value)`` -> ``(successful, reason)``, ``get(name)``."""

    def __init__(self, ros: RosHarness, node: str) -> None:
        from rcl_interfaces.srv import GetParameters, SetParameters

        self.ros, self._types = ros, (SetParameters, GetParameters)
        probe = ros.node(f"param_probe_{node.strip('/').replace('/', '_')}")
        self._set = probe.create_client(SetParameters, f"{node}/set_parameters")
        self._get = probe.create_client(GetParameters, f"{node}/get_parameters")
        self._set_answered = False

    def set(self, name: str, value) -> tuple[bool, str]:
        """Set one parameter as ``ros2 param set`` does; the answer and its reason."""
        from rclpy.parameter import Parameter

        if not self._set_answered:  # an empty set changes nothing: safe to resend until the path is matched
            self.ros.call(self._set, self._types[0].Request(), resend_s=1.0)
            self._set_answered = True
        req = self._types[0].Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        result = self.ros.call(self._set, req).results[0]
        return result.successful, result.reason

    def get(self, name: str):
        """The parameter's present value (a Python value)."""
        from rclpy.parameter import parameter_value_to_python

        req = self._types[1].Request(names=[name])
        return parameter_value_to_python(self.ros.call(self._get, req, resend_s=1.0).values[0])


@pytest.fixture
def node_params(ros):
    """``node_params("/sim_bridge")``: a :class:`ParamClient` on the test's domain."""
    return lambda node: ParamClient(ros, node)


ROS_FIXTURES = {"ros", "ros_env", "start_node", "domain_id", "lifecycle", "node_params"}


def pytest_collection_modifyitems(items) -> None:
    """Mark every test that starts ROS (nodes, graphs, a harness) ``ros``: ``make test-repeat`` runs those."""
    for item in items:
        if ROS_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.ros)
