"""ament_python package quad_estimators: built by colcon in ros_ws/, installed editable in .venv/."""

from setuptools import find_packages, setup

PACKAGE = "quad_estimators"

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
    description="Baseline estimators for the localisation bench: AprilTags, RGB-D odometry (OpenCV), motion capture",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "fiducial_node = quad_estimators.fiducial_node:main",
            "mocap_node = quad_estimators.mocap_node:main",
            "rgbd_odometry_node = quad_estimators.rgbd_odometry_node:main",
        ]
    },
)
