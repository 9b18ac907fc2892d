"""The camera's render worker in real flights: the reference's frames, and no process left on any way out.

test_camera.py checks the frames of the default flight (in process, the reference) against
the poses of their stamps; here the same flight with a worker (--camera-workers 1) must give
the same frames, and the worker must be gone after a normal end, Ctrl-C, and its own death.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from bagsupport import topic_digests
from rosbags.highlevel import AnyReader
from rosharness import fresh_domain

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
WORKER = "quad_sim.world.render_worker"


def workers_of(mark: str) -> list[int]:
    """Live render workers started under the environment mark ``mark`` (whoever their parent is now)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if WORKER.encode() not in (entry / "cmdline").read_bytes():
                continue
            if f"QUADSIM_TEST_MARK={mark}".encode() not in (entry / "environ").read_bytes():
                continue
            if (entry / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                continue
        except OSError:
            continue
        found.append(int(entry.name))
    return found


def start(out: Path, mark: str, *extra: str) -> subprocess.Popen[str]:
    fresh_domain()
    args = [QUADSIM, "fly", "--sensors", "camera", "--world", "checkerboard", "--out", str(out), "--quiet"]
    return subprocess.Popen(
        [*args, "--no-plot", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "QUADSIM_TEST_MARK": mark},
    )


def wait_for_worker(proc: subprocess.Popen[str], mark: str, timeout: float = 120.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = workers_of(mark)
        if found:
            return found[0]
        assert proc.poll() is None, proc.communicate()[1]
        time.sleep(0.1)
    raise AssertionError(f"no render worker within {timeout:g} s")


def images(bag: Path) -> dict[tuple[str, int], bytes]:
    out = {}
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic.startswith("/camera/") and "info" not in c.topic]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            out[(conn.topic, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)] = bytes(msg.data)
    return out


def log(bag: Path) -> list[tuple[str, int, str]]:
    """Every message in the bag's order: topic, log time (the sim time it was published at), a digest.

    As bagsupport.topic_digests does, a message equal to the one before it on its topic (a re-send
    of step 0 while discovery completes, as many as the wall clock made) is left out."""
    out, last = [], {}
    with AnyReader([bag]) as reader:
        for c, t, raw in reader.messages():
            if last.get(c.topic) == raw:
                continue
            last[c.topic] = raw
            out.append((c.topic, t, hashlib.sha256(raw).hexdigest()))
    return out


def publication_delays_ms(bag: Path) -> dict[int, float]:
    """Per colour frame: its stamp (ns) -> how much later (ms of sim time) the bag logged it."""
    out = {}
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic == "/camera/image_raw"]
        for conn, t, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            out[stamp] = (t - stamp) / 1e6
    return out


def test_the_worker_flies_the_reference_frames_a_fixed_delay_later_and_is_gone_after_the_end(tmp_path: Path) -> None:
    mark = uuid.uuid4().hex
    runs = {}
    one = ("--camera-workers", "1")
    for name, extra in (("reference", ()), ("worker", one), ("again", one)):
        proc = start(tmp_path / name, mark, "--duration", "0.5", *extra)
        try:
            _, err = proc.communicate(timeout=600)
        finally:
            proc.kill()
        assert proc.returncode == 0, err
        runs[name] = images(tmp_path / name / "bag")
    assert len(runs["reference"]) == 2 * 16  # colour and depth, 30 Hz on [0, 0.5] s
    assert runs["worker"] == runs["reference"]  # the same frames, stamped the same
    # Published on their own step in process; 16 steps (32 ms) later with the worker, but for the
    # frame still in flight at the end (stamped 500 ms, the last step), which goes out then.
    assert set(publication_delays_ms(tmp_path / "reference" / "bag").values()) == {0.0}
    delays = publication_delays_ms(tmp_path / "worker" / "bag")
    assert len(delays) == 16 and delays.pop(500_000_000) == 0.0
    assert set(delays.values()) == {32.0}
    # The whole flight, every topic in the bag's order, is the same on a second run.
    assert log(tmp_path / "worker" / "bag") == log(tmp_path / "again" / "bag")
    assert topic_digests(tmp_path / "worker" / "bag") == topic_digests(tmp_path / "again" / "bag")
    assert workers_of(mark) == []


def test_ctrl_c_stops_the_render_worker(tmp_path: Path) -> None:
    mark = uuid.uuid4().hex
    proc = start(tmp_path, mark, "--duration", "600", "--camera-workers", "1")
    try:
        wait_for_worker(proc, mark)
        time.sleep(1.0)  # flying, frames in flight
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert workers_of(mark) == []


def test_a_render_worker_that_dies_ends_the_flight_with_one_line(tmp_path: Path) -> None:
    mark = uuid.uuid4().hex
    proc = start(tmp_path, mark, "--duration", "600", "--camera-workers", "2")
    try:
        pid = wait_for_worker(proc, mark)
        time.sleep(1.0)
        os.kill(pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode != 0
    assert f"camera render worker (pid {pid}) has gone" in err, err
    assert "Traceback" not in err
    assert workers_of(mark) == []


def test_camera_flights_in_one_process_leave_no_worker_thread_or_descriptor(tmp_path: Path) -> None:
    """A campaign worker flies many flights in one process (test_soak.py, without a camera): with the
    camera each flight starts a render worker, and destroy_node must stop it before the next."""
    from quad_tools.bench.soak import sample
    from quad_tools.campaign.flights import fly_point
    from quad_tools.campaign.spec import Sweep

    sweep = Sweep(
        scenario="paper",
        duration=0.1,
        fly={"sensors": "camera", "world": "checkerboard", "camera-workers": 1},
        grid={},
        seeds=[0, 1, 2, 3],
    )
    domain = os.environ.get("ROS_DOMAIN_ID")
    samples = []
    try:
        for point in sweep.points():
            row = fly_point(sweep, point, tmp_path)
            assert row.get("status") == "ok", row
            assert [pid for pid in _children() if WORKER.encode() in Path(f"/proc/{pid}/cmdline").read_bytes()] == []
            samples.append(sample())
    finally:
        if domain is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = domain
    assert len({s.threads for s in samples[1:]}) == 1, samples
    assert len({s.fds for s in samples[1:]}) == 1, samples


def _children() -> list[int]:
    me = str(os.getpid())
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[1] == me and fields[0] != "Z":
            out.append(int(entry.name))
    return out
