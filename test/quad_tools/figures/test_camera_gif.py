"""quadsim render --topic: a GIF of a camera topic, one frame per 1/fps of sim time, the newest camera frame at or
before each, its stamp in a banner; depth in false colour over a stated range."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from synthetic_camera_bag import IMAGE, RED_PIXEL, CameraSpec, colour_of, image_msg, write_bag, write_camera_bag

from quad_tools.cli.main import main
from quad_tools.errors import CliError
from quad_tools.figures import camera_gif
from quad_tools.figures.camera_view import NO_DEPTH, DepthScale
from quad_tools.figures.gif import frame_ms

SPEC = CameraSpec(duration=1.0)  # 31 frames at 30 Hz, 32x24, colour and depth
COLOUR, DEPTH = "/camera/image_raw", "/camera/depth/image_raw"
COLOUR_BANNER = camera_gif.LINE_PX + 4
DEPTH_BANNER = 2 * camera_gif.LINE_PX + 4


def _quiet(line: str) -> None:
    """No progress lines."""


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("camera_gif") / "bag"
    write_camera_bag(path, SPEC)
    return path


def _frames(path: Path) -> list[tuple[np.ndarray, int]]:
    """Every frame of a GIF as (RGB array, delay in ms)."""
    out = []
    with Image.open(path) as im:
        assert im.format == "GIF"
        for i in range(int(getattr(im, "n_frames", 1))):
            im.seek(i)
            out.append((np.asarray(im.convert("RGB"), dtype=int), int(im.info["duration"])))
    return out


def _picture(rgb: np.ndarray, banner: int, width: int = SPEC.width) -> np.ndarray:
    left = (camera_gif.MIN_WIDTH - width) // 2
    return rgb[banner:, left : left + width]


def test_gif_name() -> None:
    assert camera_gif.gif_name("/camera/image_raw") == "camera_image_raw.gif"
    assert camera_gif.gif_name("/quad0/camera/depth/image_raw") == "quad0_camera_depth_image_raw.gif"


def test_runs() -> None:
    assert camera_gif.runs(np.array([0, 0, 1, 2, 2, 2])) == [(0, 2), (1, 1), (2, 3)]
    assert camera_gif.runs(np.array([], dtype=int)) == []


def test_each_gif_time_shows_the_newest_frame_at_or_before_it(bag: Path) -> None:
    clip = camera_gif.load_clip(bag, COLOUR, fps=10, speed=1.0, progress=_quiet)
    # t = 0, 0.1, ..., 1.0 s: frames 0, 3, ..., 30 of the 30 Hz camera (0.1 s is exactly frame 3's stamp)
    assert [f.stamp_ns for f in clip.frames] == SPEC.stamps[::3].tolist()
    assert clip.repeats == [1] * 11 and clip.times == 11 and clip.topic_frames == 31
    assert clip.size == (SPEC.width, SPEC.height) and clip.scale is None
    slow = camera_gif.load_clip(bag, COLOUR, fps=20, speed=0.25, progress=_quiet)  # 80 GIF frames a sim second
    assert slow.times == 81 and len(slow.frames) == 31  # every camera frame, none twice
    assert slow.frames[1].stamp_ns == SPEC.stamps[1]
    # GIF times every 12.5 ms: frame 0 (0 ms) holds 0, 12.5, 25; frame 1 (33.3 ms) 37.5, 50, 62.5;
    # frame 2 (66.7 ms) 75, 87.5; frame 3 is stamped 100 ms exactly and holds 100 itself.
    assert slow.repeats[:3] == [3, 3, 2] and sum(slow.repeats) == 81


def test_colour_gif_frames_size_delays_and_pixels(bag: Path, tmp_path: Path) -> None:
    clip = camera_gif.load_clip(bag, COLOUR, fps=60, progress=_quiet)
    lines: list[str] = []
    size = camera_gif.write_clip(clip, tmp_path / "c.gif", fps=60, progress=lines.append)
    assert size == (camera_gif.MIN_WIDTH, SPEC.height + COLOUR_BANNER)  # a narrow picture, centred
    frames = _frames(tmp_path / "c.gif")
    assert len(frames) == len(clip.frames) == 31  # 61 GIF times, each camera frame written once
    assert [d for _, d in frames] == [2 * frame_ms(60)] * 30 + [frame_ms(60)]
    for k in (0, 17, 30):
        picture = _picture(frames[k][0], COLOUR_BANNER)
        error = np.abs(picture - colour_of(k, SPEC.width, SPEC.height).astype(int))
        assert error.mean() < 8, k  # up to a 256-colour palette
        assert np.abs(picture[RED_PIXEL] - [255, 0, 0]).max() <= 16
    assert lines[-1] == "frame 31/31  (t = 1.00 s)" and 5 <= len(lines) <= 12


def test_the_stamp_is_drawn_in_the_banner(bag: Path, tmp_path: Path) -> None:
    clip = camera_gif.load_clip(bag, COLOUR, fps=10, progress=_quiet)
    camera_gif.write_clip(clip, tmp_path / "c.gif", fps=10, progress=_quiet)
    banners = [rgb[:COLOUR_BANNER] for rgb, _ in _frames(tmp_path / "c.gif")]
    assert all(np.count_nonzero(b.sum(axis=2) < 200) > 50 for b in banners)  # dark text on white
    # The time changes (more than the palette's few levels); the topic's name, right of it, stays.
    time_part, topic_part = slice(0, camera_gif.MIN_WIDTH // 3), slice(camera_gif.MIN_WIDTH // 2, None)
    for a, b in itertools.pairwise(banners):
        assert np.abs(a[:, time_part] - b[:, time_part]).max() > 100
        assert np.abs(a[:, topic_part] - b[:, topic_part]).max() <= 8


def test_depth_gif_false_colour_and_no_depth_in_grey(bag: Path, tmp_path: Path) -> None:
    lines: list[str] = []
    clip = camera_gif.load_clip(bag, DEPTH, fps=10, progress=lines.append)
    assert clip.scale is not None and 1.0 < clip.scale.near < clip.scale.far < 3.6
    assert lines[1] == f"depth drawn over {clip.scale.label}; grey: no depth (+inf)"
    size = camera_gif.write_clip(clip, tmp_path / "d.gif", fps=10, progress=_quiet)
    assert size == (camera_gif.MIN_WIDTH, SPEC.height + DEPTH_BANNER)
    rgb, _ = _frames(tmp_path / "d.gif")[0]
    picture = _picture(rgb, DEPTH_BANNER)
    assert np.abs(picture[0] - NO_DEPTH).max() <= 8  # the top row is +inf
    assert np.abs(picture[1:] - NO_DEPTH).max(axis=2).min() > 8  # nothing else is grey
    assert np.abs(picture[1:3].mean(axis=(0, 1)) - picture[-2:].mean(axis=(0, 1))).sum() > 100  # near != far


def test_a_given_depth_range_is_used(bag: Path) -> None:
    clip = camera_gif.load_clip(bag, DEPTH, depth_range=DepthScale(0.0, 10.0), progress=_quiet)
    assert clip.scale == DepthScale(0.0, 10.0)


def test_a_depth_range_for_a_colour_topic_is_refused(bag: Path) -> None:
    with pytest.raises(CliError, match=r"^--depth-range is for a depth topic \(32FC1\); /camera/image_raw is rgb8$"):
        camera_gif.load_clip(bag, COLOUR, depth_range=DepthScale(0.0, 10.0), progress=_quiet)


def test_frames_that_change_size_are_refused(tmp_path: Path) -> None:
    small = colour_of(0, 16, 12)
    write_bag(
        tmp_path / "bag",
        [
            (COLOUR, IMAGE, 0, image_msg(0, "rgb8", colour_of(0, 32, 24))),
            (COLOUR, IMAGE, 1, image_msg(500_000_000, "rgb8", small)),
        ],
    )
    with pytest.raises(
        CliError, match=r"the frames change size, from 32x24 to 16x12 at 0\.500 s; a GIF needs one size"
    ):
        camera_gif.load_clip(tmp_path / "bag", COLOUR, progress=_quiet)


def test_hundreds_of_full_size_frames(tmp_path: Path) -> None:
    spec = CameraSpec(duration=8.0, width=320, height=240, depth=False, info=False)  # 241 frames
    write_camera_bag(tmp_path / "big", spec)
    assert main(["render", str(tmp_path / "big"), "--topic", "camera/image_raw", "--fps", "30"]) == 0
    frames = _frames(tmp_path / "camera_image_raw.gif")
    assert len(frames) == 241 and frames[0][0].shape == (240 + COLOUR_BANNER, 320, 3)


# --- the verb ---------------------------------------------------------------------------------


def test_cli_topic_under_the_namespace(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "ns_bag"
    write_camera_bag(bag, CameraSpec(duration=0.5, namespace="quad0"))
    out = tmp_path / "video"
    argv = ["render", str(bag), "-o", str(out), "--fps", "10", "--speed", "0.5", "--namespace", "/quad0"]
    assert main([*argv, "--topic", "camera/image_raw"]) == 0
    gif = out / "quad0_camera_image_raw.gif"
    assert len(_frames(gif)) == 11  # 0.5 s at half speed, 10 fps: t = 0, 0.05, ..., 0.5
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == f"read {bag}: 16 frames on /quad0/camera/image_raw, 0.500 s of sim time"
    assert printed[-1] == str(gif) and "frame 11/11" in "\n".join(printed)
    assert main([*argv, "--topic", "camera/depth/image_raw", "--depth-range", "1", "3"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert "depth drawn over 1.00 - 3.00 m; grey: no depth (+inf)" in printed
    assert printed[-1] == str(out / "quad0_camera_depth_image_raw.gif")


def test_cli_default_output_beside_the_bag(bag: Path) -> None:
    assert main(["render", str(bag), "--topic", "/camera/image_raw", "--fps", "4"]) == 0  # a global name works too
    assert len(_frames(bag.parent / "camera_image_raw.gif")) == 5


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--topic", "camera/nothing"], r"the bag .* has no /camera/nothing topic; image topics in it: "),
        (
            ["--namespace", "quad0", "--topic", "camera/image_raw"],
            r"has no /quad0/camera/image_raw topic; image topics",
        ),
        (["--topic", "camera/camera_info"], r"has type sensor_msgs/msg/CameraInfo, expected sensor_msgs/msg/Image"),
        (["--topic", ""], r"--topic needs a topic name, e.g. camera/image_raw"),
        (["--topic", "camera/depth/image_raw", "--depth-range", "3", "1"], r"needs 0 <= NEAR < FAR in metres, got 3 1"),
        (["--topic", "camera/image_raw", "--depth-range", "0", "1"], r"is for a depth topic \(32FC1\)"),
        (["--depth-range", "0", "1"], r"--depth-range is for a depth --topic"),
        (["--topic", "camera/image_raw", "--fps", "0"], r"--fps must be positive, got 0"),
    ],
)
def test_cli_errors_are_one_line_and_write_nothing(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    out = tmp_path / "out"
    assert main(["render", str(bag), "-o", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("quadsim render: error: "), err
    assert re.search(message, err[0]), err[0]
    assert not out.exists()
