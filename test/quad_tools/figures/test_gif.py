"""gif: the frame times and delays every render GIF shares, and writing the file (one delay per frame, errors)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from quad_tools.errors import CliError
from quad_tools.figures.gif import frame_ms, frame_times, palette_frame, save_gif


def _durations(path: Path) -> list[int]:
    out = []
    with Image.open(path) as im:
        for i in range(int(getattr(im, "n_frames", 1))):
            im.seek(i)
            out.append(int(im.info["duration"]))
    return out


def test_frame_times_and_delays() -> None:
    np.testing.assert_allclose(frame_times(1.0, 2.0, 4, 1.0), [1.0, 1.25, 1.5, 1.75, 2.0])
    assert len(frame_times(0.0, 0.0, 20, 1.0)) == 1  # a single instant is one frame
    with pytest.raises(CliError, match=r"^--fps must be positive, got -2$"):
        frame_times(0.0, 1.0, -2, 1.0)
    with pytest.raises(CliError, match=r"^--speed must be positive, got 0$"):
        frame_times(0.0, 1.0, 20, 0.0)
    assert (frame_ms(20), frame_ms(10), frame_ms(30), frame_ms(100)) == (50, 100, 33, 20)


def test_palette_frame_keeps_a_few_colours_exactly() -> None:
    rgb = np.zeros((12, 16, 3), np.uint8)
    rgb[3, 5] = (255, 0, 0)
    rgb[:, 10:] = (0, 128, 255)
    frame = palette_frame(rgb)
    assert frame.mode == "P" and frame.size == (16, 12)
    np.testing.assert_array_equal(np.asarray(frame.convert("RGB")), rgb)


def test_save_gif_one_delay_per_frame(tmp_path: Path) -> None:
    frames = [palette_frame(np.full((8, 8, 3), v, np.uint8)) for v in (0, 100, 200)]
    save_gif(frames, tmp_path / "a.gif", [100, 200, 300])
    assert _durations(tmp_path / "a.gif") == [100, 200, 300]
    save_gif(frames, tmp_path / "b.gif", 50)
    assert _durations(tmp_path / "b.gif") == [50, 50, 50]


def test_save_gif_errors(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"cannot write .*a.gif: no frames to write$"):
        save_gif([], tmp_path / "a.gif", 50)
    frame = palette_frame(np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(CliError, match=r"cannot write .*missing/a.gif: No such file or directory$"):
        save_gif([frame, frame], tmp_path / "missing" / "a.gif", 50)
