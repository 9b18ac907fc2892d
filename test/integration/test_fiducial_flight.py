"""fiducial_node beside a camera flight: started the way ``ros2 run`` starts it, it answers the
frames of ``quadsim fly --world fiducials --sensors camera`` with fiducial/pose, and fly's bag
(read with the independent mcap reader) holds one estimate per frame, on the frame's stamp,
close to the ground truth of that stamp."""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from bagsupport import read_mcap
from clisim import QUADSIM, quadsim
from rosharness import wait_for

pytestmark = pytest.mark.integration


def test_the_node_estimates_every_frame_of_a_camera_flight(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    log = tmp_path / "fiducial_node.log"
    procs.append(
        subprocess.Popen(
            [QUADSIM, "run", "quad_estimators", "fiducial_node", "--ros-args", "-p", "use_sim_time:=true"],
            stdout=log.open("wb"),
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env=dict(os.environ),
        )
    )
    wait_for(lambda: "fiducial estimator: 4 tags of fiducials" in log.read_text(), timeout=60, what="fiducial_node")
    run = tmp_path / "run"
    args = ["fly", "--world", "fiducials", "--sensors", "camera", "--duration", "2", "--out", str(run)]
    result = quadsim(*args, guard=300.0)
    assert result.code == 0, result.stderr[-2000:]
    bag = next((run / "bag").glob("*.mcap"))
    back = read_mcap(bag, decode=("/fiducial/pose", "/odom", "/camera/image_raw"))
    frames = [m.header.stamp for m in back.decoded["/camera/image_raw"]]
    poses = back.decoded.get("/fiducial/pose", [])
    assert back.types["/fiducial/pose"] == "geometry_msgs/msg/PoseWithCovarianceStamped"
    # Every frame has a tag in view on this flight, so every answer is a fix; the node's last
    # answers can come after fly's recorder has closed the bag, so the last frame may be
    # missing (measured: none were).
    assert len(frames) == 61 and len(poses) >= len(frames) - 1, (len(frames), len(poses), log.read_text()[-2000:])
    assert all(msg.pose.covariance[0] > 0 for msg in poses)
    odom = {(m.header.stamp.sec, m.header.stamp.nanosec): m.pose.pose.position for m in back.decoded["/odom"]}
    stamps = {(s.sec, s.nanosec) for s in frames}
    errors = []
    for msg in poses:
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert stamp in stamps and msg.header.frame_id == "odom"
        p, t = msg.pose.pose.position, odom[stamp]
        errors.append(math.dist((p.x, p.y, p.z), (t.x, t.y, t.z)))
        cov = np.array(msg.pose.covariance).reshape(6, 6)
        assert np.allclose(cov, cov.T) and np.linalg.eigvalsh(cov).min() > 0
    # Measured on this flight (docs/localisation.md): median 1.50 cm, max 12.21 cm (in the roll doublet).
    assert float(np.median(errors)) < 0.02 and max(errors) < 0.13


def test_the_hold_closed_on_the_fiducial_estimate_holds(tmp_path: Path) -> None:
    """fly --position-source fiducial: the position loop on fusion_node's estimate of fiducial/pose."""
    run = tmp_path / "hold"
    args = ["fly", "--scenario", "hold", "--duration", "4", "--position-source", "fiducial", "--sensors", "camera",
            "--world", "fiducials", "--out", str(run), "--quiet", "--no-plot"]  # fmt: skip
    result = quadsim(*args, guard=600.0)
    assert result.code == 0, result.stderr[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    # Measured 2026-12-18 (docs/localisation.md): 1.66 cm rms from 2 s on, 121 of 121 frames a fix.
    assert summary["status"] == "ok" and summary["steps"] == 2001
    assert 0.0 < summary["position_rms_error_m"] < 0.02
    back = read_mcap(next((run / "bag").glob("*.mcap")), decode=("/fiducial/pose",))
    poses = back.decoded["/fiducial/pose"]
    assert len(poses) == 121 and all(msg.pose.covariance[0] > 0 for msg in poses)
