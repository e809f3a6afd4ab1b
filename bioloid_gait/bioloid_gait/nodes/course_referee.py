"""Node ``course_referee``: the paper's 1 m trial in simulation.

Service ``~/start_trial`` (Trigger) resets ``gait_generator`` and then ``sim_bridge`` (their
``~/reset`` services) and lets the robot go: timing starts with the first ``/odom`` after both resets.
The trial ends on crossing the line ``course_length`` ahead, leaving the lane, ``/fallen``, or the time
limit; the result is published on ``/trial_result`` (diagnostic_msgs/DiagnosticStatus, values
``travel_time_s``, ``completed``, ``fell``, ``left_lane``, ``timed_out``, ``distance_m``, ``trial``) and
printed as a JSON line. With ``autostart`` it starts one trial when the services are up; with
``exit_after_trial`` it exits after the first result (which stops a ``run_graph`` graph where it is
required).
"""

from __future__ import annotations

import json

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from bioloid_gait.course import CourseJudge, TrialResult
from biped_msgs_py import diagnostics, topics
from biped_msgs_py.params import Param, declare_parameters
from biped_msgs_py.spin import spin_node
from biped_msgs_py.stamps import from_time


class CourseReferee(Node):
    """Wires :class:`~bioloid_gait.course.CourseJudge` to ROS."""

    def __init__(self, **kwargs) -> None:
        super().__init__("course_referee", **kwargs)
        p = declare_parameters(self, [
            Param("course_length", 1.0, "Distance to the finish line along +x of odom, m", 0.05, 100.0),
            Param("lane_width", 1.0, "Lane width centred on the start position, m", 0.05, 100.0),
            Param("time_limit", 60.0, "Longest trial, s", 1.0, 3600.0),
            Param("autostart", False, "Start one trial as soon as the reset services are available"),
            Param("exit_after_trial", False, "Exit after the first trial result"),
            Param("sim_reset_service", "/sim_bridge/reset", "Trigger service that resets the robot", read_only=True),
            Param("gait_reset_service", "/gait_generator/reset", "Trigger service that restarts the gait",
                  read_only=True),
        ])
        self.judge = CourseJudge(length=p["course_length"], lane_width=p["lane_width"], time_limit=p["time_limit"])
        self.exit_after_trial = p["exit_after_trial"]
        self.sim_reset = self.create_client(Trigger, p["sim_reset_service"])
        self.gait_reset = self.create_client(Trigger, p["gait_reset_service"])
        self.pub = self.create_publisher(DiagnosticStatus, topics.TRIAL_RESULT, topics.STATE_QOS)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, topics.STATE_QOS)
        self.create_subscription(Bool, topics.FALLEN, self._on_fallen, topics.LATCHED_QOS)
        self.create_service(Trigger, "~/start_trial", self._on_start)
        self.fallen = False
        self.state = "idle"  # idle -> resetting -> arming -> running -> idle
        self.trials = 0
        self._autostart = self.create_timer(0.2, self._try_autostart) if p["autostart"] else None

    def _try_autostart(self) -> None:
        if self.sim_reset.service_is_ready() and self.gait_reset.service_is_ready():
            self._autostart.cancel()
            self.start_trial()

    def _on_start(self, _req, resp: Trigger.Response) -> Trigger.Response:
        resp.success, resp.message = self.start_trial()
        return resp

    def start_trial(self) -> tuple[bool, str]:
        """Reset the gait, then the robot; the trial is timed from the first odometry after that."""
        if self.state != "idle":
            return False, f"a trial is {self.state}"
        if not (self.sim_reset.service_is_ready() and self.gait_reset.service_is_ready()):
            return False, "reset services not available"
        self.state = "resetting"
        self.trials += 1
        self.gait_reset.call_async(Trigger.Request()).add_done_callback(self._gait_was_reset)
        return True, f"starting trial {self.trials}"

    def _gait_was_reset(self, future) -> None:
        if not future.result().success:
            self._abort("gait reset failed")
            return
        self.sim_reset.call_async(Trigger.Request()).add_done_callback(self._sim_was_reset)

    def _sim_was_reset(self, future) -> None:
        if not future.result().success:
            self._abort("sim reset failed")
            return
        self.fallen = False
        self.state = "arming"

    def _abort(self, why: str) -> None:
        self.get_logger().error(f"trial {self.trials} not started: {why}")
        self.state = "idle"

    def _on_fallen(self, msg: Bool) -> None:
        self.fallen = msg.data

    def _on_odom(self, msg: Odometry) -> None:
        t = from_time(msg.header.stamp)
        x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
        if self.state == "arming":
            self.judge.start(t, x, y)
            self.state = "running"
            self.get_logger().info(f"trial {self.trials}: go at t={t:.3f} s from x={x:.3f} m")
        elif self.state == "running":
            result = self.judge.update(t, x, y, self.fallen)
            if result is not None:
                self._report(result)

    def _report(self, r: TrialResult) -> None:
        self.state = "idle"
        level = diagnostics.OK if r.completed else diagnostics.WARN
        what = "completed" if r.completed else "fell" if r.fell else "left the lane" if r.left_lane else "timed out"
        st = diagnostics.status("course_referee", level, f"trial {self.trials} {what} in {r.travel_time_s:.3f} s",
                                {**r.as_dict(), "trial": self.trials})
        self.pub.publish(st)
        self.get_logger().info(st.message)
        print(json.dumps({"trial": self.trials, **r.as_dict()}), flush=True)
        if self.exit_after_trial:
            self.context.try_shutdown()


def main(args: list[str] | None = None) -> None:
    """Run the node."""
    spin_node(CourseReferee, args)


if __name__ == "__main__":
    main()
