"""The real drivers on the simulated robots (issue 17): the two device-mode graphs, run as shipped, measured.

- Bioloid: ``bioloid_gait/config/walk_demo_driver.yaml`` (gait -> leg_ik -> dynamixel_driver -> Protocol 1.0 on a
  pty -> the simulated AX-12A) ``--runs`` times: travel time over the 1 m course against the direct path (the same
  gait, ``TrialRunner`` in one process; goal: within 15 %), the driver's read passes per second and the
  command period as recorded.
- AGH: ``agh_biped_control/config/mrac_rig_driver.yaml`` (gait_reference -> mrac_controller -> gyems_driver ->
  X8 Pro frames over slcan -> the simulated motors, at a fifth of real time): tracking RMS per joint after 2 s
  (sim) and the driver's cycles per simulated second, and whether MRAC fell back to its baseline.

``--quick``: one Bioloid run. A full run is written to ``benchmarks/results/sim_devices.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _common import REPO, finish, ros_environment

ros_environment()

from bioloid_gait.course.trials import TrialRunner  # noqa: E402
from bioloid_gait.gait.sinusoid import GaitParams  # noqa: E402
from biped_msgs_py.bag import load_bag, tracking_rms, unread_share  # noqa: E402


def _graph(path: Path, out: Path) -> str:
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "5"))
    res = subprocess.run([sys.executable, "-m", "biped_msgs_py.tools.run_graph", str(path), "--output-dir",
                          str(out)], env=env, capture_output=True, text=True, timeout=300)
    if res.returncode != 0:
        raise RuntimeError(res.stdout[-3000:])
    return res.stdout


def _rate(times: np.ndarray, skip: float) -> float:
    t = times[times > times[0] + skip]
    return float((t.size - 1) / (t[-1] - t[0]))


def bioloid(runs: int) -> dict:
    import yaml

    doc = yaml.safe_load((REPO / "bioloid_gait/config/hand_tuned.yaml").read_text())
    runner = TrialRunner(seed=0)
    try:
        direct = runner.run(GaitParams(**doc["gait_generator"]["ros__parameters"])).travel_time_s
    finally:
        runner.close()
    times, passes, periods, completed, failed = [], [], [], 0, []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            try:
                out = _graph(REPO / "bioloid_gait/config/walk_demo_driver.yaml", Path(tmp))
                line = next(ln for ln in out.splitlines() if ln.startswith("[course_referee] {"))
            except (RuntimeError, StopIteration) as exc:  # counted and shown, never hidden
                failed.append(str(exc)[-300:])
                print(f"graph run failed: {str(exc)[-3000:]}", file=sys.stderr)
                continue
            trial = json.loads(line.split(" ", 1)[1])
            completed += bool(trial["completed"])
            if trial["completed"]:
                times.append(trial["travel_time_s"])
            data = load_bag(Path(tmp) / "bag", ["/joint_states", "/joint_commands"])
            passes.append(_rate(data["/joint_states"].log_time, 5.0))
            periods.append(float(np.percentile(np.diff(data["/joint_commands"].log_time), 99)))
    worst = max((abs(t - direct) / direct for t in times), default=float("nan"))
    return {"runs": runs, "completed": completed, "graph_failures": failed, "travel_time_s": times,
            "direct_travel_time_s": direct,
            "worst_deviation": round(worst, 4), "goal_within_15pct": completed == runs and worst <= 0.15,
            "driver_passes_hz": [round(p, 1) for p in passes], "command_period_p99_s": [round(p, 4) for p in periods]}


def agh() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = _graph(REPO / "agh_biped_control/config/mrac_rig_driver.yaml", Path(tmp))
        rms = tracking_rms(Path(tmp) / "bag", since=2.0)
        unread = unread_share(Path(tmp) / "bag", since=2.0)
        js = load_bag(Path(tmp) / "bag", ["/joint_states"])["/joint_states"]
        return {"tracking_rms_rad": [round(float(r), 4) for r in rms], "fell_back": "fell back" in out,
                "states_unread_share": [round(float(u), 4) for u in unread],
                "driver_cycles_per_sim_s": round(_rate(js.stamp, 1.0), 1), "real_time_factor": 0.2}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--runs", type=int, default=5)
    ns = parser.parse_args()
    result = {"bioloid": bioloid(1 if ns.quick else ns.runs)}
    if not ns.quick:
        result["agh"] = agh()
    finish("sim_devices", result, ns.quick)


if __name__ == "__main__":
    main()
