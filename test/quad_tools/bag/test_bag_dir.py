"""The run directory that ``fly`` prints stands for its bag in every verb that reads one (issue 12's friction)."""

from __future__ import annotations

from pathlib import Path

import pytest
from bagsupport import write_bag
from synthetic_flight_bag import FlightSpec, write_flight_bag

from quad_tools.bag.bagfile import bag_dir, load
from quad_tools.bag.typed_reader import open_bag
from quad_tools.cli.main import main
from quad_tools.errors import CliError


def test_a_run_directory_stands_for_its_bag(tmp_path: Path) -> None:
    write_bag(tmp_path / "run" / "bag", steps=11)
    assert bag_dir(tmp_path / "run") == tmp_path / "run" / "bag"
    assert bag_dir(tmp_path / "run" / "bag") == tmp_path / "run" / "bag"  # a bag is itself
    assert load(tmp_path / "run").path == tmp_path / "run" / "bag"
    reader = open_bag(tmp_path / "run")
    try:
        assert reader.duration > 0
    finally:
        reader.close()


def test_a_directory_with_bag_files_of_its_own_is_not_redirected(tmp_path: Path) -> None:
    write_bag(tmp_path / "x", steps=3)
    (tmp_path / "x" / "bag").mkdir()  # a subdirectory that happens to be called bag
    assert bag_dir(tmp_path / "x") == tmp_path / "x"
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "cut_0.mcap").write_bytes(b"")  # a bag cut off before its metadata.yaml
    (tmp_path / "cut" / "bag").mkdir()
    assert bag_dir(tmp_path / "cut") == tmp_path / "cut"


def test_a_directory_without_a_bag_is_still_named(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(CliError, match=r"empty has no metadata\.yaml"):
        load(tmp_path / "empty")
    with pytest.raises(CliError, match=r"empty is not a rosbag2 bag: it has no metadata\.yaml"):
        open_bag(tmp_path / "empty")


def test_info_plot_and_render_take_the_run_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "paper-20261218"
    write_flight_bag(run / "bag", FlightSpec(duration=0.2))
    assert main(["bag", "info", str(run)]) == 0
    assert "Duration:" in capsys.readouterr().out
    assert main(["plot", str(run)]) == 0
    assert (run / "fig8_states.png").is_file()  # beside the bag: in the run directory
    assert main(["render", str(run), "--fps", "5"]) == 0
    assert any(run.glob("*.gif"))
