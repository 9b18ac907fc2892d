"""fly --view flies the same flight: the paper's test with and without the live view, bag against bag."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from bagsupport import topic_digests
from rosharness import fresh_domain

from quad_tools.netports import free_port

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def _fly(out: Path, *extra: str) -> None:
    args = [QUADSIM, "fly", "--out", str(out), "--quiet", "--no-plot", "--gyro-noise", "0.01", "--seed", "3", *extra]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_the_live_view_changes_no_message_of_the_flight(tmp_path: Path) -> None:
    _fly(tmp_path / "plain")
    fresh_domain()
    view = ["--view", "--web-port", str(free_port()), "--grpc-port", str(free_port()), "--view-linger", "0"]
    _fly(tmp_path / "viewed", *view)
    assert (tmp_path / "viewed" / "view.rrd").stat().st_size > 0
    plain = topic_digests(tmp_path / "plain" / "bag")
    assert len(plain) >= 10  # with /tf, /tf_static and /robot_description
    assert topic_digests(tmp_path / "viewed" / "bag") == plain


def test_a_camera_flights_view_holds_its_colour_and_depth_frames(tmp_path: Path) -> None:
    """A step's colour and depth frames come together; the view keeps both (it once dropped every depth frame)."""
    import re

    import rerun as rr

    view = ["--view", "--web-port", str(free_port()), "--grpc-port", str(free_port()), "--view-linger", "0"]
    _fly(tmp_path / "camera", "--sensors", "camera", "--world", "checkerboard", "--duration", "1", *view)
    schema = str(rr.chunk.RrdReader(tmp_path / "camera" / "view.rrd").store().schema())
    paths = set(re.findall(r"/camera/quad/[a-z]+", schema))
    assert paths == {"/camera/quad/image", "/camera/quad/depth"}
    assert "/world/quad/model/rotor_0" in schema  # drawn from robot_description's rotor links
