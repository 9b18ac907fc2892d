"""RotorS waypoint files (waypoints.py): the columns, comments, and one ConfigError naming file:line per mistake."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quad_controller.trajectories import Waypoint, WaypointSteps
from quad_controller.waypoints import COLUMNS, load_waypoints, parse_waypoints
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve


def write(tmp_path: Path, text: str | bytes, name: str = "wp.txt") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def test_columns_are_rotors_wait_x_y_z_yaw_in_degrees() -> None:
    assert COLUMNS == ("wait_time[s]", "x[m]", "y[m]", "z[m]", "yaw[deg]")
    (w,) = parse_waypoints("2.5 1 -2 1.5 90\n", source="f")
    assert w == Waypoint(2.5, (1.0, -2.0, 1.5), math.pi / 2)
    assert isinstance(w.yaw, float) and w.yaw == math.radians(90.0)


def test_comments_blank_lines_tabs_and_crlf_are_ignored_and_the_order_kept(tmp_path: Path) -> None:
    text = (
        "# wait x y z yaw\r\n"
        "\r\n"
        "   \t  \r\n"
        "1.0\t0 0 1 0   # take off\r\n"
        "  # an indented comment\r\n"
        "2.0  1e0 -0.5 2.0 -45\r\n"
        "# the end"
    )
    wps = load_waypoints(write(tmp_path, text))
    assert [w.wait for w in wps] == [1.0, 2.0]
    assert wps[1].position == (1.0, -0.5, 2.0)
    assert wps[1].yaw == pytest.approx(math.radians(-45.0))


def test_the_bundled_files_read() -> None:
    square = load_waypoints(resolve("waypoints", "square", suffix=".txt"))
    assert [w.wait for w in square] == [2.0, 8.0, 8.0, 8.0, 8.0]
    assert [w.position for w in square] == [
        (1.0, 1.0, 1.5),
        (-1.0, 1.0, 1.5),
        (-1.0, -1.0, 1.5),
        (1.0, -1.0, 1.5),
        (1.0, 1.0, 1.5),
    ]
    assert [round(math.degrees(w.yaw)) for w in square] == [0, 90, 180, -90, 0]
    assert WaypointSteps(square).duration == 34.0
    (hold,) = load_waypoints(resolve("waypoints", "hold", suffix=".txt"))
    assert hold == Waypoint(12.0, (0.0, 0.0, 1.5), 0.0)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            "1 0 0 1 0\n1 0 0 1\n",
            r"^f\.txt:2: expected 5 numbers \(wait_time\[s\] x\[m\] y\[m\] z\[m\] yaw\[deg\]\), got 4: '1 0 0 1'$",
        ),
        ("# c\n\n1 0 0 1 0 7\n", r"^f\.txt:3: expected 5 numbers .*, got 6: '1 0 0 1 0 7'$"),
        ("1 0 abc 1 0\n", r"^f\.txt:1: y\[m\] is not a number: 'abc'$"),
        ("1 0 0 1 0,5\n", r"^f\.txt:1: yaw\[deg\] is not a number: '0,5'$"),
        ("1 nan 0 1 0\n", r"^f\.txt:1: x\[m\] must be a finite number, got nan$"),
        ("1 0 0 inf 0\n", r"^f\.txt:1: z\[m\] must be a finite number, got inf$"),
        ("1 0 0 1 -Infinity\n", r"^f\.txt:1: yaw\[deg\] must be a finite number, got -Infinity$"),
        ("2 0 0 1 0\n0 0 0 1 0\n", r"^f\.txt:2: wait_time must be > 0 s, got 0$"),
        ("-1.5 0 0 1 0\n", r"^f\.txt:1: wait_time must be > 0 s, got -1\.5$"),
        ("1 0 0 -0.25 0\n", r"^f\.txt:1: z = -0\.25 m is below the ground \(z = 0\)$"),
        ("", r"^f\.txt: no waypoints \(one per line: wait_time\[s\] x\[m\] y\[m\] z\[m\] yaw\[deg\]\)$"),
        ("# only a comment\n\n", r"^f\.txt: no waypoints"),
    ],
)
def test_each_mistake_is_one_line_naming_the_file_and_line(text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        parse_waypoints(text, source="f.txt")
    assert "\n" not in str(info.value)


def test_z_zero_is_on_the_ground_and_allowed() -> None:
    assert parse_waypoints("1 0 0 0 0", source="f")[0].position == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "line",
    [
        "1 0 0 1 " + "x" * 500,  # a long word
        "1 0 0 1 0 " + "7 " * 300,  # a long line
        "1 0 0 1 " + "9" * 400,  # a long number: float() reads it as inf
    ],
)
def test_a_long_garbage_line_is_cut_short_in_the_message(line: str) -> None:
    with pytest.raises(ConfigError, match=r"^f\.txt:1: ") as info:
        parse_waypoints(line + "\n", source="f.txt")
    message = str(info.value)
    assert len(message) < 200, message
    assert "..." in message


def test_the_errors_of_a_file_name_its_path_and_line(tmp_path: Path) -> None:
    path = write(tmp_path, "1 0 0 1 0\n\n2 0 0 -1 0\n")
    with pytest.raises(ConfigError, match=rf"^{path}:3: z = -1 m is below the ground"):
        load_waypoints(path)


def test_an_unreadable_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.txt: cannot read waypoint file \(No such file or directory\)"):
        load_waypoints(tmp_path / "nope.txt")
    with pytest.raises(ConfigError, match=r": cannot read waypoint file \(Is a directory\)"):
        load_waypoints(tmp_path)
    with pytest.raises(ConfigError, match=r"bin\.txt: not UTF-8 text \(byte 2\)"):
        load_waypoints(write(tmp_path, b"1 \xff 0 1 0\n", "bin.txt"))


def test_an_empty_file_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, "")
    with pytest.raises(ConfigError, match=rf"^{path}: no waypoints"):
        load_waypoints(path)
