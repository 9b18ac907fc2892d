"""A localisation campaign: quadsim sweep over the camera's width and image noise, VO's APE a column.

Each flight closes its loop on the RGB-D odometry with its own copy of the camera suite; the row's
APE must be the number quadsim eval gives for that flight's bag, the camera must be the point's
(its CameraInfo and its image size), and the image noise must reach the pixels and the estimate.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bagsupport import read_mcap

from quad_sim.sensors.sensor_config import load_sensors

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
APE = "/vo/odom.ape_translation_rmse_m"
SPEC = """\
scenario: circle
duration: 2
fly: {sensors: camera, world: checkerboard, position_source: vo}
grid:
  camera.width: [160]
  camera.colour_noise: [0, 8]
eval: {estimate: vo/odom, align: se3}
record: true
"""


def quadsim(*args: str) -> subprocess.CompletedProcess[str]:
    # The hang guard kills the whole session: Ray's processes are the sweep's children.
    return subprocess.run([QUADSIM, *args], capture_output=True, text=True, timeout=900, env=dict(os.environ))


def first_image(bag: Path) -> np.ndarray:
    read = read_mcap(next(bag.glob("*.mcap")), decode=["/camera/image_raw", "/camera/camera_info"])
    info = read.decoded["/camera/camera_info"][0]
    assert (info.width, info.height) == (160, 120)
    image = read.decoded["/camera/image_raw"][0]
    assert (image.width, image.height) == (160, 120)
    return np.frombuffer(bytes(image.data), np.uint8)


def test_a_sweep_over_the_camera_scores_the_estimate_of_every_flight(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC)
    out = tmp_path / "sweep"
    done = quadsim("sweep", str(spec), "--workers", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr[-3000:]
    assert "2 flights, 0 not ok" in done.stdout, done.stdout
    with (out / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["camera.width"], r["camera.colour_noise"]) for r in rows] == [("160.0", "0.0"), ("160.0", "8.0")]
    apes = []
    for row in rows:
        here = out / row["flight"]
        assert row["status"] == "ok" and not row.get("/vo/odom.eval_error")
        suite = load_sensors(here / "sensors.yaml").camera
        assert (suite.width, suite.height, suite.colour_noise) == (160, 120, float(row["camera.colour_noise"]))
        # The row's figure is quadsim eval's on that flight's bag.
        again = quadsim("eval", str(here), "--estimate", "vo/odom", "--align", "se3", "-o", str(tmp_path / "eval"))
        assert again.returncode == 0, again.stderr
        scored = json.loads((here / "summary.json").read_text())["localisation"]["/vo/odom"]
        assert float(row[APE]) == scored["ape_translation_rmse_m"]
        assert int(row["/vo/odom.associated_poses"]) == scored["associated_poses"] >= 55  # 30 Hz for 2 s
        apes.append(float(row[APE]))
    quiet, noisy = (first_image(out / r["flight"] / "bag") for r in rows)
    diff = noisy.astype(float) - quiet.astype(float)
    assert 6.0 < diff.std() < 10.0  # the same first frame, with noise of 8 levels
    assert apes[0] != apes[1]  # and the noise reached the estimate
