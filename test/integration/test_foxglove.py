"""``quadsim bridge`` beside a lockstep ``quadsim fly``: what a Foxglove client that joins mid-flight receives.

The client is a plain ``websockets`` one speaking the protocol (subprotocol foxglove.sdk.v1), so
the test reads the wire, not the SDK's idea of it. Everything it receives is checked against the
run's own bag: the same z at the same stamp, log times and the server's time on /clock's steps.
Timeouts are hang guards, never pass criteria.
"""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import websockets
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosharness import wait_for
from websockets.typing import Subprotocol

from quad_tools.bag.bagfile import iter_messages, load
from quad_tools.bag.typed_reader import stamp_ns
from quad_tools.bridge.wire import SUBPROTOCOL, MessageFrame, TimeFrame, advertised, decode_frame, subscribe
from quad_tools.netports import free_port

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
# Long enough that the client, which subscribes once the server's time passes JOIN_AT, joins
# well inside the flight (the 6 s test takes 2-3 s of wall time composed, more with a reader
# outside); the paper's scenario holds its last setpoint after 6 s.
DURATION = "12"
JOIN_AT = 1_000_000_000  # ns of sim time
SIM_LIMIT = 30_000_000_000  # every time the bridge sends is sim time: below this, far below any wall time


def start(procs: list[subprocess.Popen[bytes]], args: list[str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [QUADSIM, *args],
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
            start_new_session=True,
        )
    procs.append(proc)
    return proc


def start_bridge(procs: list[subprocess.Popen[bytes]], tmp_path: Path) -> tuple[int, Path]:
    port = free_port()
    log = tmp_path / "bridge.log"
    bridge = start(procs, ["bridge", "--port", str(port)], log)
    wait_for(
        lambda: f"Foxglove bridge on ws://127.0.0.1:{port}" in log.read_text() or bridge.poll() is not None,
        timeout=60,
        what="the bridge's URL line",
    )
    assert bridge.poll() is None, log.read_text()
    return port, log


def start_fly(procs: list[subprocess.Popen[bytes]], out: Path, *extra: str) -> subprocess.Popen[bytes]:
    args = ["fly", "--no-plot", "--quiet", "--out", str(out), "--duration", DURATION, *extra]
    return start(procs, args, out.with_suffix(".log"))


def start_fly_with_bridge(procs: list[subprocess.Popen[bytes]], out: Path) -> tuple[int, subprocess.Popen[bytes]]:
    """``fly --foxglove PORT``: the bridge in the flight's own process, on its listener node."""
    port = free_port()
    fly = start_fly(procs, out, "--foxglove", str(port))
    log = out.with_suffix(".log")
    wait_for(
        lambda: f"Foxglove bridge on ws://127.0.0.1:{port}" in log.read_text() or fly.poll() is not None,
        timeout=60,
        what="fly's bridge line",
    )
    assert fly.poll() is None, log.read_text()
    return port, fly


@dataclass
class Watched:
    channels: dict[str, int] = field(default_factory=dict)  # topic -> channel id, as advertised
    frames: dict[str, list[MessageFrame]] = field(default_factory=dict)  # topic -> what arrived
    times: list[int] = field(default_factory=list)  # every time frame, in order
    joined_at: int = -1  # the server's time when the client subscribed


async def watch(port: int, fly: subprocess.Popen[bytes], topics: tuple[str, ...], *, abort: bool = False) -> Watched:
    """Connect, subscribe to ``topics`` (those advertised) once the time passes JOIN_AT, read until fly ends.

    ``abort``: drop the TCP connection without a close handshake right after subscribing, as a
    client that crashes does.
    """
    seen = Watched()
    by_subscription: dict[int, str] = {}
    deadline = time.monotonic() + 600  # hang guard
    async with websockets.connect(
        f"ws://127.0.0.1:{port}", subprotocols=[Subprotocol(SUBPROTOCOL)], proxy=None, max_size=None, close_timeout=1
    ) as ws:
        while time.monotonic() < deadline:
            try:
                message = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except TimeoutError:
                if fly.poll() is not None:
                    break  # the flight is over and nothing more came for 0.5 s
                continue
            except websockets.ConnectionClosed:
                break  # fly --foxglove: the bridge closed with the flight
            if isinstance(message, str):
                seen.channels.update({t: c["id"] for t, c in advertised(message).items()})
            else:
                frame = decode_frame(message)
                if isinstance(frame, TimeFrame):
                    seen.times.append(frame.time)
                else:
                    seen.frames.setdefault(by_subscription[frame.subscription], []).append(frame)
            wanted = {t: c for t, c in seen.channels.items() if t in topics and t not in by_subscription.values()}
            if seen.times and seen.times[-1] >= JOIN_AT and wanted and (seen.joined_at < 0 or not abort):
                first = len(by_subscription) + 1
                ids = {first + i: channel for i, channel in enumerate(wanted.values())}
                by_subscription.update({first + i: topic for i, topic in enumerate(wanted)})
                await ws.send(subscribe(ids))
                if seen.joined_at < 0:
                    seen.joined_at = seen.times[-1]
                if abort:
                    assert ws.transport is not None
                    ws.transport.abort()
                    return seen
    return seen


def bag_messages(bag: Path) -> dict[str, list[bytes]]:
    found: dict[str, list[bytes]] = {}
    for message in iter_messages(load(bag)):
        found.setdefault(message.topic, []).append(message.data)
    return found


def clock_stamps(bag: dict[str, list[bytes]]) -> set[int]:
    from rosgraph_msgs.msg import Clock

    return {stamp_ns(deserialize_message(data, Clock).clock) for data in bag["/clock"]}


def finished_ok(fly: subprocess.Popen[bytes], out: Path) -> dict[str, object]:
    wait_for(lambda: fly.poll() is not None, timeout=600, what="the flight to end")
    assert fly.returncode == 0, out.with_suffix(".log").read_text()
    summary: dict[str, object] = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["steps"] == int(float(DURATION) * 500) + 1  # every step of the flight, 500 Hz
    return summary


@pytest.mark.parametrize("where", ["quadsim bridge", "fly --foxglove"])
def test_a_client_joining_mid_flight_gets_the_bags_odometry_on_sim_time(
    procs: list[subprocess.Popen[bytes]], tmp_path: Path, where: str
) -> None:
    out = tmp_path / "run"
    if where == "quadsim bridge":
        port, bridge_log = start_bridge(procs, tmp_path)
        fly = start_fly(procs, out)
    else:
        port, fly = start_fly_with_bridge(procs, out)
    watched = asyncio.run(watch(port, fly, ("/odom", "/tf")))
    finished_ok(fly, out)
    if where == "quadsim bridge":
        assert procs[0].poll() is None, bridge_log.read_text()  # the bridge serves on after the flight

    bag = bag_messages(out / "bag")
    clocks = clock_stamps(bag)
    z_at: dict[int, float] = {}
    for data in bag["/odom"]:
        odom = deserialize_message(data, Odometry)
        z_at.setdefault(stamp_ns(odom.header.stamp), odom.pose.pose.position.z)

    # Joined mid-flight: the first odometry received is well after the start.
    assert watched.joined_at >= JOIN_AT
    odoms = watched.frames["/odom"]
    stamps = [stamp_ns(deserialize_message(f.data, Odometry).header.stamp) for f in odoms]
    # Well after the start, not the run from step 0. Not always after JOIN_AT itself: /clock and
    # odom reach the bridge through two readers, and on a loaded machine odom lags (the first
    # came 0.95 s, 25 steps, behind the 1 s the client joined at, with two suites at once).
    assert stamps[0] >= JOIN_AT // 2
    assert stamps[-1] == int(float(DURATION) * 1e9)
    # In order (a slow client may miss some). A stamp may come twice: lockstep re-sends the step it
    # waits on every 0.1 s of wall time, and on a loaded machine a step can wait that long (two
    # suites at once here: 7 of 2000 came twice). A re-send is the same message, checked below.
    assert stamps == sorted(stamps)
    for frame, stamp in zip(odoms, stamps, strict=True):
        odom = deserialize_message(frame.data, Odometry)
        assert odom.pose.pose.position.z == z_at[stamp], stamp
        # The log time is the step the message came in: the newest /clock the bridge had
        # received, sim time (a wall time would be ~1.8e18 ns). Over DDS /clock and odom reach
        # the bridge through two readers, so that step is mostly the odometry's own stamp but
        # can be a neighbour (docs/foxglove.md has the measured spread).
        assert frame.log_time in clocks and frame.log_time < SIM_LIMIT
    log_times = [f.log_time for f in odoms]
    assert log_times == sorted(log_times)  # the bridge's clock never goes back
    own = sum(f.log_time == s for f, s in zip(odoms, stamps, strict=True))
    spread = max(abs(f.log_time - s) for f, s in zip(odoms, stamps, strict=True)) / 1e6
    print(f"odometry: {len(odoms)} from {stamps[0] / 1e9:.3f} s, {own} at their own step, at most {spread:.0f} ms off")

    # The server's time: every /clock as it came, never backwards, each a step of the run.
    assert watched.times == sorted(watched.times)
    assert set(watched.times) <= clocks
    assert watched.times[-1] == int(float(DURATION) * 1e9)

    # The simulator's transforms: what a viewer places the vehicle with, the bag's own.
    tf_at: dict[tuple[int, str], tuple[float, float, float]] = {}
    for data in bag["/tf"]:
        for key, xyz in transforms(data):
            tf_at.setdefault(key, xyz)
    tfs = watched.frames["/tf"]
    assert tfs
    for frame in tfs:
        pairs = transforms(frame.data)
        assert pairs
        for key, xyz in pairs:
            assert tf_at[key] == xyz, key
        assert frame.log_time in clocks and frame.log_time < SIM_LIMIT
    print(f"/tf checked: {len(tfs)} messages")


def transforms(data: bytes) -> list[tuple[tuple[int, str], tuple[float, float, float]]]:
    """(stamp, child frame) -> translation of each transform of a serialized tf2_msgs/TFMessage."""
    from tf2_msgs.msg import TFMessage

    found = []
    for t in deserialize_message(data, TFMessage).transforms:
        v = t.transform.translation
        found.append(((stamp_ns(t.header.stamp), t.child_frame_id), (v.x, v.y, v.z)))
    return found


def test_the_flight_with_its_own_bridge_is_the_flight_without(
    procs: list[subprocess.Popen[bytes]], tmp_path: Path
) -> None:
    """fly --foxglove, a client subscribed to everything mid-flight: the same bag, message for message."""
    from bagsupport import topic_digests
    from rosharness import fresh_domain

    plain = start_fly(procs, tmp_path / "plain")
    finished_ok(plain, tmp_path / "plain")
    fresh_domain()
    out = tmp_path / "bridged"
    port, fly = start_fly_with_bridge(procs, out)
    watched = asyncio.run(watch(port, fly, ("/odom", "/clock", "/tf", "/imu/data_raw", "/command/motor_speed")))
    finished_ok(fly, out)
    assert watched.frames.get("/odom")
    a = topic_digests(tmp_path / "plain" / "bag")
    assert len(a) >= 10 and topic_digests(out / "bag") == a


def test_a_client_that_drops_mid_flight_changes_nothing(procs: list[subprocess.Popen[bytes]], tmp_path: Path) -> None:
    port, bridge_log = start_bridge(procs, tmp_path)
    out = tmp_path / "run"
    fly = start_fly(procs, out)
    dropped = asyncio.run(watch(port, fly, ("/odom", "/clock", "/imu/data_raw", "/motor_speeds"), abort=True))
    assert dropped.joined_at >= JOIN_AT
    assert fly.poll() is None  # it dropped while the flight was still on
    finished_ok(fly, out)
    # The bridge lived through it and still serves: a new client is greeted.
    assert procs[0].poll() is None, bridge_log.read_text()
    assert asyncio.run(greeting(port))["op"] == "serverInfo"


async def greeting(port: int) -> dict[str, object]:
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[Subprotocol(SUBPROTOCOL)], proxy=None) as ws:
        first = await asyncio.wait_for(ws.recv(), timeout=60)
    assert isinstance(first, str)
    info: dict[str, object] = json.loads(first)
    return info
