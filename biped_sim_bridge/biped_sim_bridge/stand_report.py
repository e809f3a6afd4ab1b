"""``python -m biped_sim_bridge.stand_report BAG``: how the robot stood during a recording.

Prints the recorded sim time, base height range, largest tilt and whether the robot fell, then a JSON
line. ``make demo`` runs it on its recording until the walking demo replaces it.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from biped_msgs_py.bag import load_bag


def report(path: str) -> dict:
    """Summarise ``/odom`` and ``/fallen`` of the recording at ``path``."""
    data = load_bag(path, ["/odom", "/fallen", "/joint_states"])
    if "/odom" not in data:
        raise SystemExit(f"{path}: no /odom messages recorded")
    f = data["/odom"].fields
    z = f["pose.pose.position.z"]
    qx, qy, qz, qw = (f[f"pose.pose.orientation.{a}"] for a in "xyzw")
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1))
    fallen = "/fallen" in data and bool(data["/fallen"].fields["data"].max())
    stamp = data["/odom"].stamp
    return {"sim_time_s": round(float(stamp[-1] - stamp[0]), 3), "odom_messages": int(z.size),
            "joint_state_messages": int(data["/joint_states"].log_time.size) if "/joint_states" in data else 0,
            "base_z_min_m": round(float(z.min()), 4), "base_z_max_m": round(float(z.max()), 4),
            "max_tilt_deg": round(float(np.degrees(np.max(np.abs([roll, pitch])))), 2), "fell": fallen}


def main() -> None:
    """Print the report of the bag given as the only argument."""
    r = report(sys.argv[1])
    print(f"stood {r['sim_time_s']} s of sim time, base height {r['base_z_min_m']}..{r['base_z_max_m']} m, "
          f"max tilt {r['max_tilt_deg']} deg, fell: {r['fell']}")
    print(json.dumps(r))


if __name__ == "__main__":
    main()
