"""images.read_images gives back exactly the pixels written to a synthetic MCAP bag; a bad frame is one clear line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from synthetic_camera_bag import (
    IMAGE,
    RED_PIXEL,
    TYPESTORE,
    CameraSpec,
    colour_of,
    depth_of,
    image_msg,
    write_bag,
    write_camera_bag,
)

from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.images import COLOUR, DEPTH, ENCODINGS, ImageFrame, image_stamps, image_topics, read_images
from quad_tools.errors import CliError

SPEC = CameraSpec(duration=0.2)  # 7 frames at 30 Hz, 32x24
W, H = SPEC.width, SPEC.height
TOPIC = "/camera/image_raw"


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _written(tmp_path_factory.mktemp("images") / "camera", SPEC)


def _written(path: Path, spec: CameraSpec) -> Path:
    write_camera_bag(path, spec)
    return path


def _one_frame_bag(path: Path, msg: Any, topic: str = TOPIC) -> Path:
    write_bag(path, [(topic, IMAGE, 0, msg)])
    return path


def _read_one(tmp_path: Path, msg: Any) -> ImageFrame:
    (frame,) = read_images(_one_frame_bag(tmp_path / "one", msg), TOPIC)
    return frame


# --- round trips ------------------------------------------------------------------------------


def test_colour_frames_come_back_exactly(bag: Path) -> None:
    frames = read_images(bag, TOPIC)
    assert [f.stamp_ns for f in frames] == SPEC.stamps.tolist()
    for k, frame in enumerate(frames):
        assert (frame.width, frame.height, frame.encoding, frame.is_depth) == (W, H, "rgb8", False)
        assert frame.pixels.dtype == np.uint8 and frame.pixels.shape == (H, W, 3)
        np.testing.assert_array_equal(frame.pixels, colour_of(k, W, H))
        assert frame.pixels[RED_PIXEL].tolist() == [255, 0, 0]
        assert frame.pixels.flags.writeable and frame.pixels.flags.c_contiguous  # its own array, not the bag's buffer
    assert frames[3].t == pytest.approx(0.1)


def test_depth_frames_come_back_exactly_with_inf(bag: Path) -> None:
    frames = read_images(bag, "/camera/depth/image_raw")
    assert len(frames) == SPEC.frames
    for k, frame in enumerate(frames):
        assert (frame.encoding, frame.is_depth) == ("32FC1", True)
        assert frame.pixels.dtype == np.float32 and frame.pixels.shape == (H, W)
        np.testing.assert_array_equal(frame.pixels, depth_of(k, W, H))  # inf == inf in array_equal
        assert np.all(np.isposinf(frame.pixels[0])) and np.all(np.isfinite(frame.pixels[1:]))


def test_bgr8_is_turned_to_rgb(tmp_path: Path) -> None:
    rgb = colour_of(0, W, H)
    frame = _read_one(tmp_path, image_msg(0, "bgr8", np.ascontiguousarray(rgb[..., ::-1])))
    assert frame.encoding == "bgr8"
    np.testing.assert_array_equal(frame.pixels, rgb)
    assert frame.pixels[RED_PIXEL].tolist() == [255, 0, 0]


def test_mono8(tmp_path: Path) -> None:
    grey = colour_of(0, W, H)[..., 1]
    frame = _read_one(tmp_path, image_msg(0, "mono8", np.ascontiguousarray(grey)))
    assert frame.pixels.shape == (H, W) and frame.pixels.dtype == np.uint8
    np.testing.assert_array_equal(frame.pixels, grey)


@pytest.mark.parametrize("encoding", ["rgb8", "32FC1"])
def test_padded_rows_are_dropped(tmp_path: Path, encoding: str) -> None:
    pixels = colour_of(1, W, H) if encoding == "rgb8" else depth_of(1, W, H)
    row = W * ENCODINGS[encoding].bytes_per_pixel
    padded = np.full((H, row + 4), 0xAB, dtype=np.uint8)
    padded[:, :row] = np.ascontiguousarray(pixels).view(np.uint8).reshape(H, row)
    frame = _read_one(tmp_path, image_msg(0, encoding, pixels, step=row + 4, data=padded.ravel()))
    np.testing.assert_array_equal(frame.pixels, pixels)


def test_byte_order_does_not_matter_for_8_bit_encodings(tmp_path: Path) -> None:
    frame = _read_one(tmp_path, image_msg(0, "rgb8", colour_of(0, W, H), is_bigendian=1))
    np.testing.assert_array_equal(frame.pixels, colour_of(0, W, H))


def test_sorted_by_stamp_and_the_first_of_a_repeated_stamp_kept(tmp_path: Path) -> None:
    first, again, later = colour_of(0, W, H), colour_of(9, W, H), colour_of(5, W, H)
    messages = [
        (TOPIC, IMAGE, 0, image_msg(200, "rgb8", later)),
        (TOPIC, IMAGE, 1, image_msg(100, "rgb8", first)),
        (TOPIC, IMAGE, 2, image_msg(100, "rgb8", again)),  # a re-send with the same stamp
    ]
    write_bag(tmp_path / "bag", messages)
    frames = read_images(tmp_path / "bag", TOPIC)
    assert [f.stamp_ns for f in frames] == [100, 200]
    np.testing.assert_array_equal(frames[0].pixels, first)
    np.testing.assert_array_equal(image_stamps(tmp_path / "bag", TOPIC), [100, 200])


def test_only_the_stamps_asked_for_are_read(tmp_path: Path) -> None:
    good = image_msg(100, "rgb8", colour_of(0, W, H))
    bad = image_msg(200, "rgb8", colour_of(0, W, H), step=1)  # never converted, so never an error
    write_bag(tmp_path / "bag", [(TOPIC, IMAGE, 0, good), (TOPIC, IMAGE, 1, bad)])
    (frame,) = read_images(tmp_path / "bag", TOPIC, [100])
    assert frame.stamp_ns == 100
    assert read_images(tmp_path / "bag", TOPIC, []) == []
    with pytest.raises(CliError, match=r"frame stamped 0\.000000200 s: step 1 is less than"):
        read_images(tmp_path / "bag", TOPIC)


def test_image_stamps(bag: Path) -> None:
    stamps = image_stamps(bag, TOPIC)
    assert stamps.dtype == np.int64
    np.testing.assert_array_equal(stamps, SPEC.stamps)


def test_image_topics_lists_the_image_topics_with_counts(bag: Path) -> None:
    assert image_topics(bag) == {"/camera/depth/image_raw": SPEC.frames, "/camera/image_raw": SPEC.frames}


def test_namespaced_topics(tmp_path: Path) -> None:
    bag = _written(tmp_path / "ns", CameraSpec(duration=0.1, namespace="quad0", depth=False))
    assert list(image_topics(bag)) == ["/quad0/camera/image_raw"]
    assert len(read_images(bag, topic_name("quad0", COLOUR))) == 4
    assert topic_name("/quad1/", DEPTH) == "/quad1/camera/depth/image_raw"


# --- a malformed frame: one line naming topic, stamp and fault -------------------------------

ROW = W * 3
GOOD = colour_of(0, W, H)
STAMP = 1_033_333_333  # 1.033333333 s
WHERE = r"/camera/image_raw, frame stamped 1\.033333333 s: "
BAD: dict[str, tuple[Any, str]] = {
    "step too short": (
        image_msg(STAMP, "rgb8", GOOD, step=ROW - 1),
        rf"step {ROW - 1} is less than a row of {W} rgb8 pixels \({ROW} bytes\)$",
    ),
    "short data": (
        image_msg(STAMP, "rgb8", GOOD, data=GOOD.ravel()[:-1]),
        rf"{ROW * H - 1} bytes of data, expected step x height = {ROW} x {H} = {ROW * H}$",
    ),
    "long data": (
        image_msg(STAMP, "rgb8", GOOD, data=np.zeros(ROW * H + 1, np.uint8)),
        rf"{ROW * H + 1} bytes of data, expected step x height",
    ),
    "step and data of another width": (
        image_msg(STAMP, "rgb8", GOOD, width=W + 1),
        rf"step {ROW} is less than a row of {W + 1} rgb8 pixels",
    ),
    "big-endian depth": (
        image_msg(STAMP, "32FC1", depth_of(0, W, H), is_bigendian=1),
        r"is_bigendian is set, but 32FC1 is read little-endian only \(REP-118\)$",
    ),
    "unknown encoding": (
        image_msg(STAMP, "16UC1", np.zeros((H, W), np.uint16)),
        r"encoding '16UC1' is not supported \(allowed: rgb8, bgr8, mono8, 32FC1\)$",
    ),
    "empty image": (
        image_msg(STAMP, "rgb8", GOOD, width=0, step=0, data=np.zeros(0, np.uint8)),
        r"the image is empty \(0x24\)$",
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_malformed_frame_is_named(tmp_path: Path, case: str) -> None:
    msg, fault = BAD[case]
    messages = [(TOPIC, IMAGE, 0, image_msg(0, "rgb8", GOOD)), (TOPIC, IMAGE, 1, msg)]  # a good frame first
    write_bag(tmp_path / "bag", messages)
    with pytest.raises(CliError, match=WHERE + fault):
        read_images(tmp_path / "bag", TOPIC)


@pytest.mark.parametrize("read", [read_images, image_stamps])
def test_a_missing_topic_names_the_image_topics_there_are(bag: Path, read: Any) -> None:
    with pytest.raises(
        CliError,
        match=r"the bag .*camera has no /quad0/camera/image_raw topic; image topics in it: "
        r"/camera/depth/image_raw, /camera/image_raw \(see --namespace\)$",
    ):
        read(bag, "/quad0/camera/image_raw")


def test_a_bag_without_images(tmp_path: Path) -> None:
    bag = _written(tmp_path / "info_only", CameraSpec(duration=0.1, colour=False, depth=False))
    assert image_topics(bag) == {}
    with pytest.raises(CliError, match=r"has no /camera/image_raw topic$"):
        read_images(bag, TOPIC)


def test_a_topic_of_another_type(bag: Path) -> None:
    with pytest.raises(
        CliError, match=r"/camera/camera_info in .* has type sensor_msgs/msg/CameraInfo, expected sensor_msgs/msg/Image"
    ):
        read_images(bag, "/camera/camera_info")


@pytest.mark.parametrize("read", [read_images, image_stamps])
def test_a_topic_without_messages(tmp_path: Path, read: Any) -> None:
    with Writer(tmp_path / "empty", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.add_connection(TOPIC, IMAGE, typestore=TYPESTORE)
    with pytest.raises(CliError, match=r"has a /camera/image_raw topic but no messages in it$"):
        read(tmp_path / "empty", TOPIC)


def test_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"no bag at .*nowhere: the directory does not exist"):
        read_images(tmp_path / "nowhere", TOPIC)
    with pytest.raises(CliError, match=r"no bag at .*nowhere"):
        image_topics(tmp_path / "nowhere")


def test_the_reader_names_the_topics_of_the_contract() -> None:
    # images.py keeps its own copies so that it needs no rclpy; they must not drift from the contract.
    from quad_msgs_bridge import contract
    from quad_tools.bag import bagdata, images

    assert (images.COLOUR, images.DEPTH, images.CAMERA_INFO) == (
        contract.CAMERA_IMAGE.name,
        contract.CAMERA_DEPTH_IMAGE.name,
        contract.CAMERA_INFO.name,
    )
    assert (bagdata.ODOM, bagdata.ESTIMATE, bagdata.MOTOR_SPEEDS, bagdata.COMMAND, bagdata.SETPOINT, bagdata.CLOCK) == (
        contract.ODOM.name,
        contract.IMU.name,
        contract.MOTOR_SPEEDS.name,
        contract.MOTOR_COMMAND.name,
        contract.SETPOINT.name,
        contract.CLOCK.name,
    )
