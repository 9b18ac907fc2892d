"""quadsim sweep over the position loop's gains on the circle: its rows carry the tracking figures.

Each flight's position gains reach its position_node (the figures differ with the gains), and a
flight flown again alone with that flight's two gains files gives the same figures.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
TRACKING = ("position_rms_error_m", "position_max_error_m", "altitude_max_error_m", "path_length_m")


def quadsim(*args: str, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    return subprocess.run([QUADSIM, *args], capture_output=True, text=True, timeout=timeout, env=dict(os.environ))


def test_a_sweep_over_two_position_gains_writes_the_tracking_columns(tmp_path: Path) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: circle\nduration: 8\ngrid:\n  position.kp: [0.8, 0.95]\n  position.vel_kp: [1.8, 2.2]\n")
    out = tmp_path / "sweep"
    done = quadsim("sweep", str(spec), "--workers", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr[-3000:]
    with (out / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["position.kp"], r["position.vel_kp"]) for r in rows] == [
        ("0.8", "1.8"), ("0.8", "2.2"), ("0.95", "1.8"), ("0.95", "2.2")
    ]  # fmt: skip
    for row in rows:
        assert row["status"] == "ok"
        assert float(row["tracking_from_s"]) == pytest.approx(7.2832, abs=1e-4)
        assert 0.0 < float(row["position_rms_error_m"]) < 0.01  # millimetres on the circle
        assert float(row["path_length_m"]) > 6.0
    assert len({row["position_rms_error_m"] for row in rows}) == 4  # each flight flew its own gains
    first = out / rows[0]["flight"]
    alone = quadsim(
        "fly", "--scenario", "circle", "--duration", "8", "--quiet", "--no-record", "--no-plot",
        "--gains", str(first / "gains.yaml"), "--position-gains", str(first / "position_gains.yaml"),
        "--out", str(tmp_path / "alone"),
    )  # fmt: skip
    assert alone.returncode == 0, alone.stderr[-2000:]
    summary = json.loads((tmp_path / "alone" / "summary.json").read_text())
    assert {k: rows[0][k] for k in TRACKING} == {k: str(summary[k]) for k in TRACKING}
