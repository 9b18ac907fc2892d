"""TUM files: write-then-read gives the same trajectory, nanoseconds exact; a bad line names file and line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.poses import Trajectory
from quad_tools.trajectory.tum import read_tum, write_tum


def test_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    traj = Trajectory.of(np.cumsum(rng.integers(1, 10**9, 50)), rng.normal(size=(50, 3)) * 100, q)
    back = read_tum(write_tum(tmp_path / "sub" / "t.tum", traj))
    assert np.array_equal(back.stamps_ns, traj.stamps_ns)
    assert np.array_equal(back.positions, traj.positions)
    assert back.quaternions == pytest.approx(traj.quaternions, abs=1e-15)


def test_lines_are_timestamp_position_then_xyzw(tmp_path: Path) -> None:
    traj = Trajectory.of([1_500_000_001], [[1.0, 2.0, 3.0]], [[0.0, 0.0, 0.0, 1.0]])
    lines = write_tum(tmp_path / "t.tum", traj).read_text().splitlines()
    assert lines[0].startswith("#")
    assert lines[1] == "1.500000001 1 2 3 0 0 0 1"


def test_reads_commas_and_short_fractions(tmp_path: Path) -> None:
    path = tmp_path / "t.tum"
    path.write_text("# comment\n\n1.5,0,0,0,0,0,0,1\n2 0 0 0 0 0 0 1\n")
    assert read_tum(path).stamps_ns.tolist() == [1_500_000_000, 2_000_000_000]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("1.0 0 0 0 0 0 1\n", r"t.tum:1: 7 fields, a TUM line has 8"),
        ("# only\n", "holds no poses"),
        ("abc 0 0 0 0 0 0 1\n", r"t.tum:1: the timestamp 'abc' is not a number"),
        ("1.0 0 0 x 0 0 0 1\n", r"t.tum:1: a pose value is not a number"),
        ("1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "t.tum: the stamps of a trajectory must be strictly increasing"),
    ],
)
def test_bad_files_are_one_line(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "t.tum"
    path.write_text(text)
    with pytest.raises(TrajectoryError, match=match):
        read_tum(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(TrajectoryError, match="cannot read the TUM file"):
        read_tum(tmp_path / "none.tum")
