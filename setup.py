"""ament_python package definition for space_docking."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "space_docking"

# Every node is an executable of its own, so `ros2 run space_docking NODE` works
# in a colcon workspace (setup.cfg puts them in lib/space_docking) and the same
# names are on PATH after `pip install`.
NODES = {
    "plant_simulator": "space_docking.nodes.plant_simulator:main",
    "apm_control1": "space_docking.nodes.apm_controller:main_control1",
    "apm_control2": "space_docking.nodes.apm_controller:main_control2",
    "apm_control0": "space_docking.nodes.apm_controller:main_control0",
    "joint_hold": "space_docking.nodes.apm_controller:main_joint_hold",
    "bag_recorder": "space_docking.nodes.bag_recorder:main",
    "ik_trajectory": "space_docking.nodes.ik_trajectory:main",
    "pd_controller": "space_docking.nodes.tracking_controllers:main_pd",
    "pd_feedforward_controller": "space_docking.nodes.tracking_controllers:main_pd_feedforward",
    "feedback_linearization_controller":
        "space_docking.nodes.tracking_controllers:main_feedback_linearization",
    "sliding_mode_controller": "space_docking.nodes.tracking_controllers:main_sliding_mode",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the compiled step's source, built on the user's machine (space-docking native build)
    package_data={"space_docking.models": ["native.cpp"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml") + glob("config/*.urdf")
                                          + glob("config/*.json"))),
        # third-party robot descriptions, each with its LICENSE and NOTICE
        (f"share/{PACKAGE}/config/robots/panda", sorted(glob("config/robots/panda/*"))),
        (f"share/{PACKAGE}/config/campaigns", sorted(glob("config/campaigns/*.yaml"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    python_requires=">=3.10",
    install_requires=["setuptools", "numpy", "scipy", "pyyaml", "mcap", "matplotlib",
                      "pin"],  # Pinocchio: the URDF models' dynamics
    extras_require={
        # ROS 2 from PyPI wheels, for machines without a ROS 2 install; in a
        # colcon workspace over a ROS 2 underlay these come from the underlay.
        "ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"],
        # Eigen's headers, to build the URDF plants' compiled step (space-docking native
        # build; Pinocchio's headers come with pin)
        "native": ["cmeel-eigen"],
        # campaigns of many runs (space-docking campaign) on Dask
        "campaign": ["dask[distributed]"],
        # mujoco: an independent engine for the URDF models' 3-D dynamics (test only);
        # dask: the campaign tests
        "test": ["pytest", "pin", "rosbags", "colcon-common-extensions", "mujoco",
                 "dask[distributed]"],
    },
    zip_safe=True,
    maintainer="space_docking developers",
    maintainer_email="dev@space-docking.invalid",
    description="APM soft docking of free-floating space structures and "
    "trajectory control of manipulators, as ROS 2 nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"{name}={target}" for name, target in NODES.items()]
        + ["space-docking=space_docking.cli:main"],
    },
)
