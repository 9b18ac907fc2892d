"""ament_python package quad_controller: built by colcon in ros_ws/, installed editable in .venv/."""

from setuptools import find_packages, setup

PACKAGE = "quad_controller"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description=(
        "Complementary filter, PID altitude/attitude controller, position loop, mixer, "
        "scenario setpoints and references as ROS 2 nodes"
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "filter_node = quad_controller.filter_node:main",
            "pid_node = quad_controller.pid_node:main",
            "setpoint_node = quad_controller.setpoint_node:main",
            "position_node = quad_controller.position_node:main",
            "trajectory_node = quad_controller.trajectory_node:main",
            "fusion_node = quad_controller.fusion_node:main",
        ]
    },
)
