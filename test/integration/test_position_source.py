"""A mission closed on an estimate (fly --position-source mocap): the flight is as deterministic as
one on the ground truth, holds its position, and the fused estimate is no worse than what it fuses."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bagsupport import topic_digests
from rosharness import fresh_domain

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
# Measured 2026-12-18: 1.2 cm rms with the 5 mm mocap noise (0.0 cm on the ground truth).
HOLD_RMS_BOUND_M = 0.02


def quadsim(*args: str) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run([QUADSIM, *args], capture_output=True, text=True, timeout=900, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def fly(out: Path, seed: int) -> dict[str, object]:
    fresh_domain()
    quadsim("fly", "--scenario", "hold", "--duration", "4", "--position-source", "mocap", "--seed", str(seed),
            "--out", str(out), "--quiet", "--no-plot")  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert isinstance(summary, dict)
    return summary


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("position_source")
    out = {}
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        summary = fly(root / name, seed)
        assert summary["status"] == "ok", summary
        out[name] = root / name
    return out


def test_a_flight_on_an_estimate_is_deterministic(runs: dict[str, Path]) -> None:
    a, b, c = (topic_digests(runs[k] / "bag") for k in ("a", "b", "c"))
    assert "/mocap/pose" in a and "/estimate/odom" in a
    assert a == b
    assert a["/mocap/pose"] != c["/mocap/pose"] and a["/odom"] != c["/odom"]  # the seed is the estimator's


def test_it_holds_its_position_on_the_estimate(runs: dict[str, Path]) -> None:
    summary = json.loads((runs["a"] / "summary.json").read_text())
    assert summary["steps"] == 2001
    assert 0.0 < summary["position_rms_error_m"] < HOLD_RMS_BOUND_M


def test_the_fused_estimate_is_no_worse_than_the_measurements(runs: dict[str, Path]) -> None:
    for topic in ("mocap/pose", "estimate/odom"):
        quadsim("eval", str(runs["a"]), "--estimate", topic)
    scores = json.loads((runs["a"] / "summary.json").read_text())["localisation"]
    mocap, fused = scores["/mocap/pose"], scores["/estimate/odom"]
    assert mocap["associated_poses"] == 121  # 30 Hz for 4 s, on the 2 ms steps
    assert fused["associated_poses"] == 2001
    # 5 mm per axis: about sqrt(3) x 5 = 8.7 mm
    assert 0.006 < mocap["ape_translation_rmse_m"] < 0.012
    assert fused["ape_translation_rmse_m"] <= mocap["ape_translation_rmse_m"]


# Measured 2026-12-18: over the pad at 1 m the tag gives 0.29 cm rms APE, and the hold on it 0.32 cm rms.
PAD_HOLD_BOUND_M = 0.01
PAD_APE_BOUND_M = 0.01


@pytest.fixture(scope="module")
def pad_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("pad")
    for name in ("a", "b"):
        fresh_domain()
        args = ["--scenario", "pad_hover", "--world", "fiducials", "--sensors", "camera_down"]
        args += ["--position-source", "fiducial", "--duration", "3", "--out", str(root / name), "--quiet", "--no-plot"]
        quadsim("fly", *args)
    return root / "a", root / "b"


def test_a_hover_over_the_pad_on_the_fiducial_estimate_alone(pad_runs: tuple[Path, Path]) -> None:
    run = pad_runs[0]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["steps"] == 1501
    assert summary["position_rms_error_m"] < PAD_HOLD_BOUND_M
    quadsim("eval", str(run), "--estimate", "fiducial/pose")
    score = json.loads((run / "summary.json").read_text())["localisation"]["/fiducial/pose"]
    assert score["estimate_poses"] == 91  # every frame of 3 s at 30 Hz saw the tag
    assert score["ape_translation_rmse_m"] < PAD_APE_BOUND_M


def test_a_vision_in_the_loop_flight_is_deterministic(pad_runs: tuple[Path, Path]) -> None:
    a, b = (topic_digests(run / "bag") for run in pad_runs)
    assert "/fiducial/pose" in a and "/camera/image_raw" in a
    assert a == b
