"""The camera frames (sensor_msgs/msg/Image) of one topic of a bag, as numpy arrays; no rclpy needed.

Every frame is checked against its encoding before its bytes are read: the row length
(``step``, which may carry padding after the pixels), the data length (``step x height``) and
the byte order. A frame that breaks one of them is one clear error naming the topic, the
frame's stamp and what is wrong; nothing is guessed. Frames are keyed and sorted by
``header.stamp`` (sim time, as for every other series, bagdata.py), and a repeated stamp keeps
its first frame.

A flight's frames can be a few hundred megabytes, so the reading is in two passes:
``image_stamps`` decodes the headers only (the pixels stay in the file's buffer, never
copied), and ``read_images`` converts only the frames asked for.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import Connection
from rosbags.rosbag2 import Reader

from quad_tools.errors import CliError

from .typed_reader import checked_connections, decode, format_stamp, missing_topic, open_bag, stamp_ns

IMAGE = "sensor_msgs/msg/Image"
# The camera's topics, relative to the vehicle namespace (docs/topics-and-lockstep.md).
COLOUR = "camera/image_raw"
DEPTH = "camera/depth/image_raw"
CAMERA_INFO = "camera/camera_info"


@dataclass(frozen=True)
class Encoding:
    """How the bytes of one sensor_msgs/Image encoding become an array."""

    bytes_per_pixel: int
    channels: int  # 1: an (H, W) array; 3: (H, W, 3)
    dtype: str  # numpy dtype of one channel, with its byte order
    bgr: bool = False  # channels stored blue first: turned to RGB

    @property
    def multibyte(self) -> bool:
        return np.dtype(self.dtype).itemsize > 1


# sensor_msgs/image_encodings.hpp names. 32FC1 is REP-118 depth: metres, +inf where nothing is within range.
ENCODINGS: dict[str, Encoding] = {
    "rgb8": Encoding(3, 3, "u1"),
    "bgr8": Encoding(3, 3, "u1", bgr=True),
    "mono8": Encoding(1, 1, "u1"),
    "32FC1": Encoding(4, 1, "<f4"),
}
DEPTH_ENCODINGS = frozenset({"32FC1"})


@dataclass(frozen=True)
class ImageFrame:
    """One camera frame. ``pixels``: (H, W, 3) uint8 RGB for rgb8 and bgr8 (bgr8 reordered to RGB),
    (H, W) uint8 for mono8, (H, W) float32 metres for 32FC1. ``encoding`` is the one recorded."""

    stamp_ns: int
    width: int
    height: int
    encoding: str
    pixels: np.ndarray

    @property
    def t(self) -> float:
        """The stamp in seconds."""
        return self.stamp_ns * 1e-9

    @property
    def is_depth(self) -> bool:
        return self.encoding in DEPTH_ENCODINGS


def pixels_of(msg: Any, topic: str) -> ImageFrame:
    """A decoded sensor_msgs/msg/Image as an ImageFrame; CliError naming topic, stamp and fault if it is malformed."""
    stamp = stamp_ns(msg.header.stamp)
    where = f"{topic}, frame stamped {format_stamp(stamp)}"
    name = str(msg.encoding)
    enc = ENCODINGS.get(name)
    if enc is None:
        raise CliError(f"{where}: encoding {name!r} is not supported (allowed: {', '.join(ENCODINGS)})")
    width, height, step = int(msg.width), int(msg.height), int(msg.step)
    if width == 0 or height == 0:
        raise CliError(f"{where}: the image is empty ({width}x{height})")
    row = width * enc.bytes_per_pixel
    if step < row:
        raise CliError(f"{where}: step {step} is less than a row of {width} {name} pixels ({row} bytes)")
    data = np.asarray(msg.data, dtype=np.uint8).ravel()
    if data.size != step * height:
        raise CliError(
            f"{where}: {data.size} bytes of data, expected step x height = {step} x {height} = {step * height}"
        )
    if enc.multibyte and int(msg.is_bigendian):
        raise CliError(f"{where}: is_bigendian is set, but {name} is read little-endian only (REP-118)")
    # Drop any padding at the end of each row, then read the bytes as the encoding's values.
    shape = (height, width, enc.channels) if enc.channels > 1 else (height, width)
    values = np.ascontiguousarray(data.reshape(height, step)[:, :row]).view(enc.dtype).reshape(shape)
    if enc.bgr:
        values = values[..., ::-1]
    # An array of its own (not a view of the bag's buffer), in the machine's byte order.
    pixels = np.array(values, dtype=np.dtype(enc.dtype).newbyteorder("="))
    return ImageFrame(stamp, width, height, name, pixels)


def image_topics(path: str | Path) -> dict[str, int]:
    """Every sensor_msgs/msg/Image topic of the bag, sorted, with its message count."""
    reader = open_bag(Path(path))
    try:
        counts: dict[str, int] = {}
        for conn in reader.connections:
            if conn.msgtype == IMAGE:
                counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
    finally:
        reader.close()
    return dict(sorted(counts.items()))


def _connections(reader: Reader, topic: str) -> list[Connection]:
    connections = checked_connections(reader, {topic: IMAGE})
    if not connections:
        raise missing_topic(reader, topic, IMAGE, "image")
    return connections


def image_stamps(path: str | Path, topic: str) -> np.ndarray:
    """The distinct header stamps (int64 ns, ascending) of the frames on ``topic`` (a full name).

    CliError if the bag has no such topic (naming the image topics it has), if the topic is not
    sensor_msgs/msg/Image, or if it holds no messages.
    """
    reader = open_bag(Path(path))
    try:
        stamps = [
            stamp_ns(decode(raw, conn).header.stamp)
            for conn, _, raw in reader.messages(connections=_connections(reader, topic))
        ]
    finally:
        reader.close()
    if not stamps:
        raise CliError(f"the bag {path} has a {topic} topic but no messages in it")
    return np.unique(np.asarray(stamps, dtype=np.int64))


def read_images(path: str | Path, topic: str, stamps: Collection[int] | None = None) -> list[ImageFrame]:
    """The frames on ``topic`` (a full name), sorted by stamp, the first of a repeated stamp kept.

    With ``stamps`` (ns, from image_stamps), only the frames of those stamps are converted and
    checked. CliError as image_stamps, and for a malformed frame (pixels_of).
    """
    wanted = None if stamps is None else {int(s) for s in stamps}
    frames: dict[int, ImageFrame] = {}
    reader = open_bag(Path(path))
    try:
        connections = _connections(reader, topic)
        for conn, _, raw in reader.messages(connections=connections):
            msg = decode(raw, conn)
            stamp = stamp_ns(msg.header.stamp)
            if stamp in frames or (wanted is not None and stamp not in wanted):
                continue
            frames[stamp] = pixels_of(msg, topic)
    finally:
        reader.close()
    if stamps is None and not frames:
        raise CliError(f"the bag {path} has a {topic} topic but no messages in it")
    return [frames[s] for s in sorted(frames)]
