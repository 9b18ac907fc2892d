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
    assert len(plain) >= 7
    assert topic_digests(tmp_path / "viewed" / "bag") == plain
