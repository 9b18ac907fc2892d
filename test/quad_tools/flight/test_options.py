"""The node graph `quadsim fly` builds, for one vehicle and for a swarm, without starting it."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from quad_controller.scenario import load_scenario, scenario_path
from quad_msgs_bridge.paths import resolve
from quad_tools.cli.main import build_parser
from quad_tools.errors import CliError
from quad_tools.flight.composed import write_params_file
from quad_tools.flight.graph import NodeSpec
from quad_tools.flight.options import graph_specs


def specs(*argv: str) -> list[NodeSpec]:
    args = build_parser().parse_args(["fly", *argv])
    path = scenario_path("paper")
    return graph_specs(load_scenario(path), path, args, duration=2.0)


def test_one_vehicle_is_the_contract_without_namespaces() -> None:
    graph = specs()
    assert [s.key for s in graph] == ["sim_node", "filter_node", "pid_node", "setpoint_node"]
    assert "vehicles" not in graph[0].parameters  # the sim's default: one vehicle
    assert "offset" not in graph[3].parameters


def test_each_vehicle_gets_its_own_chain_under_its_namespace() -> None:
    graph = specs("--vehicles", "3", "--spacing", "2", "--stagger", "0.5")
    assert [s.key for s in graph] == [
        "sim_node",
        *(f"quad{i}/{n}" for i in range(3) for n in ("filter_node", "pid_node", "setpoint_node")),
    ]
    sim = graph[0].parameters
    assert (sim["vehicles"], sim["formation"], sim["spacing"]) == (3, "line", 2.0)
    offsets = [s.parameters["offset"] for s in graph if s.name == "setpoint_node"]
    # In a line along +x, 2 m apart; vehicle i's altitude raised by i * 0.5 m.
    assert offsets == [[0.0, 0.0, 0.0], [2.0, 0.0, 0.5], [4.0, 0.0, 1.0]]


def test_a_grid_places_the_setpoints_where_the_sim_places_the_vehicles() -> None:
    graph = specs("--vehicles", "4", "--formation", "grid")
    offsets = [s.parameters["offset"][:2] for s in graph if s.name == "setpoint_node"]
    assert offsets == [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]


def test_the_params_file_has_one_section_per_node_under_its_namespace(tmp_path: Path) -> None:
    graph = specs("--vehicles", "2")
    data = yaml.safe_load(write_params_file(graph, tmp_path / "params.yaml").read_text())
    assert list(data) == [
        "/sim_node",
        *(f"/quad{i}/{n}" for i in range(2) for n in ("filter_node", "pid_node", "setpoint_node")),
    ]
    assert data["/quad1/setpoint_node"]["ros__parameters"]["offset"] == [1.0, 0.0, 0.0]
    assert data["/sim_node"]["ros__parameters"]["vehicles"] == 2


@pytest.mark.parametrize("n", [1, 2])
def test_every_node_key_is_unique(n: int) -> None:
    keys = [s.key for s in specs("--vehicles", str(n))]
    assert len(keys) == len(set(keys))


def test_the_layout_options_exclude_each_other() -> None:
    from quad_tools.cli import fly
    from quad_tools.cli.main import build_parser
    from quad_tools.errors import CliError

    parser = build_parser()
    with pytest.raises(SystemExit):
        parser.parse_args(["fly", "--composed", "--isolated"])  # argparse: not allowed with
    args = parser.parse_args(["fly", "--isolated", "--no-intra-process"])
    with pytest.raises(CliError, match=r"^--no-intra-process is for the composed layout"):
        fly.main(args)


def test_a_gains_file_reaches_every_pid_node(tmp_path: Path) -> None:
    gains = tmp_path / "mine.yaml"
    gains.write_text(resolve("controller", "pid").read_text().replace("kp: {value: 25.0", "kp: {value: 30.0", 1))
    pids = [s for s in specs("--vehicles", "2", "--gains", str(gains)) if s.name == "pid_node"]
    assert [s.parameters["gains_file"] for s in pids] == [str(gains.resolve())] * 2
    assert all("gains_file" not in s.parameters for s in specs() if s.name == "pid_node")  # default: pid.yaml


def test_a_bad_gains_file_is_refused_before_anything_starts(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(resolve("controller", "pid").read_text().replace("kp: {value: 25.0", "kp: {value: -1.0", 1))
    with pytest.raises(CliError, match=r"bad\.yaml.*roll"):
        specs("--gains", str(bad))
    with pytest.raises(CliError, match="no-such-gains"):
        specs("--gains", "no-such-gains")


def test_the_world_reaches_the_simulator_and_a_bad_one_is_refused_first(tmp_path: Path) -> None:
    from quad_tools.flight.options import plan_from_args

    assert specs()[0].parameters["world"] == "empty"
    assert specs("--world", "checkerboard")[0].parameters["world"] == "checkerboard"
    for world, match in (("moon", r"no world named 'moon'"), (str(tmp_path / "w.yaml"), r"w\.yaml: no such world")):
        args = build_parser().parse_args(["fly", "--world", world, "--out", str(tmp_path / "run")])
        with pytest.raises(CliError, match=match):
            plan_from_args(args)
    assert not (tmp_path / "run").exists()


def test_the_camera_renderer_reaches_the_simulator() -> None:
    assert specs()[0].parameters["camera_renderer"] == "raycast"
    assert specs("--camera-renderer", "tiny")[0].parameters["camera_renderer"] == "tiny"
    assert specs("--camera-renderer", "egl")[0].parameters["camera_renderer"] == "egl"
    assert specs("--camera-renderer", "raycast")[0].parameters["camera_renderer"] == "raycast"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["fly", "--camera-renderer", "vulkan"])


def test_a_camera_faster_than_the_sensor_steps_is_refused_before_anything_starts(tmp_path: Path) -> None:
    from quad_tools.flight.options import plan_from_args

    data = yaml.safe_load(resolve("sensors", "camera").read_text())
    data["camera"]["rate"] = {"value": 1000.0, "unit": "Hz"}
    suite = tmp_path / "fast.yaml"
    suite.write_text(yaml.safe_dump(data))
    args = build_parser().parse_args(["fly", "--sensors", str(suite), "--out", str(tmp_path / "run")])
    with pytest.raises(CliError, match=r"^\S*fast\.yaml: camera\.rate = 1000 Hz is out of range .*500 Hz\)$"):
        plan_from_args(args)
    assert not (tmp_path / "run").exists()


def test_foxglove_takes_an_optional_port() -> None:
    parse = build_parser().parse_args
    assert parse(["fly"]).foxglove is None
    assert parse(["fly", "--foxglove"]).foxglove == 8765  # foxglove_bridge's default
    assert parse(["fly", "--foxglove", "9001"]).foxglove == 9001


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--foxglove", "0"], r"^Foxglove bridge: port 0 is out of range \[1, 65535\]$"),
        (["--foxglove", "70000"], r"^Foxglove bridge: port 70000 is out of range \[1, 65535\]$"),
        (["--foxglove", "9090", "--view"], r"^--web-port .* and Foxglove bridge both asked for port 9090; "),
    ],
)
def test_a_bad_foxglove_port_is_one_line_before_anything_starts(tmp_path: Path, argv: list[str], match: str) -> None:
    from quad_tools.flight.options import plan_from_args

    args = build_parser().parse_args(["fly", "--out", str(tmp_path / "run"), *argv])
    with pytest.raises(CliError, match=match):
        plan_from_args(args)
    assert not (tmp_path / "run").exists()


def test_a_foxglove_port_in_use_is_refused_before_anything_starts(tmp_path: Path) -> None:
    import socket

    from quad_tools.flight.options import plan_from_args

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        args = build_parser().parse_args(["fly", "--out", str(tmp_path / "run"), "--foxglove", str(port)])
        with pytest.raises(
            CliError, match=rf"^Foxglove bridge: port {port} on 127\.0\.0\.1 is in use; choose another$"
        ):
            plan_from_args(args)
    assert not (tmp_path / "run").exists()


def test_compress_reaches_the_plan_and_needs_a_bag(tmp_path: Path) -> None:
    from quad_tools.flight.options import plan_from_args

    parse = build_parser().parse_args
    assert plan_from_args(parse(["fly", "--compress", "--out", str(tmp_path / "a")])).compress is True
    assert plan_from_args(parse(["fly", "--out", str(tmp_path / "b")])).compress is False
    with pytest.raises(CliError, match=r"^--compress is for the bag; --no-record writes none$"):
        plan_from_args(parse(["fly", "--compress", "--no-record", "--out", str(tmp_path / "c")]))


def test_the_readers_options_reach_the_simulator() -> None:
    sim = specs()[0].parameters
    assert (sim["discovery_settle"], sim["reader_window"]) == (3.0, 250)
    sim = specs("--discovery-settle", "0", "--reader-window", "0")[0].parameters
    assert (sim["discovery_settle"], sim["reader_window"]) == (0.0, 0)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--reader-window", "501"], "expected 0 to 500 steps, got 501"),
        (["--reader-window", "x" * 300], "expected a whole number of steps"),
        (["--discovery-settle", "-1"], "discovery-settle"),
    ],
)
def test_bad_readers_options_are_refused_in_one_line(
    argv: list[str], match: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit):
        build_parser().parse_args(["fly", *argv])
    err = capsys.readouterr().err
    assert match in err
    assert len(err.splitlines()[-1]) < 200  # the bad input is quoted as an excerpt
