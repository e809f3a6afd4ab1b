"""ament_python package bioloid_gait: installs with colcon (ros2 run) and with pip (console scripts)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "bioloid_gait"

data_files = [
    ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
    (f"share/{PACKAGE}", ["package.xml"]),
]
for folder in ("config",):
    files = sorted(f for f in glob(f"{folder}/**/*", recursive=True) if not f.endswith("/"))
    for sub in sorted({f.rsplit("/", 1)[0] for f in files}):
        data_files.append((f"share/{PACKAGE}/{sub}", [f for f in files if f.rsplit("/", 1)[0] == sub]))

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=data_files,
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="biped stack maintainers",
    maintainer_email="maintainers@biped-stack.invalid",
    description="Bioloid sinusoidal gait, leg IK lookup table, 1 m course, FNAC optimisation and Dynamixel AX-12A driver.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "gait_generator = bioloid_gait.nodes.gait_generator:main",
            "leg_ik = bioloid_gait.nodes.leg_ik:main",
            "ismpc_walker = bioloid_gait.nodes.ismpc_walker:main",
            "course_referee = bioloid_gait.nodes.course_referee:main",
            "dynamixel_driver = bioloid_gait.nodes.dynamixel_driver:main",
            "dxl_emulator = bioloid_gait.tools.dxl_emulator:main",
            "fnac_optimizer = bioloid_gait.nodes.fnac_optimizer:main",
            "train_gait = bioloid_gait.tools.train_gait:main",
        ],
    },
)
