"""Camera frames with known pixels, written as rosbag2 bags (MCAP, version 9) with rosbags, for the image tools.

Frame k is stamped k / rate s. Its colour picture (rgb8) has red = 8 * column + k, green = 8 * row
and blue = 40 (all mod 256), except pixel (row 3, column 5), which is pure red. Its depth (32FC1)
is 1 + 0.1 * row + 0.01 * k metres, except the top row, which is +inf: sky, nothing within range.
Every message can be built with any field overridden, so a test can break exactly one thing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
RED_PIXEL = (3, 5)  # (row, column)
WALL_OFFSET_NS = 1_700_000_000 * 10**9  # bag timestamps look like wall time, unlike the stamps
BYTES_PER_PIXEL = {"rgb8": 3, "bgr8": 3, "mono8": 1, "32FC1": 4}

# (full topic, type, stamp in ns, message): what write_bag writes, in stamp order.
Message = tuple[str, str, int, Any]


def colour_of(k: int, width: int, height: int) -> np.ndarray:
    """(H, W, 3) uint8: frame k of the colour camera."""
    rows, cols = np.mgrid[0:height, 0:width]
    rgb = np.stack([(8 * cols + k) % 256, (8 * rows) % 256, np.full_like(rows, 40)], axis=2).astype(np.uint8)
    rgb[RED_PIXEL] = (255, 0, 0)
    return rgb


def depth_of(k: int, width: int, height: int) -> np.ndarray:
    """(H, W) float32 metres: frame k of the depth camera, its top row +inf."""
    rows = np.mgrid[0:height, 0:width][0]
    depth = (1.0 + 0.1 * rows + 0.01 * k).astype(np.float32)
    depth[0, :] = np.inf
    return depth


def stamp_of(k: int, rate: float) -> int:
    return round(k * 1e9 / rate)


def header(stamp_ns: int, frame_id: str = "camera_optical") -> Any:
    T = TYPESTORE.types
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame_id
    )


def image_msg(stamp_ns: int, encoding: str, pixels: np.ndarray, **override: Any) -> Any:
    """A sensor_msgs/msg/Image of ``pixels`` as the contract has it (little-endian, unpadded); ``override``
    replaces any field (width, height, step, is_bigendian, data, encoding) after the fact."""
    height, width = pixels.shape[:2]
    raw = np.ascontiguousarray(pixels.astype(pixels.dtype.newbyteorder("<"))).view(np.uint8).ravel()
    fields: dict[str, Any] = {
        "header": header(stamp_ns),
        "height": height,
        "width": width,
        "encoding": encoding,
        "is_bigendian": 0,
        "step": width * BYTES_PER_PIXEL.get(encoding, pixels.dtype.itemsize),
        "data": raw,
    }
    fields.update(override)
    fields["data"] = np.asarray(fields["data"], dtype=np.uint8)
    return TYPESTORE.types[IMAGE](**fields)


def camera_info_msg(stamp_ns: int, width: int, height: int) -> Any:
    T = TYPESTORE.types
    f = width / 2
    return T[CAMERA_INFO](
        header=header(stamp_ns),
        height=height,
        width=width,
        distortion_model="plumb_bob",
        d=np.zeros(5),
        k=np.array([f, 0, width / 2, 0, f, height / 2, 0, 0, 1], dtype=np.float64),
        r=np.eye(3).ravel(),
        p=np.array([f, 0, width / 2, 0, 0, f, height / 2, 0, 0, 0, 1, 0], dtype=np.float64),
        binning_x=0,
        binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )


def _name(ns: str, rel: str) -> str:
    ns = ns.strip("/")
    return f"/{ns}/{rel}" if ns else f"/{rel}"


@dataclass
class CameraSpec:
    duration: float = 1.0  # s
    rate: float = 30.0  # Hz
    width: int = 32
    height: int = 24
    namespace: str = ""
    colour: bool = True
    depth: bool = True
    info: bool = True

    @property
    def frames(self) -> int:
        return round(self.duration * self.rate) + 1

    @property
    def stamps(self) -> np.ndarray:
        return np.array([stamp_of(k, self.rate) for k in range(self.frames)], dtype=np.int64)


def camera_messages(spec: CameraSpec) -> list[Message]:
    """Every frame of the spec's camera topics, in stamp order."""
    out: list[Message] = []
    for k, stamp in enumerate(spec.stamps.tolist()):
        if spec.colour:
            msg = image_msg(stamp, "rgb8", colour_of(k, spec.width, spec.height))
            out.append((_name(spec.namespace, "camera/image_raw"), IMAGE, stamp, msg))
        if spec.depth:
            msg = image_msg(stamp, "32FC1", depth_of(k, spec.width, spec.height))
            out.append((_name(spec.namespace, "camera/depth/image_raw"), IMAGE, stamp, msg))
        if spec.info:
            msg = camera_info_msg(stamp, spec.width, spec.height)
            out.append((_name(spec.namespace, "camera/camera_info"), CAMERA_INFO, stamp, msg))
    return out


def write_bag(path: Path, messages: Sequence[Message]) -> None:
    """A new bag at ``path`` holding exactly ``messages``, in the given order, bag time = wall offset + stamp."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns: dict[str, Any] = {}
        for i, (topic, msgtype, stamp, msg) in enumerate(messages):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            data = msg if isinstance(msg, bytes) else bytes(TYPESTORE.serialize_cdr(msg, msgtype))
            writer.write(conns[topic], WALL_OFFSET_NS + stamp + i, data)


def write_camera_bag(path: Path, spec: CameraSpec | None = None) -> CameraSpec:
    """A bag of the spec's camera topics alone (no flight); returns the spec used."""
    spec = spec or CameraSpec()
    write_bag(path, camera_messages(spec))
    return spec
