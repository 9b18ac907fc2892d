"""A campaign flight's sensor suite: the sweep's suite with the point's camera, written and read back."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from quad_sim.sensors.sensor_config import load_sensors
from quad_tools.campaign.sensors import SENSORS, write_camera_suite
from quad_tools.errors import CliError


def test_the_point_sets_the_width_at_the_suites_aspect_and_the_noise(tmp_path: Path) -> None:
    path = tmp_path / SENSORS
    suite = write_camera_suite(
        path, "camera", {"camera.width": 160, "camera.colour_noise": 4, "camera.depth_noise": 0.002}
    )
    assert (suite.camera.width, suite.camera.height) == (160, 120)
    assert (suite.camera.colour_noise, suite.camera.depth_noise) == (4.0, 0.002)
    base = load_sensors("camera")
    # Nothing else changed: the field of view (so the focal length halves), the rate, the mount, the IMU.
    unchanged = dataclasses.replace(suite.camera, width=320, height=240, colour_noise=0.0, depth_noise=0.0)
    assert unchanged == base.camera and (suite.imu, suite.gps, suite.baro) == (base.imu, base.gps, base.baro)
    assert load_sensors(path) == suite  # an ordinary file: quadsim fly --sensors flies it again
    assert path.read_text().startswith("# camera (")


def test_a_point_without_a_width_keeps_the_suites_image(tmp_path: Path) -> None:
    suite = write_camera_suite(tmp_path / SENSORS, "camera_down", {"camera.colour_noise": 2})
    base = load_sensors("camera_down").camera
    assert (suite.camera.width, suite.camera.height, suite.camera.mount_rpy) == (
        base.width,
        base.height,
        base.mount_rpy,
    )


@pytest.mark.parametrize(
    ("base", "camera", "match"),
    [
        ("ideal", {"camera.width": 160}, r"ideal\.yaml: the grid sets camera.width, and this suite has no camera$"),
        (
            "camera",
            {"camera.width": 330},
            r"^camera.width 330: the suite's 320x240 image at that width is 247.5 pixels",
        ),
        ("camera", {"camera.colour_noise": -3}, r"camera\.colour_noise = -3 levels is out of range"),
        ("nosuch", {"camera.width": 160}, r"nosuch"),
    ],
)
def test_a_suite_the_point_cannot_have_is_one_line(
    tmp_path: Path, base: str, camera: dict[str, float], match: str
) -> None:
    with pytest.raises(CliError, match=match):
        write_camera_suite(tmp_path / SENSORS, base, camera)
