import subprocess
import sys

import numpy as np
import pytest

from biped_msgs_py.bag import tracking_rms, unread_share
from biped_msgs_py.resources import share_path


@pytest.mark.slow
def test_the_agh_rig_follows_the_normative_gait_through_the_gyems_driver_and_its_can_bus(tmp_path, ros_env):
    # gait_reference -> mrac_controller -> efforts -> gyems_driver -> X8 Pro frames over slcan -> simulated motors;
    # (MRAC may fall back to its PD baseline in the start transient, as on the direct path: not asserted here)
    graph = share_path("agh_biped_control", "config", "mrac_rig_driver.yaml")
    res = subprocess.run([sys.executable, "-m", "biped_msgs_py.tools.run_graph", str(graph), "--output-dir",
                          str(tmp_path)], env=ros_env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout[-3000:]
    assert "port lost" not in res.stdout, res.stdout[-3000:]  # the driver stops before the bridge's bus goes
    rms = tracking_rms(tmp_path / "bag", since=2.0)  # sim s: the graph runs 6 s of sim time (real-time factor 0.2)
    unread = unread_share(tmp_path / "bag", since=2.0)
    print("tracking RMS per joint, rad:", np.round(rms, 4), "states unread:", np.round(unread, 4))
    # a reply the emulated adapter gives more than reply_timeout (20 ms) late, while the simulator's process is
    # busy, is a NaN state (the driver never shows a stale value as fresh): rare, and not a tracking error
    assert np.all(unread < 0.05), unread
    assert np.all(rms < 0.15), rms  # the direct path (sim_bridge's topics, 200 Hz): 0.06-0.10 rad
