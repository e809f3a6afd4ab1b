import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from biped_msgs_py import topics
from biped_msgs_py.convert import JointVector, to_joint_trajectory
from biped_msgs_py.diagnostics import latest_value
from biped_msgs_py.robots import AGH, BIOLOID
from biped_msgs_py.stamps import from_time
from biped_sim_bridge.sim_bridge import SimBridge


class Probe:
    """Collects what the bridge publishes."""

    def __init__(self, ros):
        self.node = ros.node()
        self.clock: list[float] = []
        self.js: list[JointState] = []
        self.diag: list[DiagnosticArray] = []
        self.imu: list[Imu] = []
        self.latched: dict[str, object] = {}
        n = self.node
        n.create_subscription(Clock, topics.CLOCK, lambda m: self.clock.append(from_time(m.clock)),
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        n.create_subscription(JointState, topics.JOINT_STATES, self.js.append, 1000)
        n.create_subscription(Imu, topics.IMU, self.imu.append, 100)
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self.diag.append, 100)
        n.create_subscription(String, topics.ROBOT_DESCRIPTION,
                              lambda m: self.latched.__setitem__("urdf", m.data), topics.LATCHED_QOS)
        n.create_subscription(Bool, topics.FALLEN, lambda m: self.latched.__setitem__("fallen", m.data),
                              topics.LATCHED_QOS)
        self.cmd = n.create_publisher(JointTrajectory, topics.JOINT_COMMANDS, topics.STATE_QOS)
        self.reset = n.create_client(Trigger, "/sim_bridge/reset")

    def last_value(self, key: str) -> str | None:
        return latest_value(self.diag, key)


@pytest.fixture
def bridge(start_node):
    """Start sim_bridge as its own process with ``-p`` parameters."""
    return lambda **params: start_node("biped_sim_bridge.sim_bridge", **params)


def test_latched_topics_clock_and_state_rates(ros, bridge):
    bridge(robot="bioloid", real_time_factor=2.0)
    probe = Probe(ros)
    ros.wait_for(lambda: "urdf" in probe.latched and "fallen" in probe.latched, what="latched topics")
    assert probe.latched["urdf"].startswith("<?xml") and "bioloid" in probe.latched["urdf"]
    assert probe.latched["fallen"] is False
    ros.wait_for(lambda: len(probe.js) > 240, what="2 s of joint states")
    stamps = np.array([from_time(m.header.stamp) for m in probe.js[5:200]])
    np.testing.assert_allclose(np.diff(stamps), 1.0 / 120.0, atol=1e-6)  # 120 Hz in sim time
    clock = np.array(probe.clock[10:500])
    assert np.all(np.diff(clock) > 0)
    np.testing.assert_allclose(np.diff(clock), 1.0 / 240.0, atol=1e-6)  # every physics step
    assert tuple(probe.js[-1].name) == BIOLOID.joint_names


def test_real_time_factor_paces_against_wall_clock(ros, bridge):
    bridge(robot="bioloid", real_time_factor=1.0)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.last_value("real_time_factor") is not None and len(probe.diag) >= 3,
                 what="three diagnostics")
    rtf = float(probe.last_value("real_time_factor"))
    assert 0.7 < rtf < 1.3


def test_commands_move_joints_and_bad_ones_are_refused(ros, bridge):
    bridge(robot="bioloid", real_time_factor=2.0)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.cmd.get_subscription_count() > 0, what="command subscription")
    k = BIOLOID.index["l_knee"]
    probe.cmd.publish(to_joint_trajectory(JointVector(("l_knee",), position=np.array([1.2]),
                                                      velocity=np.array([3.0]))))
    ros.wait_for(lambda: probe.js and abs(probe.js[-1].position[k] - 1.2) < 0.05, what="knee at 1.2 rad")

    bad = [
        JointTrajectory(joint_names=["l_knee", "l_knee"]),
        to_joint_trajectory(JointVector(("l_knee", "l_elbow"), position=np.array([0.3, 0.3]))),
        to_joint_trajectory(JointVector(("l_knee",), position=np.array([math.nan]))),
        to_joint_trajectory(JointVector(("l_knee",), effort=np.array([0.5]))),
    ]
    bad[0].points = to_joint_trajectory(JointVector(("a", "b"), position=np.zeros(2))).points
    for msg in bad:
        probe.cmd.publish(msg)
    ros.wait_for(lambda: probe.last_value("commands_refused") == str(len(bad)), what="refusals on diagnostics")
    assert abs(probe.js[-1].position[k] - 1.2) < 0.05  # nothing of them reached the servos
    assert probe.last_value("commands_accepted") == "1"

    probe.cmd.publish(to_joint_trajectory(JointVector(("l_knee",), position=np.array([5.0]))))
    ros.wait_for(lambda: probe.last_value("commands_clamped") == "1", what="clamp reported")
    assert any("clamped" in st.message for arr in probe.diag for st in arr.status)


def test_reset_service_restores_pose_and_time_moves_on(ros, bridge):
    bridge(robot="agh", real_time_factor=1.0)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.cmd.get_subscription_count() > 0, what="command subscription")
    limp = to_joint_trajectory(JointVector(AGH.joint_names, effort=np.zeros(4)))
    # re-sent while waiting: a first message can be lost while discovery is still completing
    ros.wait_for(lambda: probe.cmd.publish(limp) or probe.latched.get("fallen") is True, what="limp robot falls")
    t_before = probe.clock[-1]
    resp = ros.call(probe.reset, Trigger.Request())
    assert resp.success and "start pose" in resp.message
    ros.wait_for(lambda: probe.latched.get("fallen") is False, what="fallen cleared")
    n = len(probe.js)
    ros.wait_for(lambda: len(probe.js) > n + 20)
    js = probe.js[-1]
    np.testing.assert_allclose(js.position, AGH.start_vector(), atol=0.05)
    assert from_time(js.header.stamp) > t_before
    assert min(probe.clock[-20:]) > t_before


def test_parameters_outside_their_range_are_refused(ros, bridge):
    bridge(robot="agh")
    client = ros.node().create_client(SetParameters, "/sim_bridge/set_parameters")

    def set_one(name, value):
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        return ros.call(client, req).results[0]

    assert not set_one("real_time_factor", -1.0).successful
    assert not set_one("real_time_factor", 3).successful  # an int for a double
    assert not set_one("seed", 3).successful  # read-only
    assert set_one("real_time_factor", 2.0).successful


def test_unknown_robot_is_refused(ros):
    with pytest.raises(ValueError, match="one of"):
        SimBridge(context=ros.context, parameter_overrides=[Parameter("robot", value="atlas")])


def test_lockstep_waits_for_a_command_at_every_period(ros, bridge):
    bridge(robot="agh", real_time_factor=0.0, lockstep_period=0.05, lockstep_timeout=0.6)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.cmd.get_subscription_count() > 0 and len(probe.js) > 5, what="the bridge")
    cmd = to_joint_trajectory(JointVector(AGH.joint_names, effort=[0.0] * 4))
    released = []
    for _ in range(4):  # each command lets exactly one period pass
        probe.cmd.publish(cmd)
        before = len(probe.clock)
        ros.wait_for(lambda n=before: len(probe.clock) > n, what="the clock moving on")
        time.sleep(0.25)  # well within the timeout: the bridge must stand still by now
        stop = probe.clock[-1]
        released.append(stop)
        time.sleep(0.2)
        assert probe.clock[-1] == stop  # stopped, waiting
        assert stop / 0.05 == pytest.approx(round(stop / 0.05), abs=1e-6)  # at a multiple of the period
        # and the state of that instant went out before its clock
        assert from_time(probe.js[-1].header.stamp) == pytest.approx(stop, abs=1e-9)
    np.testing.assert_allclose(np.diff(released), 0.05, atol=1e-9)
    # no command: after the timeout the bridge moves on by itself, and says so
    ros.wait_for(lambda: probe.clock[-1] > released[-1] + 0.05 and int(probe.last_value("lockstep_timeouts") or 0) > 0,
                 timeout=10.0, what="a lock-step timeout on /diagnostics")
