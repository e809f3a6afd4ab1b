"""Nodes import only what their job needs, so they run on a robot PC with rosdep-installed packages.

Each module is imported in a fresh interpreter and the heavy, job-specific packages it pulled in are
compared with what it may use. Pure cores never import rclpy. Later issues add their modules here.
"""

import json
import subprocess
import sys

import pytest

HEAVY = ("rclpy", "pybullet", "osqp", "mcap", "serial", "can")

# module -> the heavy packages it may import
ALLOWED = {
    # pure cores
    "biped_msgs_py.robots": set(),
    "biped_msgs_py.convert": set(),
    "biped_msgs_py.stamps": set(),
    "biped_msgs_py.resources": set(),
    "biped_msgs_py.msgdefs": set(),
    "biped_msgs_py.run_graph": set(),
    "biped_sim_bridge.actuators": set(),
    "biped_sim_bridge.urdf_gen": set(),
    "biped_sim_bridge.world": {"pybullet"},
    "biped_sim_bridge.stand_report": {"rclpy", "mcap"},
    # ROS-facing modules
    "biped_msgs_py.topics": {"rclpy"},
    "biped_msgs_py.params": {"rclpy"},
    "biped_msgs_py.spin": {"rclpy"},
    "biped_msgs_py.record": {"rclpy", "mcap"},
    "biped_msgs_py.bag": {"rclpy", "mcap"},
    "biped_sim_bridge.sim_bridge": {"rclpy", "pybullet"},
    "bioloid_gait": set(),
    "agh_biped_control": set(),
}


def _heavy_imports(module: str) -> set[str]:
    code = f"import json, sys, {module}; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = json.loads(out.strip().splitlines()[-1])
    return {h for h in HEAVY if h in loaded}


@pytest.mark.parametrize("module", sorted(ALLOWED))
def test_module_imports_only_what_its_job_needs(module):
    extra = _heavy_imports(module) - ALLOWED[module]
    assert not extra, f"{module} imports {sorted(extra)}"


def test_every_module_is_listed():
    import pkgutil

    import biped_msgs_py
    import biped_sim_bridge

    for pkg in (biped_msgs_py, biped_sim_bridge):
        for info in pkgutil.iter_modules(pkg.__path__):
            name = f"{pkg.__name__}.{info.name}"
            assert name in ALLOWED, f"add {name} to ALLOWED"
