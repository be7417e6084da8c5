"""ament_python package of the aero_rig nodes, physics core, bag I/O and analysis."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "aero_rig_nodes"

# ros2 run aero_rig_nodes <name>  ->  module:function
EXECUTABLES = {
    "road_post": "aero_rig_nodes.nodes.road_post:main",
    "quarter_car_plant": "aero_rig_nodes.nodes.quarter_car_plant:main",
    "car_plant": "aero_rig_nodes.nodes.car_plant:main",
    "aero_load": "aero_rig_nodes.nodes.aero_load:main",
    "bag_logger": "aero_rig_nodes.nodes.bag_logger:main",
    "live_bridge": "aero_rig_nodes.nodes.live_bridge:main",
    "physics_report": "aero_rig_nodes.cli.physics_report:main",
    "bringup": "aero_rig_nodes.cli.bringup:main",
    "rig_report": "aero_rig_nodes.cli.rig_report:main",
    "discrepancy": "aero_rig_nodes.cli.discrepancy:main",
    "demo": "aero_rig_nodes.cli.demo:main",
    "track_replay": "aero_rig_nodes.cli.track_replay:main",
    "study": "aero_rig_nodes.cli.study:main",
    "rig_loop": "aero_rig_nodes.cli.rig_loop:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/studies", glob("config/studies/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="aero_rig developers",
    description="7-post shaker rig emulator with transient aerodynamics",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"{k} = {v}" for k, v in EXECUTABLES.items()],
    },
)
