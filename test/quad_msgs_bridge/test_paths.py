"""resolve() finds config files by name or by path; $QUADSIM_CONFIG_DIR overrides the tree."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from quad_msgs_bridge import paths
from quad_msgs_bridge.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def source_tree(monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.delenv(paths.CONFIG_ENV, raising=False)
    return REPO / "config"


@pytest.fixture
def own_config(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    config = tmp_path / "config"
    (config / "scenarios").mkdir(parents=True)
    (config / "vehicles").mkdir()
    for name in ("alpha", "beta"):
        (config / "scenarios" / f"{name}.yaml").write_text("name: x\n")
    (config / "scenarios" / "notes.txt").write_text("not a scenario\n")
    monkeypatch.setenv(paths.CONFIG_ENV, str(config))
    return config


def test_config_dir_is_the_source_tree_by_default(source_tree: Path) -> None:
    assert paths.config_dir().resolve() == source_tree


def test_resolve_by_name(source_tree: Path) -> None:
    assert paths.resolve("scenarios", "paper") == paths.config_dir() / "scenarios" / "paper.yaml"
    assert paths.resolve("vehicles", "hummingbird").is_file()
    assert paths.default_vehicle() == paths.resolve("vehicles", "hummingbird")


def test_unknown_name_lists_what_is_available(source_tree: Path) -> None:
    with pytest.raises(
        ConfigError,
        match=r"^no scenario named 'nope' \(available: circle, figure8, hold, hover, pad_hover, paper, square, "
        r"takeoff\)$",
    ):
        paths.resolve("scenarios", "nope")
    with pytest.raises(ConfigError, match=r"^no vehicle named 'crazyflie' \(available: hummingbird\)$"):
        paths.resolve("vehicles", "crazyflie")


def test_resolve_by_path(tmp_path: Path, source_tree: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    own = tmp_path / "mine.yaml"
    own.write_text("name: mine\n")
    assert paths.resolve("scenarios", str(own)) == own
    # A relative path with a separator, and a bare file name with a suffix, are paths too.
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "other").write_text("name: other\n")
    monkeypatch.chdir(tmp_path)
    assert paths.resolve("scenarios", f"sub{os.sep}other") == Path("sub") / "other"
    assert paths.resolve("scenarios", "mine.yaml") == Path("mine.yaml")


def test_a_missing_path_is_not_looked_up_by_name(tmp_path: Path, source_tree: Path) -> None:
    missing = tmp_path / "paper.yaml"
    with pytest.raises(ConfigError, match=r"paper\.yaml: no such scenario file$"):
        paths.resolve("scenarios", str(missing))
    with pytest.raises(ConfigError, match=r"no such vehicle file"):
        paths.resolve("vehicles", str(tmp_path))  # a directory is not a file


def test_environment_overrides_the_config_dir(own_config: Path) -> None:
    assert paths.config_dir() == own_config
    assert paths.resolve("scenarios", "alpha") == own_config / "scenarios" / "alpha.yaml"
    # Only *.yaml files are offered, sorted.
    with pytest.raises(ConfigError, match=r"^no scenario named 'paper' \(available: alpha, beta\)$"):
        paths.resolve("scenarios", "paper")
    with pytest.raises(ConfigError, match=r"^no vehicle named 'hummingbird' \(available: none\)$"):
        paths.default_vehicle()
    with pytest.raises(ConfigError, match=r"\(available: none\)$"):
        paths.resolve("controller", "pid")  # kind directory absent altogether


def test_other_suffix(own_config: Path) -> None:
    assert paths.resolve("scenarios", "notes", suffix=".txt") == own_config / "scenarios" / "notes.txt"


def test_empty_environment_variable_is_ignored(source_tree: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(paths.CONFIG_ENV, "")
    assert paths.config_dir().resolve() == source_tree


def test_workspace_install_sits_beside_the_config_dir(own_config: Path) -> None:
    assert paths.workspace_install() == own_config.parent / "ros_ws" / "install"
