"""``quadsim bag`` parsing and bad input: one clear line, a non-zero exit, never a traceback."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from bagsupport import write_bag

from quad_tools.cli.bag import info, play, record, reindex
from quad_tools.cli.main import build_parser, main


def test_sub_verbs_and_defaults() -> None:
    parser = build_parser()
    args = parser.parse_args(["bag", "play", "b"])
    assert args.func is play.main
    assert (args.rate, args.clock, args.topics, args.loop, args.start_offset) == (1.0, None, None, False, 0.0)
    args = parser.parse_args(["bag", "play", "b", "--clock", "--rate", "2", "--topics", "/odom", "imu/data"])
    assert args.clock == 40.0 and args.rate == 2.0 and args.topics == ["/odom", "imu/data"]
    assert parser.parse_args(["bag", "play", "b", "--clock", "100"]).clock == 100.0
    assert parser.parse_args(["bag", "info", "b"]).func is info.main
    assert parser.parse_args(["bag", "reindex", "b"]).func is reindex.main
    args = parser.parse_args(["bag", "record", "-a", "-o", "out", "--use-sim-time"])
    assert args.func is record.main and args.all and args.output == Path("out") and args.use_sim_time
    assert not args.compress and parser.parse_args(["bag", "record", "-a", "--compress"]).compress


@pytest.mark.parametrize("argv", [["bag"], ["bag", "play", "b", "--rate", "0"], ["bag", "frobnicate"]])
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2
    assert "usage:" in capsys.readouterr().err


def test_default_output_is_named_like_ros2() -> None:
    assert re.fullmatch(r"rosbag2_\d{4}_\d{2}_\d{2}-\d{2}_\d{2}_\d{2}", record.default_output().name)


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("quadsim bag: error: ")
    return lines[0]


def test_record_refuses_an_existing_dir(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", "record", "-a", "-o", str(tmp_path)]) == 2
    assert "exists already" in one_error_line(capsys)


def test_record_needs_all_or_topics(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", "record"]) == 2
    assert "-a/--all" in one_error_line(capsys)


@pytest.mark.parametrize("verb", ["info", "play", "reindex"])
def test_missing_bag(verb: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", verb, str(tmp_path / "nope")]) == 2
    assert "does not exist" in one_error_line(capsys)


@pytest.mark.parametrize("verb", ["info", "play"])
def test_dir_without_metadata_suggests_reindex(verb: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", verb, str(tmp_path)]) == 2
    line = one_error_line(capsys)
    assert "no metadata.yaml" in line and "quadsim bag reindex" in line


def test_reindex_of_a_dir_without_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bag", "reindex", str(tmp_path)]) == 2
    assert "no MCAP file" in one_error_line(capsys)


@pytest.mark.parametrize("text", ["{{{ not yaml", "rosbag2_bagfile_information: {version: 9}\n", "[]\n"])
def test_unreadable_metadata(text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "metadata.yaml").write_text(text)
    assert main(["bag", "info", str(tmp_path)]) == 2
    assert "not a rosbag2 metadata file" in one_error_line(capsys)


def test_unreadable_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "bag"
    write_bag(bag, steps=3)
    (bag / "bag.mcap").write_bytes(b"garbage, not an MCAP file")
    assert main(["bag", "play", str(bag)]) == 2
    assert "cannot read" in one_error_line(capsys)


def test_unknown_topic_in_play(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "bag"
    write_bag(bag, steps=3)
    assert main(["bag", "play", str(bag), "--topics", "/odom", "/nope"]) == 2
    line = one_error_line(capsys)
    assert "/nope is not in bag" in line and "/odom" in line


def test_a_subprocess_prints_one_line_and_no_traceback(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "quad_tools.cli.main", "bag", "info", str(tmp_path / "missing")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == f"quadsim bag: error: bag {tmp_path / 'missing'} does not exist"
    assert "Traceback" not in result.stderr
