"""A mission's figures: command/trajectory read from the bag, the position error, the path and error PNGs.

The synthetic flight (synthetic_flight_bag) gets a reference of two waypoints, sent the way
RotorS's waypoint publisher does (a transform and no twists), at 100 Hz against the odometry's
500 Hz; a moving reference carries velocities and accelerations. The paper's bag has no
reference: its reading and its figures are as before.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from PIL import Image
from synthetic_flight_bag import TYPESTORE, FlightSpec, write_flight_bag, z_of

from quad_controller.trajectory_spec import Tracking
from quad_tools.bag.bagdata import FlightData, read_flight
from quad_tools.cli.main import main
from quad_tools.cli.plot import settle_time
from quad_tools.errors import CliError
from quad_tools.figures import tracking as fig_module
from quad_tools.flight import flight as flight_module

TYPE = "trajectory_msgs/msg/MultiDOFJointTrajectory"
SPEC = FlightSpec()  # 2 s at 500 Hz
REF_RATE = 100.0  # Hz
A, B = (0.0, 0.0, 1.5), (1.0, 0.0, 1.5)  # the waypoints: A before 1 s, B (yaw 90 deg) from 1 s on
SWITCH = 1.0  # s
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TRACKING_PNGS = (fig_module.PATH_FIG, fig_module.ERROR_FIG)
BLUE = (31, 119, 180)  # tab:blue, the flown path
RED = (214, 39, 40)  # tab:red, the 3D error


def _point(
    position: tuple[float, float, float],
    yaw: float,
    velocity: tuple[float, float, float] | None = None,
    acceleration: tuple[float, float, float] | None = None,
) -> Any:
    T = TYPESTORE.types
    V3 = T["geometry_msgs/msg/Vector3"]

    def twists(v: tuple[float, float, float] | None) -> list[Any]:
        return [] if v is None else [T["geometry_msgs/msg/Twist"](linear=V3(*v), angular=V3(0.0, 0.0, 0.0))]

    return T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
        transforms=[
            T["geometry_msgs/msg/Transform"](
                translation=V3(*position),
                rotation=T["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
            )
        ],
        velocities=twists(velocity),
        accelerations=twists(acceleration),
        time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
    )


def trajectory(t_ns: int, points: list[Any], ns: str = "") -> tuple[str, str, int, Any]:
    """One command/trajectory message, as write_flight_bag's ``extra`` takes it."""
    T = TYPESTORE.types
    header = T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="odom"
    )
    msg = T[TYPE](header=header, joint_names=["base_link"], points=points)
    return (f"/{ns}/command/trajectory" if ns else "/command/trajectory", TYPE, t_ns, msg)


def waypoints(duration: float = SPEC.duration, ns: str = "") -> list[tuple[str, str, int, Any]]:
    """A at 100 Hz until SWITCH, then B; the first stamp re-sent with other values, and one point-less message."""
    out = []
    for k in range(round(duration * REF_RATE) + 1):
        t = k / REF_RATE
        out.append(trajectory(round(t * 1e9), [_point(A, 0.0) if t < SWITCH else _point(B, math.pi / 2)], ns))
    out.insert(1, trajectory(0, [_point((9.0, 9.0, 9.0), 0.0)], ns))  # a re-send of stamp 0: dropped
    out.append(trajectory(round((duration + 0.5) * 1e9), [], ns))  # no point: malformed, dropped
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("tracking")
    out = {"mission": root / "run" / "bag", "paper": root / "paper" / "bag", "moving": root / "moving"}
    out["mission"].parent.mkdir()
    out["paper"].parent.mkdir()
    write_flight_bag(out["mission"], SPEC, extra=waypoints())
    write_flight_bag(out["paper"], SPEC)
    moving = [
        trajectory(round(t * 1e9), [_point((t, 2 * t, 1.5), 0.3, (1.0, 2.0, 0.0), (0.1, 0.2, -0.3))])
        for t in np.arange(0, 0.41, 0.1)
    ]
    write_flight_bag(out["moving"], FlightSpec(duration=0.4), extra=moving)
    return out


@pytest.fixture(scope="module")
def mission(bags: dict[str, Path]) -> FlightData:
    return read_flight(bags["mission"])


def _lines(fig: Figure, label: str, axes: Sequence[Axes] | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (x, y) data of the lines whose label starts with ``label``, in ``axes`` (default: all of fig's)."""
    return [
        (np.asarray(line.get_xdata()), np.asarray(line.get_ydata()))
        for ax in (fig.axes if axes is None else axes)
        for line in ax.get_lines()
        if str(line.get_label()).startswith(label)
    ]


def _pixels_near(path: Path, colour: tuple[int, int, int], tol: int = 30) -> int:
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    return int(np.sum(np.all(np.abs(rgb - np.array(colour)) <= tol, axis=2)))


def _check_png(path: Path) -> None:
    assert path.is_file() and path.read_bytes()[:8] == PNG_MAGIC
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG" and im.width >= 900 and im.height >= 600
        grey = np.asarray(im.convert("L"))
    assert (grey < 250).mean() > 0.02  # not blank: axes, text and lines drawn


# --- reading ----------------------------------------------------------------------------------


def test_read_flight_reads_the_reference_keyed_by_stamp(mission: FlightData) -> None:
    ref = mission.reference
    assert ref is not None
    n = round(SPEC.duration * REF_RATE) + 1
    assert ref.values.shape == (n, 10) and len(ref.t) == n
    np.testing.assert_allclose(ref.t, np.arange(n) / REF_RATE, atol=1e-12)
    before = ref.t < SWITCH
    np.testing.assert_allclose(ref.position[before], np.tile(A, (before.sum(), 1)))  # the re-send of 0 dropped
    np.testing.assert_allclose(ref.position[~before], np.tile(B, ((~before).sum(), 1)))
    np.testing.assert_allclose(ref.yaw, np.where(before, 0.0, math.pi / 2), atol=1e-12)
    assert not ref.velocity.any() and not ref.acceleration.any()  # no twists: zero
    stats = mission.stats["/command/trajectory"]
    assert (stats.messages, stats.duplicates, stats.malformed) == (n + 2, 1, 1)
    assert len(mission.odom.t) == SPEC.steps  # the other series are as before


def test_read_flight_reads_velocity_and_acceleration(bags: dict[str, Path]) -> None:
    ref = read_flight(bags["moving"]).reference
    assert ref is not None and ref.values.shape == (5, 10)
    t = np.arange(5) * 0.1
    np.testing.assert_allclose(ref.values[:, :3], np.column_stack([t, 2 * t, np.full(5, 1.5)]), atol=1e-12)
    np.testing.assert_allclose(ref.yaw, 0.3, atol=1e-12)
    np.testing.assert_allclose(ref.velocity, np.tile((1.0, 2.0, 0.0), (5, 1)))
    np.testing.assert_allclose(ref.acceleration, np.tile((0.1, 0.2, -0.3), (5, 1)))


def test_the_reference_is_read_under_the_namespace(tmp_path: Path) -> None:
    bag = tmp_path / "ns"
    write_flight_bag(bag, FlightSpec(duration=0.2, namespace="quad1"), extra=waypoints(0.2, ns="quad1"))
    ref = read_flight(bag, "quad1").reference
    assert ref is not None and len(ref.t) == 21
    other = tmp_path / "other"
    write_flight_bag(other, FlightSpec(duration=0.2, namespace="quad0"), extra=waypoints(0.2, ns="quad1"))
    assert read_flight(other, "quad0").reference is None  # another vehicle's reference is not this one's


def test_the_paper_bag_has_no_reference_and_reads_as_before(bags: dict[str, Path], tmp_path: Path) -> None:
    data = read_flight(bags["paper"])
    assert data.reference is None
    assert "/command/trajectory" not in data.stats
    assert len(data.odom.t) == SPEC.steps
    assert data.estimate is not None and data.setpoint is not None and data.command is not None
    lines: list[str] = []
    assert fig_module.write_tracking_figures(data, tmp_path, progress=lines.append, settle_time=1.0) == []
    assert lines == [] and list(tmp_path.iterdir()) == []
    with pytest.raises(CliError, match="no /command/trajectory"):
        fig_module.figure_path(data)
    with pytest.raises(CliError, match="no /command/trajectory"):
        fig_module.figure_error(data)


# --- the error series -------------------------------------------------------------------------


def test_position_errors_by_hand() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0])
    position = np.array([[0.0, 0.0, 1.0], [3.0, 4.0, 1.0], [3.0, 4.0, 3.0], [0.0, 0.0, 0.0]])
    ref_t = np.array([0.5, 2.0])  # the first point also stands for the time before it
    ref = np.zeros((2, 10))
    ref[0, :3], ref[1, :3] = (0.0, 0.0, 1.0), (3.0, 4.0, 1.0)
    err = fig_module.position_errors(t, position, ref_t, ref)
    np.testing.assert_allclose(err.t, t)
    np.testing.assert_allclose(err.total, [0.0, 5.0, 2.0, math.sqrt(26.0)])
    np.testing.assert_allclose(err.horizontal, [0.0, 5.0, 0.0, 5.0])
    np.testing.assert_allclose(err.vertical, [0.0, 0.0, 2.0, -1.0])  # signed: below is negative
    assert err.rms_after(2.0) == pytest.approx(math.sqrt((4.0 + 26.0) / 2))
    assert err.rms_after(0.0) == pytest.approx(math.sqrt((25.0 + 4.0 + 26.0) / 4))
    assert err.rms_after(3.5) is None
    with pytest.raises(ValueError, match="no reference point"):
        fig_module.position_errors(t, position, np.zeros(0), np.zeros((0, 10)))


def test_position_errors_of_the_bag(mission: FlightData) -> None:
    t = mission.odom.t
    x, y, z = 0.01 * t, -0.02 * t, z_of(t)
    ref_x = np.where(t < SWITCH, A[0], B[0])
    assert mission.reference is not None
    err = fig_module.position_errors(t, mission.odom.position, mission.reference.t, mission.reference.values)
    np.testing.assert_allclose(err.horizontal, np.hypot(x - ref_x, y), atol=1e-9)
    np.testing.assert_allclose(err.vertical, z - 1.5, atol=1e-9)


def test_waypoint_starts() -> None:
    ref = np.zeros((5, 10))
    ref[2:, 0] = 1.0  # a new point at index 2
    ref[4, 3] = 0.5  # a new heading at index 4
    np.testing.assert_array_equal(fig_module.waypoint_starts(np.arange(5.0), ref), [0, 2, 4])
    ref[1, 4] = 0.1  # a moving reference has no waypoints
    assert len(fig_module.waypoint_starts(np.arange(5.0), ref)) == 0


# --- the figures ------------------------------------------------------------------------------


def test_path_figure_top_view_and_3d(mission: FlightData) -> None:
    fig = fig_module.figure_path(mission)
    top, side = fig.axes
    assert side.name == "3d" and top.name == "rectilinear"
    assert (top.get_xlabel(), top.get_ylabel()) == ("x (m)", "y (m)")
    assert side.get_zlabel() == "z (m)"  # type: ignore[attr-defined]
    assert top.get_aspect() == 1.0  # equal axes
    assert mission.reference is not None
    ((ref_x, ref_y),) = _lines(fig, "reference", [top])
    np.testing.assert_allclose(ref_x, mission.reference.position[:, 0])
    np.testing.assert_allclose(ref_y, mission.reference.position[:, 1])
    ((x, y),) = _lines(fig, "flown (odom)", [top])
    np.testing.assert_allclose(np.column_stack([x, y]), mission.odom.position[:, :2])
    (line3d,) = [line for line in side.get_lines() if line.get_label() == "flown (odom)"]
    np.testing.assert_allclose(np.column_stack(line3d.get_data_3d()), mission.odom.position)  # type: ignore[attr-defined]
    ((wx, wy),) = _lines(fig, "waypoints", [top])
    np.testing.assert_allclose(np.column_stack([wx, wy]), [A[:2], B[:2]])
    assert [t.get_text() for t in top.texts] == ["0", "1"]


def test_error_figure_lines_and_settle_time(mission: FlightData) -> None:
    assert mission.reference is not None
    ref = mission.reference
    err = fig_module.position_errors(mission.odom.t, mission.odom.position, ref.t, ref.values)
    fig = fig_module.figure_error(mission, settle_time=0.5)
    total_ax, vertical_ax = fig.axes
    assert total_ax.get_ylabel() == "position error (cm)" and vertical_ax.get_ylabel() == "vertical error (cm)"
    assert vertical_ax.get_xlabel() == "time (s)"
    ((t, total),) = _lines(fig, "3D")
    np.testing.assert_allclose(t, mission.odom.t)
    np.testing.assert_allclose(total, err.total * 100.0)
    ((_, horizontal),) = _lines(fig, "horizontal")
    np.testing.assert_allclose(horizontal, err.horizontal * 100.0)
    ((_, vertical),) = _lines(fig, "vertical")
    np.testing.assert_allclose(vertical, err.vertical * 100.0)
    rms = err.rms_after(0.5)
    assert rms is not None
    assert f"rms {rms * 100:.2f} cm from 0.50 s" in str(total_ax.get_lines()[0].get_label())
    ((settle_x, _),) = _lines(fig, "scored from 0.50 s")
    np.testing.assert_allclose(settle_x, [0.5, 0.5])
    ((switch_x, _),) = _lines(fig, "next waypoint")
    np.testing.assert_allclose(switch_x, [SWITCH, SWITCH])

    unmarked = fig_module.figure_error(mission)  # the settle time is not in the bag
    assert _lines(unmarked, "scored from") == []
    late = fig_module.figure_error(mission, settle_time=SPEC.duration + 1.0)
    assert _lines(late, "scored from") == []
    assert "no sample scored" in str(late.axes[0].get_lines()[0].get_label())


def test_write_tracking_figures_writes_two_non_blank_pngs(mission: FlightData, tmp_path: Path) -> None:
    lines: list[str] = []
    written = fig_module.write_tracking_figures(mission, tmp_path, progress=lines.append, settle_time=0.5)
    assert written == [tmp_path / name for name in TRACKING_PNGS]
    for path in written:
        _check_png(path)
    assert _pixels_near(tmp_path / fig_module.PATH_FIG, BLUE) > 200  # the flown path is drawn
    assert _pixels_near(tmp_path / fig_module.ERROR_FIG, RED) > 200  # the 3D error is drawn
    assert lines == [
        f"[tracking] flown path against the reference -> {tmp_path / fig_module.PATH_FIG}",
        f"[tracking] position error -> {tmp_path / fig_module.ERROR_FIG}",
    ]


# --- the verbs --------------------------------------------------------------------------------


def test_settle_time_from_the_run_directory(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    assert settle_time(bag) is None  # no summary.json beside the bag
    (tmp_path / "summary.json").write_text("{not json")
    assert settle_time(bag) is None
    (tmp_path / "summary.json").write_text(json.dumps({"tracking_from_s": 7.28}))
    assert settle_time(bag) == 7.28
    (tmp_path / "summary.json").write_text(json.dumps({"tracking_from_s": None}))  # an attitude flight
    assert settle_time(bag) is None
    many = {"vehicles": {"quad0": {"tracking_from_s": 1.5}, "quad1": {"tracking_from_s": 2.5}}}
    (tmp_path / "summary.json").write_text(json.dumps(many))
    assert (settle_time(bag, "quad1"), settle_time(bag, "/quad0"), settle_time(bag)) == (2.5, 1.5, None)


def test_quadsim_plot_draws_the_tracking_figures_of_a_run_directory(
    bags: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    run = bags["mission"].parent
    (run / "summary.json").write_text(json.dumps({"tracking_from_s": 0.5}))
    assert main(["plot", str(run)]) == 0  # the run directory stands for its bag
    printed = capsys.readouterr().out.splitlines()
    for name in TRACKING_PNGS:
        _check_png(run / name)
        assert str(run / name) in printed
    assert printed[-2:] == [str(run / name) for name in TRACKING_PNGS]


def test_quadsim_plot_of_the_paper_bag_draws_no_tracking_figure(
    bags: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plot", str(bags["paper"]), "-o", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "[tracking]" not in printed and "tracking_" not in printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig7_motors.png", "fig8_states.png", "filter_vs_truth.png"]


def test_fly_plot_draws_the_tracking_figures_with_the_plan_settle_time(
    bags: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(bags["mission"], tmp_path / "bag")
    plan = flight_module.FlightPlan(
        scenario="square", duration=SPEC.duration, out=tmp_path, specs=(), quiet=True, tracking=Tracking(0.5)
    )
    seen: list[float | None] = []
    real = fig_module.write_tracking_figures

    def spy(data: FlightData, out: Path, **kwargs: Any) -> list[Path]:
        seen.append(kwargs["settle_time"])
        return real(data, out, **kwargs)

    monkeypatch.setattr(fig_module, "write_tracking_figures", spy)
    flight_module._plot(tmp_path, plan)
    printed = capsys.readouterr().out.splitlines()
    assert seen == [0.5]
    assert printed[-2:] == [f"figure: {tmp_path / name}" for name in TRACKING_PNGS]
    for name in TRACKING_PNGS:
        _check_png(tmp_path / name)
