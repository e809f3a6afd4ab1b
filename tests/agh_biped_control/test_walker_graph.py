import subprocess
import sys

import numpy as np
import pytest

from biped_msgs_py.bag import load_bag
from biped_msgs_py.resources import share_path


@pytest.mark.slow
def test_the_committed_actor_walks_the_biped_through_the_node_graph(tmp_path, ros_env):
    """sim_bridge (lock-step) + ddpg_agent + record: the committed TD3 policy walks a whole 15 s episode.

    The goal of issue #8: at least 3 m in the 15 s from the first command, without a fall.
    """
    graph = share_path("agh_biped_control", "config", "walker_graph.yaml")
    res = subprocess.run([sys.executable, "-m", "biped_msgs_py.run_graph", str(graph), "--output-dir", str(tmp_path)],
                         env=ros_env, capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout[-3000:]
    data = load_bag(tmp_path / "bag", ["/odom", "/fallen", "/joint_commands"])
    commands = data["/joint_commands"]
    start = commands.log_time[0]  # sim time of the first command: the episode begins
    odom = data["/odom"]
    t = odom.stamp
    x = np.array([m.pose.pose.position.x for m in odom.messages])
    assert t[-1] > start + 15.0, f"the sim ran {t[-1] - start:.1f} s of the episode"
    fallen = data.get("/fallen")
    falls = [] if fallen is None else [s for s, m in zip(fallen.log_time, fallen.messages, strict=True) if m.data]
    assert not any(s < start + 15.0 for s in falls), f"fell {min(falls) - start:.2f} s into the episode"
    x0, x15 = np.interp([start, start + 15.0], t, x)
    assert x15 - x0 >= 3.0, f"walked {x15 - x0:.2f} m in 15 s"
    efforts = np.array([m.points[0].effort for m in commands.messages])
    assert np.abs(efforts).max() > 1.0  # the policy, not a limp robot
