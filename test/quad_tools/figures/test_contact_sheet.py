"""quadsim plot's camera contact sheet: written only when the bag has the colour camera, six frames spread over the
flight, each titled with its stamp, the depth frame below it; without a camera, plot is as it was."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image
from synthetic_camera_bag import IMAGE, CameraSpec, Message, camera_messages, colour_of, image_msg
from synthetic_flight_bag import FlightSpec, write_flight_bag

from quad_tools.bag.images import read_images
from quad_tools.cli.main import main
from quad_tools.figures import contact_sheet
from quad_tools.figures.paper import DPI

FLIGHT = FlightSpec(duration=1.0)
CAMERA = CameraSpec(duration=1.0)  # 31 frames at 30 Hz
PAPER_FIGURES = ("fig7_motors.png", "fig8_states.png", "filter_vs_truth.png")


def _bag(path: Path, camera: CameraSpec | None = None, extra: list[Message] | None = None) -> Path:
    messages = (camera_messages(camera) if camera else []) + (extra or [])
    write_flight_bag(path, FLIGHT, extra=messages)
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("sheet")
    return {
        "camera": _bag(root / "camera", CAMERA),
        "colour_only": _bag(root / "colour_only", CameraSpec(duration=1.0, depth=False)),
        "depth_only": _bag(root / "depth_only", CameraSpec(duration=1.0, colour=False)),
        "ns": _bag(root / "ns", CameraSpec(duration=1.0, namespace="quad0", depth=False)),
        "none": _bag(root / "none"),
    }


def _titles(fig: Figure) -> list[str]:
    return [ax.get_title() for ax in fig.axes if ax.get_title()]


def test_spread() -> None:
    stamps = np.arange(181, dtype=np.int64) * 33_333_333
    assert contact_sheet.spread(stamps).tolist() == [0, 36, 72, 108, 144, 180]
    assert contact_sheet.spread(stamps[:3]).tolist() == [0, 1, 2]
    assert contact_sheet.spread(stamps[:1]).tolist() == [0]
    uneven = np.array([0, 10, 20, 1000], dtype=np.int64)  # a gap: the frame before each target
    assert contact_sheet.spread(uneven, 4).tolist() == [0, 2, 3]


def test_colour_and_depth(bags: dict[str, Path], tmp_path: Path) -> None:
    lines: list[str] = []
    path = contact_sheet.write_contact_sheet(bags["camera"], "", tmp_path, progress=lines.append)
    assert path == tmp_path / "camera_contact_sheet.png"
    assert lines == [f"[camera] contact sheet of /camera/image_raw and /camera/depth/image_raw -> {path}"]
    with Image.open(path) as im:
        assert im.format == "PNG" and im.width == round(contact_sheet.WIDTH_IN * DPI)


def test_frames_are_titled_with_their_stamps_depth_below(bags: dict[str, Path]) -> None:
    stamps = CAMERA.stamps[[0, 6, 12, 18, 24, 30]]  # 0, 0.2, ..., 1.0 s
    colour = read_images(bags["camera"], "/camera/image_raw", stamps.tolist())
    depth = read_images(bags["camera"], "/camera/depth/image_raw", stamps.tolist())
    fig, scale = contact_sheet.figure_contact_sheet(colour, depth, "title")
    titles = _titles(fig)
    expected = [f"t = {s * 1e-9:.3f} s" for s in stamps]
    assert [t for t in titles if t.startswith("t = ")] == expected
    assert [t for t in titles if t.startswith("depth")] == [f"depth, {t}" for t in expected]
    assert expected[1] == "t = 0.200 s"
    images = [ax for ax in fig.axes if ax.get_images()]
    assert len(images) == 12  # six colour, six depth
    assert scale is not None
    (bar,) = [ax for ax in fig.axes if ax.get_xlabel().startswith("depth (m)")]
    assert bar.get_xlabel() == f"depth (m), {scale.label}; grey: no depth (+inf)"
    # Rows alternate: colour above, its depth below.
    first_colour, first_depth = (ax for ax in fig.axes if ax.get_title() in (expected[0], f"depth, {expected[0]}"))
    assert first_colour.get_position().y0 > first_depth.get_position().y1


def test_colour_only(bags: dict[str, Path], tmp_path: Path) -> None:
    lines: list[str] = []
    path = contact_sheet.write_contact_sheet(bags["colour_only"], "", tmp_path, progress=lines.append)
    assert path is not None and path.is_file()
    assert lines == [f"[camera] contact sheet of /camera/image_raw -> {path}"]
    colour = read_images(bags["colour_only"], "/camera/image_raw", CAMERA.stamps[:4].tolist())
    fig, scale = contact_sheet.figure_contact_sheet(colour, None, "title")
    assert scale is None and len([ax for ax in fig.axes if ax.get_images()]) == 4


@pytest.mark.parametrize("case, namespace", [("none", ""), ("depth_only", ""), ("ns", ""), ("camera", "quad0")])
def test_no_colour_camera_no_sheet_no_line(bags: dict[str, Path], tmp_path: Path, case: str, namespace: str) -> None:
    lines: list[str] = []
    assert contact_sheet.write_contact_sheet(bags[case], namespace, tmp_path, progress=lines.append) is None
    assert lines == [] and not any(tmp_path.iterdir())


def test_the_namespace_picks_the_vehicle(bags: dict[str, Path], tmp_path: Path) -> None:
    path = contact_sheet.write_contact_sheet(bags["ns"], "quad0", tmp_path, progress=lambda _: None)
    assert path is not None and path.is_file()


def test_a_broken_camera_is_a_line_not_a_failure(tmp_path: Path) -> None:
    bad = image_msg(0, "rgb8", colour_of(0, 8, 8), step=3)
    bag = _bag(tmp_path / "bag", extra=[("/camera/image_raw", IMAGE, 0, bad)])
    lines: list[str] = []
    assert contact_sheet.write_contact_sheet(bag, "", tmp_path, progress=lines.append) is None
    assert lines[1] == (
        "      skipped: /camera/image_raw, frame stamped 0.000000000 s: step 3 is less than a row of 8 rgb8 pixels "
        "(24 bytes)"
    )
    assert not (tmp_path / "camera_contact_sheet.png").exists()


def test_a_broken_depth_leaves_the_depth_out(tmp_path: Path) -> None:
    bad = image_msg(0, "16UC1", np.zeros((8, 8), np.uint16))
    bag = _bag(tmp_path / "bag", CameraSpec(duration=0.2, depth=False), [("/camera/depth/image_raw", IMAGE, 0, bad)])
    lines: list[str] = []
    assert contact_sheet.write_contact_sheet(bag, "", tmp_path, progress=lines.append) is not None
    assert lines[1].startswith("      depth left out: /camera/depth/image_raw, frame stamped 0.000000000 s: encoding")


# --- the verb ---------------------------------------------------------------------------------


def test_plot_writes_the_sheet_when_the_bag_has_a_camera(
    bags: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plot", str(bags["camera"]), "-o", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[-1] == str(tmp_path / "camera_contact_sheet.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*PAPER_FIGURES, "camera_contact_sheet.png"])


def test_plot_without_a_camera_is_as_before(
    bags: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plot", str(bags["none"]), "-o", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert len(printed) == 7  # the read line, a line per figure, the paths
    assert not any("[camera]" in line or "contact_sheet" in line for line in printed)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(PAPER_FIGURES)
