"""Lockstep is deterministic: the same config and seed give the same message bytes, run after run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from bagsupport import topic_digests
from rosharness import fresh_domain

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def fly(out: Path, seed: int) -> None:
    args = [QUADSIM, "fly", "--duration", "1", "--out", str(out), "--quiet", "--no-plot"]
    args += ["--gyro-noise", "0.01", "--accel-noise", "0.05", "--seed", str(seed)]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr


def digests(bag: Path) -> dict[str, str]:
    return topic_digests(bag)


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, str]]:
    root = tmp_path_factory.mktemp("determinism")
    out = {}
    for name, seed in (("a", 7), ("b", 7), ("other_seed", 8)):
        fresh_domain()  # no run sees the previous one's endpoints while their leases last
        fly(root / name, seed)
        out[name] = digests(root / name / "bag")
    return out


def test_same_seed_gives_identical_messages(runs: dict[str, dict[str, str]]) -> None:
    assert len(runs["a"]) == 10  # the chain's 7 topics, /tf, /tf_static and /robot_description
    assert runs["a"] == runs["b"]


def test_another_seed_changes_the_noise_and_what_follows_from_it(runs: dict[str, dict[str, str]]) -> None:
    a, c = runs["a"], runs["other_seed"]
    assert a["/imu/data_raw"] != c["/imu/data_raw"]  # the noise itself
    for topic in ("/imu/data", "/command/motor_speed", "/odom", "/motor_speeds"):
        assert a[topic] != c[topic]  # the filter, the controller and the flight respond to it
    assert a["/clock"] == c["/clock"] and a["/setpoint"] == c["/setpoint"]  # time and scenario do not
