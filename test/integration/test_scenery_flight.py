"""A flight into a scenery object: the simulator names the object in a collision event, and end_on ends the run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def test_flying_into_a_box_is_a_collision_with_it(tmp_path: Path) -> None:
    # The checkerboard world's box 1 stands at (4, 1.5), 1 m a side: fly at it at 0.5 m height.
    (tmp_path / "at_the_box.txt").write_text("2.0 2.5 1.5 0.5 0\n4.0 4.0 1.5 0.5 0\n")
    args = [QUADSIM, "fly", "--world", "checkerboard", "--waypoints", str(tmp_path / "at_the_box.txt")]
    done = subprocess.run(
        [*args, "--out", str(tmp_path / "run"), "--no-plot", "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ),
    )
    assert done.returncode == 4, done.stderr[-2000:]  # ended by end_on, as a crash would be
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "collision"
    (event,) = summary["events"]
    assert event["name"] == "collision" and "touched the world's box 1" in event["message"]
    assert 2.0 < event["stamp"] < 6.0  # on the way from the first waypoint to the box


def test_a_start_inside_an_object_is_refused_before_anything_starts(tmp_path: Path) -> None:
    (tmp_path / "in_the_pole.txt").write_text("2.0 3.0 -1.0 1.0 0\n")  # the checkerboard's pole 3
    args = [QUADSIM, "fly", "--world", "checkerboard", "--waypoints", str(tmp_path / "in_the_pole.txt")]
    done = subprocess.run(
        [*args, "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ),
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1] == (
        "quadsim fly: error: the vehicle would start inside the world's pole 3 (checkerboard) at [3, -1, 1] m: "
        "move it or the object"
    )
    assert not (tmp_path / "run").exists()
