import json
import subprocess
import sys

import pytest

from biped_msgs_py.bag import load_bag
from biped_msgs_py.resources import share_path


@pytest.mark.slow
def test_the_bioloid_walks_the_course_on_ismpc_through_the_node_graph(tmp_path, ros_env):
    # ismpc_planner -> /com_plan, /footstep_plan -> ismpc_walker -> /foot_targets -> leg_ik -> sim_bridge, lock-step
    graph = share_path("bioloid_gait", "config", "ismpc_walk.yaml")
    res = subprocess.run([sys.executable, "-m", "biped_msgs_py.tools.run_graph", str(graph), "--output-dir",
                          str(tmp_path)], env=ros_env, capture_output=True, text=True, timeout=400)
    assert res.returncode == 0, res.stdout[-3000:]
    line = next(ln for ln in res.stdout.splitlines() if ln.startswith("[course_referee] {"))
    trial = json.loads(line.split(" ", 1)[1])
    assert trial["completed"] and not trial["fell"] and trial["distance_m"] >= 1.0, (trial, res.stdout[-4000:])
    data = load_bag(tmp_path / "bag", ["/footstep_plan", "/foot_targets", "/joint_commands"])
    assert data["/footstep_plan"].log_time.size >= 1
    assert data["/foot_targets"].log_time.size > 500 and data["/joint_commands"].log_time.size > 500
