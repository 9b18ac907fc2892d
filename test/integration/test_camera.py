"""The onboard camera in a real flight: frames in lockstep, explained by the pose of their stamp, and in the bag.

The bag is read with rosbags' own reader and deserializer (no code of ours between the file
and the pixels), which is what any other tool would see.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from bagsupport import read_mcap
from rosbags.highlevel import AnyReader
from rosharness import fresh_domain

from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera import Renderer, camera_info, intrinsics, optical_pose
from quad_sim.sensors.raycast import RaycastCamera
from quad_sim.sensors.raycast_scene import scene_of
from quad_sim.sensors.sensor_config import load_sensors

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
DURATION = 1.0  # s: the paper's climb from 1 m has begun, so the view changes from frame to frame
TICK_NS = 2_000_000  # the 500 Hz sensor step


@dataclass
class Recorded:
    """What a flight's bag holds of the camera, by stamp (ns), and the ground truth."""

    rgb: dict[int, bytes]
    depth: dict[int, bytes]
    info: dict[int, object]
    images: list[object]  # every colour and depth message, as deserialized
    odom: dict[int, tuple[tuple[float, ...], tuple[float, ...]]]  # stamp -> (position, orientation)
    bag_bytes: int
    bag: Path


def stamp_ns(msg: object) -> int:
    stamp = msg.header.stamp  # type: ignore[attr-defined]
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def read(bag: Path) -> Recorded:
    rec = Recorded({}, {}, {}, [], {}, sum(f.stat().st_size for f in bag.iterdir()), bag)
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            if not conn.topic.startswith("/camera/") and conn.topic != "/odom":
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            t = stamp_ns(msg)
            if conn.topic == "/odom":
                pose = msg.pose.pose
                p, q = pose.position, pose.orientation
                rec.odom[t] = ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
                continue
            where = {
                "/camera/image_raw": rec.rgb,
                "/camera/depth/image_raw": rec.depth,
                "/camera/camera_info": rec.info,
            }
            got = where[conn.topic]
            assert t not in got, f"{conn.topic}: two frames stamped {t} ns"
            got[t] = msg if conn.topic == "/camera/camera_info" else bytes(msg.data)
            if conn.topic != "/camera/camera_info":
                rec.images.append(msg)
    return rec


def fly(out: Path, sensors: Path, seed: int, *extra: str) -> Recorded:
    args = [QUADSIM, "fly", "--sensors", str(sensors), "--world", "checkerboard", "--duration", str(DURATION)]
    args += ["--seed", str(seed), "--out", str(out), "--no-plot", "--quiet", *extra]
    done = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["clock_skipped_steps"] == 0
    return read(out / "bag")


@pytest.fixture(scope="module")
def noisy_camera_suite(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The ADIS16448 IMU with the camera suite's camera: the seed changes the flight, so the images."""
    suite = yaml.safe_load(resolve("sensors", "adis16448").read_text())
    suite["name"] = "adis16448_camera"
    suite["camera"] = yaml.safe_load(resolve("sensors", "camera").read_text())["camera"]
    path = tmp_path_factory.mktemp("suite") / "adis16448_camera.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path


@pytest.fixture(scope="module")
def flights(tmp_path_factory: pytest.TempPathFactory, noisy_camera_suite: Path) -> dict[str, Recorded]:
    root = tmp_path_factory.mktemp("camera_flights")
    out = {}
    for name, seed, extra in (
        ("first", 4, ()),
        ("again", 4, ()),
        ("other_seed", 5, ()),
        ("compressed", 4, ("--compress",)),
        ("tiny", 4, ("--camera-renderer", "tiny")),
        ("tiny_compressed", 4, ("--camera-renderer", "tiny", "--compress")),
    ):
        fresh_domain()  # no run sees the previous one's endpoints while their leases last
        out[name] = fly(root / name, noisy_camera_suite, seed, *extra)
    return out


def expected_stamps() -> list[int]:
    # Frame k of 30 Hz belongs to k / 30 s and goes out on the nearest 2 ms step: step k * 50 / 3
    # rounded (never a tie: the denominator is 3).
    steps = round(DURATION * 500)
    return [s * TICK_NS for s in (round(k * 50 / 3) for k in range(int(DURATION * 30) + 1)) if s <= steps]


def test_every_frame_is_on_its_step_none_skipped_none_twice(flights: dict[str, Recorded]) -> None:
    rec = flights["first"]
    assert sorted(rec.rgb) == expected_stamps()  # 31 frames for [0, 1] s, at 0, 34, 66, 100 ... ms
    assert sorted(rec.depth) == sorted(rec.info) == sorted(rec.rgb)
    assert set(rec.rgb) <= set(rec.odom)  # each frame is of a step the simulator published


def test_the_images_decode_to_the_stated_encoding_and_size(flights: dict[str, Recorded]) -> None:
    """Read with the mcap library's own ROS 2 decoder too: a second reader, written by others."""
    rec = flights["first"]
    params = load_sensors(resolve("sensors", "camera")).camera
    topics = ("/camera/image_raw", "/camera/depth/image_raw")
    other = read_mcap(next(rec.bag.glob("*.mcap")), decode=topics)
    assert [other.types[t] for t in topics] == ["sensor_msgs/msg/Image"] * 2
    decoded = [m for t in topics for m in other.decoded[t]]
    assert len(decoded) == len(rec.images) == 2 * len(rec.rgb)
    assert {stamp_ns(m): bytes(m.data) for m in other.decoded[topics[0]]} == rec.rgb
    for msg in [*rec.images, *decoded]:
        m: Any = msg
        assert (m.width, m.height, m.is_bigendian, m.header.frame_id) == (320, 240, 0, "camera_optical")
        if m.encoding == "rgb8":
            assert m.step == 3 * 320 and len(m.data) == 3 * 320 * 240
        else:
            assert m.encoding == "32FC1" and m.step == 4 * 320 and len(m.data) == 4 * 320 * 240
    # The bottom row's middle pixel sees the ground: its depth is where that pixel's ray from the
    # recorded pose meets z = 0, along the optical axis.
    position, orientation = rec.odom[0]
    pose = optical_pose(position, orientation, params)
    k = intrinsics(params, Renderer.RAYCAST)
    ray = pose.rotation @ np.array([(160 - k.cx) / k.fx, (239 - k.cy) / k.fy, 1.0])
    ground = -pose.position[2] / ray[2]
    depth = np.frombuffer(rec.depth[0], dtype="<f4").reshape(240, 320)
    assert abs(float(depth[239, 160]) - ground) < 0.01 * ground, (depth[239, 160], ground)
    assert np.isinf(depth).any()  # the sky: +inf, REP-117's "no return"
    info = rec.info[0]
    want = camera_info(params, Renderer.RAYCAST)
    assert tuple(info.k) == want.k and tuple(info.p) == want.p  # type: ignore[attr-defined]
    assert info.distortion_model == "plumb_bob" and tuple(info.d) == (0.0,) * 5  # type: ignore[attr-defined]


def test_each_frame_is_the_view_from_the_pose_of_its_stamp(flights: dict[str, Recorded]) -> None:
    """Render again, offline, from the recorded ground truth: the same bytes; from the step before: not.

    The flights render with the default renderer, the ray caster, which draws from the world file
    and the pose alone, so no physics client is needed to draw the view again."""
    rec = flights["first"]
    vehicle = load_vehicle(resolve("vehicles", "hummingbird"))
    params = load_sensors(resolve("sensors", "camera")).camera
    board = load_scenery(resolve("worlds", "checkerboard"))
    camera = RaycastCamera(params, scene_of(board, vehicle))

    def view(t: int) -> tuple[bytes, bytes]:
        position, orientation = rec.odom[t]
        frame = camera.render(np.array(position), np.array(orientation))
        return frame.rgb.tobytes(), frame.depth.astype("<f4").tobytes()

    stamps = sorted(rec.rgb)
    for t in (stamps[0], stamps[len(stamps) // 2], stamps[-1]):
        rgb, depth = view(t)
        assert rgb == rec.rgb[t] and depth == rec.depth[t], f"frame {t} ns is not the view at {t} ns"
    # The test can tell one step from the next: the climbing vehicle's view a step earlier differs.
    t = stamps[-1]
    assert view(t - TICK_NS)[0] != rec.rgb[t]


def test_two_seeded_runs_give_byte_identical_images_and_another_seed_does_not(flights: dict[str, Recorded]) -> None:
    first, again, other = flights["first"], flights["again"], flights["other_seed"]
    assert first.rgb == again.rgb and first.depth == again.depth
    assert sorted(other.rgb) == sorted(first.rgb)
    assert other.rgb[sorted(other.rgb)[-1]] != first.rgb[sorted(first.rgb)[-1]]  # the noise moved the vehicle


def test_the_bag_size_of_a_camera_flight(flights: dict[str, Recorded]) -> None:
    """A frame pair is 0.54 MB (rgb8 230 400 B + 32FC1 307 200 B, stored uncompressed), 16.7 MB per sim
    second at 30 Hz: a 6 s flight's bag is about 100 MB (181 frames, 97 MB), the rest ~1 MB a second."""
    rec = flights["first"]
    frame_pair = len(rec.rgb[0]) + len(rec.depth[0])
    assert frame_pair == 320 * 240 * 7
    camera = len(rec.rgb) * frame_pair
    assert camera < rec.bag_bytes < camera + 2_000_000 * DURATION


def test_with_two_vehicles_each_publishes_its_own_view_under_its_namespace(tmp_path: Path) -> None:
    args = [QUADSIM, "fly", "--vehicles", "2", "--sensors", "camera", "--world", "checkerboard"]
    args += ["--duration", "0.2", "--out", str(tmp_path), "--quiet"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    views: dict[str, list[bytes]] = {"/quad0/camera/image_raw": [], "/quad1/camera/image_raw": []}
    with AnyReader([tmp_path / "bag"]) as reader:
        wanted = [c for c in reader.connections if c.topic in views]
        for conn, _, raw in reader.messages(connections=wanted):
            views[conn.topic].append(bytes(reader.deserialize(raw, conn.msgtype).data))
    a, b = views.values()
    assert len(a) == len(b) == 7  # 30 Hz on [0, 0.2] s
    assert a[0] != b[0]  # a metre apart, each sees the world from where it is
    for ns in ("quad0", "quad1"):  # and fly draws each vehicle's contact sheet with its figures
        assert (tmp_path / ns / "camera_contact_sheet.png").stat().st_size > 0


# --- tf: where a ROS viewer puts the camera --------------------------------------------------------


def _transform(t: Any) -> np.ndarray:
    from quad_sim.state import rotation_matrix

    m = np.eye(4)
    q = t.rotation
    m[:3, :3] = rotation_matrix(np.array([q.x, q.y, q.z, q.w]))
    m[:3, 3] = [t.translation.x, t.translation.y, t.translation.z]
    return m


def test_tf_from_the_bag_puts_the_camera_where_the_simulator_renders_from(flights: dict[str, Recorded]) -> None:
    """Compose odom -> base_link (/tf, per step) -> camera_link -> camera_optical (/tf_static), as tf2
    would, from what the bag holds; it must be the pose the simulator rendered each frame from."""
    import xml.etree.ElementTree as ET

    rec = flights["first"]
    params = load_sensors(resolve("sensors", "camera")).camera
    static: dict[str, tuple[str, np.ndarray]] = {}
    moving: dict[int, np.ndarray] = {}
    description = ""
    with AnyReader([rec.bag]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic not in ("/tf", "/tf_static", "/robot_description"):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/robot_description":
                description = msg.data
                continue
            for t in msg.transforms:
                if conn.topic == "/tf_static":
                    static[t.child_frame_id] = (t.header.frame_id, _transform(t.transform))
                else:
                    assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
                    moving[stamp_ns(t)] = _transform(t.transform)
    assert set(moving) == set(rec.odom)  # one transform per step, stamped with the step
    assert {"imu_link", "gps_link", "rotor_0", "rotor_3", "camera_link", "camera_optical"} <= set(static)
    assert static["camera_optical"][0] == "camera_link" and static["camera_link"][0] == "base_link"
    base_to_optical = static["camera_link"][1] @ static["camera_optical"][1]
    for t in sorted(rec.rgb):
        position, orientation = rec.odom[t]
        assert moving[t][:3, 3] == pytest.approx(position, abs=0.0)  # /tf is odom's pose, bit for bit
        world = moving[t] @ base_to_optical
        want = optical_pose(position, orientation, params)
        assert world[:3, 3] == pytest.approx(want.position, abs=1e-12)
        assert world[:3, :3] == pytest.approx(want.rotation, abs=1e-12)
    # robot_description has the same camera joint as /tf_static.
    joint = next(j for j in ET.fromstring(description).findall("joint") if j.find("child").get("link") == "camera_link")  # type: ignore[union-attr]
    xyz = [float(v) for v in joint.find("origin").get("xyz").split()]  # type: ignore[union-attr]
    assert xyz == pytest.approx(static["camera_link"][1][:3, 3], abs=1e-15)


@pytest.mark.parametrize(
    ("plain", "compressed", "at_least"),
    [
        # Issue 21 asks for 3x of the camera test's bag, which was TinyRenderer's then. Measured:
        # 2.7x with rosbags' own 1 MB chunks at zstd level 3 (17.9 MB -> 6.6 MB), 3.35x with the
        # 8 MB chunks at level 9 the recorder writes now (quad_tools.bag.mcap_append.COMPRESSED_CHUNK_BYTES):
        # consecutive frames share a chunk.
        ("tiny", "tiny_compressed", 3.0),
        # The ray caster's depths are exact per pixel, where TinyRenderer's come out of its depth
        # buffer, so they repeat less from frame to frame: 2.5x measured (17.9 MB -> 7.1 MB).
        ("first", "compressed", 2.2),
    ],
)
def test_a_compressed_bag_holds_the_same_frames_in_far_fewer_bytes(
    flights: dict[str, Recorded], plain: str, compressed: str, at_least: float
) -> None:
    """fly --compress: MCAP's zstd chunks, read by rosbags (read() above) and by the mcap library."""
    from bagsupport import topic_digests

    first, packed = flights[plain], flights[compressed]
    assert packed.rgb == first.rgb and packed.depth == first.depth
    assert topic_digests(packed.bag) == topic_digests(first.bag)  # every topic, the mcap library's reading
    ratio = first.bag_bytes / packed.bag_bytes
    print(
        f"{plain} camera bag: {first.bag_bytes / 1e6:.1f} MB plain, "
        f"{packed.bag_bytes / 1e6:.1f} MB compressed ({ratio:.2f}x)"
    )
    assert ratio >= at_least


def test_the_ray_caster_draws_tinyrenderers_frames_but_for_a_few_pixels(flights: dict[str, Recorded]) -> None:
    """The same flight with either renderer: the renderer does not touch the physics, so the poses
    are the same, and the frames agree pixel by pixel but for the edges (sensors/raycast.py)."""
    raycast, tiny = flights["first"], flights["tiny"]
    assert raycast.odom == tiny.odom and sorted(raycast.rgb) == sorted(tiny.rgb)
    for t in sorted(raycast.rgb):
        a = np.frombuffer(raycast.rgb[t], dtype=np.uint8).reshape(240, 320, 3)
        b = np.frombuffer(tiny.rgb[t], dtype=np.uint8).reshape(240, 320, 3)
        exact = float(np.mean(np.all(a == b, axis=2)))
        assert exact >= 0.99, f"frame {t} ns: {exact:.4f} of the pixels agree"
        da = np.frombuffer(raycast.depth[t], dtype="<f4")
        db = np.frombuffer(tiny.depth[t], dtype="<f4")
        assert np.mean(np.isinf(da) == np.isinf(db)) >= 0.999
