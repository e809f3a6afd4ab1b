"""Shared benchmark plumbing: environment, machine facts, result files."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def ros_environment() -> None:
    """Keep ROS traffic on loopback and make the packages' data findable (as the Makefile does)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if "biped_msgs_py" not in os.environ.get("AMENT_PREFIX_PATH", ""):
        os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(
            p for p in (str(REPO / ".ament"), str(REPO / ".venv"), os.environ.get("AMENT_PREFIX_PATH")) if p)


def machine() -> dict:
    """CPU count and model of this machine."""
    model = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu_count": os.cpu_count(), "cpu_model": model, "python": platform.python_version()}


def git_commit() -> str:
    """The checked-out commit (with ``-dirty`` when the tree has changes)."""
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def finish(name: str, result: dict, quick: bool) -> None:
    """Print the result as the last line; a full run also writes ``benchmarks/results/NAME.json``."""
    if not quick:
        record = {"benchmark": name, "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                  "machine": machine(), "git_commit": git_commit(), "result": result}
        RESULTS.mkdir(parents=True, exist_ok=True)
        (RESULTS / f"{name}.json").write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(result))
