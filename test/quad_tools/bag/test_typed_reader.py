"""typed_reader: what bagdata and images share to open a bag and decode its messages, and its one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from synthetic_camera_bag import IMAGE, CameraSpec, header, write_bag, write_camera_bag

from quad_tools.bag.images import read_images
from quad_tools.bag.typed_reader import (
    checked_connections,
    format_stamp,
    missing_topic,
    open_bag,
    stamp_ns,
    typestore,
)
from quad_tools.errors import CliError


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("typed") / "camera"
    write_camera_bag(path, CameraSpec(duration=0.1))
    return path


def test_stamps() -> None:
    assert stamp_ns(header(12_000_000_345).stamp) == 12_000_000_345
    assert format_stamp(1_234_000_000) == "1.234000000 s"
    assert format_stamp(5) == "0.000000005 s"
    assert typestore() is typestore()  # built once


def test_open_bag_refuses_what_is_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"no bag at .*nowhere: the directory does not exist$"):
        open_bag(tmp_path / "nowhere")
    (tmp_path / "file").write_text("x")
    with pytest.raises(CliError, match=r"file is not a bag directory \(expected a rosbag2 directory"):
        open_bag(tmp_path / "file")
    (tmp_path / "empty").mkdir()
    with pytest.raises(CliError, match=r"empty is not a rosbag2 bag: it has no metadata.yaml$"):
        open_bag(tmp_path / "empty")
    (tmp_path / "empty" / "metadata.yaml").write_text("rosbag2_bagfile_information: [")
    with pytest.raises(CliError, match=r"cannot open the bag .*empty: "):
        open_bag(tmp_path / "empty")


def test_connections_of_the_wrong_type_are_refused(bag: Path) -> None:
    reader = open_bag(bag)
    try:
        (conn,) = checked_connections(reader, {"/camera/image_raw": IMAGE, "/absent": IMAGE})
        assert conn.topic == "/camera/image_raw"
        with pytest.raises(
            CliError, match=r"/camera/image_raw in .* has type sensor_msgs/msg/Image, expected x/msg/Y$"
        ):
            checked_connections(reader, {"/camera/image_raw": "x/msg/Y"})
    finally:
        reader.close()


def test_missing_topic_hints_at_the_namespace_only_when_it_can(bag: Path) -> None:
    reader = open_bag(bag)
    try:
        hinted = missing_topic(reader, "/quad0/camera/image_raw", IMAGE, "image")
        plain = missing_topic(reader, "/odom", "nav_msgs/msg/Odometry", "odometry")
    finally:
        reader.close()
    assert str(hinted).endswith(
        "has no /quad0/camera/image_raw topic; image topics in it: "
        "/camera/depth/image_raw, /camera/image_raw (see --namespace)"
    )
    assert str(plain) == f"the bag {bag} has no /odom topic"


def test_undecodable_bytes_are_one_line(tmp_path: Path) -> None:
    write_bag(tmp_path / "corrupt", [("/camera/image_raw", IMAGE, 0, b"\x00\x01\x00\x00\x07")])
    with pytest.raises(CliError, match=r"^cannot decode a sensor_msgs/msg/Image message on /camera/image_raw: "):
        read_images(tmp_path / "corrupt", "/camera/image_raw")
