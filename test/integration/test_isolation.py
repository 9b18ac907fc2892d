"""Two simulators on two DDS domains at the same time never see each other."""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from clisim import QUADSIM, quadsim
from rosharness import another_domain, fresh_domain

pytestmark = pytest.mark.integration


@contextmanager
def sim(name: str, domain: int, x: float, log: Path) -> Iterator[subprocess.Popen[bytes]]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    args = [QUADSIM, "run", "quad_sim", "sim_node", "--ros-args", "-r", f"__node:={name}"]
    args += ["-p", "lockstep:=false", "-p", f"initial_position:=[{x}, 0.0, 1.0]", "-p", "initial_rotor_speed:=411.64"]
    with log.open("wb") as out:
        proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            yield proc
        finally:
            if proc.poll() is None:
                proc.send_signal(2)
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def test_two_domains_at_once_do_not_see_each_other(tmp_path: Path) -> None:
    a = fresh_domain()
    b = another_domain()
    assert a != b
    with sim("sim_a", a, 1.0, tmp_path / "a.log") as pa, sim("sim_b", b, -1.0, tmp_path / "b.log") as pb:
        env_a = {**os.environ, "ROS_DOMAIN_ID": str(a)}
        env_b = {**os.environ, "ROS_DOMAIN_ID": str(b)}
        nodes_a = quadsim("node", "list", env=env_a)
        nodes_b = quadsim("node", "list", env=env_b)
        # Each domain's odometry is its own vehicle's: x = +1 on a, -1 on b, in every message seen.
        echo_a = quadsim("topic", "echo", "/odom", "--field", "pose.pose.position.x", "--once", env=env_a)
        echo_b = quadsim("topic", "echo", "/odom", "--field", "pose.pose.position.x", "--once", env=env_b)
        assert pa.poll() is None and pb.poll() is None, (tmp_path / "a.log").read_text()
    assert nodes_a.code == 0 and nodes_b.code == 0, nodes_a.stderr + nodes_b.stderr
    assert "/sim_a" in nodes_a.stdout.split() and "/sim_b" not in nodes_a.stdout.split()
    assert "/sim_b" in nodes_b.stdout.split() and "/sim_a" not in nodes_b.stdout.split()
    assert float(echo_a.stdout.split()[0]) == pytest.approx(1.0, abs=1e-3), echo_a
    assert float(echo_b.stdout.split()[0]) == pytest.approx(-1.0, abs=1e-3), echo_b
