import subprocess
import sys

import numpy as np
import pytest

from biped_msgs_py.bag import load_bag
from biped_msgs_py.resources import share_path


@pytest.mark.slow
def test_the_committed_actor_drives_the_biped_through_the_node_graph(tmp_path, ros_env):
    """sim_bridge + ddpg_agent + record: the committed TD3 policy keeps the AGH biped up for a whole episode.

    The committed actor balances and edges forward (0.3-0.4 m in 15 s); it does not walk yet (see the
    README, issue #8).
    """
    graph = share_path("agh_biped_control", "config", "walker_graph.yaml")
    res = subprocess.run([sys.executable, "-m", "biped_msgs_py.run_graph", str(graph), "--output-dir", str(tmp_path)],
                         env=ros_env, capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stdout[-3000:]
    data = load_bag(tmp_path / "bag", ["/odom", "/fallen", "/joint_commands"])
    odom = data["/odom"]
    x = np.array([m.pose.pose.position.x for m in odom.messages])
    t = odom.stamp - odom.stamp[0]
    assert t[-1] > 15.0  # the sim ran a whole episode
    fallen = data.get("/fallen")
    assert fallen is None or not any(m.data for m in fallen.messages)
    assert x[-1] - x[0] > 0.1, f"travelled {x[-1] - x[0]:.2f} m in {t[-1]:.1f} s"
    efforts = np.array([m.points[0].effort for m in data["/joint_commands"].messages])
    assert np.abs(efforts).max() > 1.0  # the policy, not a limp robot
