"""sim_bridge in device mode with the real drivers on its emulated buses, each its own process, as on a robot PC."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from biped_msgs_py import topics
from biped_msgs_py.convert import JointVector, to_joint_trajectory
from biped_msgs_py.diagnostics import latest_value
from biped_msgs_py.robots import AGH, BIOLOID
from biped_sim_bridge.nodes.sim_bridge import SimBridgeConfig


class Probe:
    """The driver's joint states, everyone's diagnostics, the bridge's odometry; commands and the unplug."""

    def __init__(self, ros):
        self.ros, self.node = ros, ros.node()
        self.js: list[JointState] = []
        self.diag: list[DiagnosticArray] = []
        self.odom: list[Odometry] = []
        self.node.create_subscription(JointState, topics.JOINT_STATES, self.js.append, 100)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self.diag.append, 100)
        self.node.create_subscription(Odometry, topics.ODOM, self.odom.append, 100)
        self.cmd = self.node.create_publisher(JointTrajectory, topics.JOINT_COMMANDS, topics.STATE_QOS)
        self.unplug = self.node.create_client(Trigger, "/sim_bridge/unplug")

    def value(self, key: str, name: str) -> str | None:
        return latest_value(self.diag, key, name)

    def publishers(self, topic: str) -> set[str]:
        return {i.node_name for i in self.node.get_publishers_info_by_topic(topic)}

    def subscribers(self, topic: str) -> set[str]:
        return {i.node_name for i in self.node.get_subscriptions_info_by_topic(topic)}


def _wait_link(ros, path) -> None:
    ros.wait_for(lambda: path.exists(), what=f"the bridge's bus at {path}")


def test_device_mode_is_refused_for_the_wrong_robot_and_with_lock_step():
    with pytest.raises(ValueError, match="bioloid"):
        SimBridgeConfig(robot="agh", interface="dynamixel")
    with pytest.raises(ValueError, match="lock-step"):
        SimBridgeConfig(robot="bioloid", interface="dynamixel", lockstep_period=0.02)
    SimBridgeConfig(robot="agh", interface="gyems")


@pytest.mark.parametrize("action", ["hold", "torque_off"])
def test_the_dynamixel_driver_drives_the_simulated_bioloid_and_fails_safe(ros, start_node, tmp_path, action):
    link = tmp_path / "dxl"
    start_node("biped_sim_bridge.nodes.sim_bridge", robot="bioloid", interface="dynamixel", device_link=str(link))
    _wait_link(ros, link)
    # each joint's watchdog runs from the activation: torque_off gets long enough for the 1 Hz diagnostics to show
    # every servo on before the silence switches them off
    start_node("bioloid_gait.nodes.dynamixel_driver", port=str(link), watchdog_action=action,
               command_timeout=3.0 if action == "torque_off" else 0.5)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.js and probe.odom, what="joint states and odometry")
    # one publisher of the joint states and one taker of the commands: the driver, as on the robot
    ros.wait_for(lambda: probe.publishers(topics.JOINT_STATES) == {"dynamixel_driver"}
                 and probe.subscribers(topics.JOINT_COMMANDS) == {"dynamixel_driver"}, what="the driver alone")
    start = dict(zip(probe.js[-1].name, probe.js[-1].position, strict=True))
    assert set(start) == set(BIOLOID.joint_names)
    for name, q in start.items():  # the simulated start pose, read off the servos (0.29 deg steps, 0.3 deg noise)
        assert q == pytest.approx(BIOLOID.start_pose[name], abs=0.03)
    ros.wait_for(lambda: probe.value("actuators_on", "sim_bridge: bioloid") == "12", what="torque on at activation")

    # a knee bend through /joint_commands -> driver -> pty -> the simulated servo
    goal = start["r_knee"] + 0.4
    ros.wait_for(lambda: probe.cmd.get_subscription_count() > 0)
    probe.cmd.publish(to_joint_trajectory(JointVector(("r_knee",), position=[goal], velocity=[2.0])))
    ros.wait_for(lambda: abs(dict(zip(probe.js[-1].name, probe.js[-1].position, strict=True))["r_knee"] - goal)
                 < 0.08, what="the knee at its goal (less the compliance sag)")

    if action == "torque_off":  # no more commands: the driver switches the simulated servos off over the bus
        ros.wait_for(lambda: probe.value("actuators_on", "sim_bridge: bioloid") == "0", what="servos off")
        ros.wait_for(lambda: int(probe.value("watchdog_trips", "dynamixel_driver") or 0) >= 1, what="the trip")
        return
    # the cable is pulled: the driver loses its port, says so and leaves active; the AX-12A keeps its goal
    assert probe.ros.call(probe.unplug, Trigger.Request()).success
    ros.wait_for(lambda: (probe.value("state", "dynamixel_driver") or "").startswith("unconfigured")
                 and "port lost" in next(st.message for st in probe.diag[-1].status if st.name == "dynamixel_driver"),
                 what="the driver reporting the lost port")
    ros.wait_for(lambda: probe.value("device_unplugged", "sim_bridge: bioloid") == "True", what="bridge unplugged")
    assert probe.value("actuators_on", "sim_bridge: bioloid") == "12"


def test_the_gyems_driver_drives_the_simulated_agh_and_the_motors_stop_when_unplugged(ros, start_node, tmp_path):
    link = tmp_path / "can"
    start_node("biped_sim_bridge.nodes.sim_bridge", robot="agh", fixed_base=True, interface="gyems",
               device_link=str(link))
    _wait_link(ros, link)
    start_node("agh_biped_control.nodes.gyems_driver", interface="slcan", channel=str(link), rate=200.0,
               reply_timeout=0.02, interface_options="sleep_after_open=0.05", command_timeout=0.1)
    probe = Probe(ros)
    ros.wait_for(lambda: probe.js and probe.publishers(topics.JOINT_STATES) == {"gyems_driver"},
                 what="the driver's joint states")
    start = dict(zip(probe.js[-1].name, probe.js[-1].position, strict=True))
    for name, q in start.items():
        assert q == pytest.approx(AGH.start_pose[name], abs=0.03)
    ros.wait_for(lambda: probe.cmd.get_subscription_count() > 0)

    def hip() -> float:
        return dict(zip(probe.js[-1].name, probe.js[-1].position, strict=True))["l_hip"]

    def push() -> bool:  # 5 N m forward on the hanging left hip, streamed faster than the driver's watchdog
        probe.cmd.publish(to_joint_trajectory(JointVector(("l_hip",), effort=[5.0])))
        return hip() > start["l_hip"] + 0.2 and probe.value("actuators_on", "sim_bridge: agh") == "1"

    ros.wait_for(push, what="the hip motor on and swinging the leg forward")
    assert probe.ros.call(probe.unplug, Trigger.Request()).success
    ros.wait_for(lambda: (probe.value("state", "gyems_driver") or "").startswith("unconfigured"),
                 what="the driver leaving active")
    # the driver cannot reach the motors any more, but it armed their own watchdog (2 x command_timeout)
    ros.wait_for(lambda: probe.value("actuators_on", "sim_bridge: agh") == "0", what="the motors off")
