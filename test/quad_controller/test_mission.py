"""Missions (mission.py): the scenario a reference is flown in, and check_feasible's refusals, each with the
worst the reference asks and when, the numbers worked out here from the path's own equation."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from quad_controller.min_snap import minimum_snap
from quad_controller.mission import CHECK_PERIOD, THRUST_MARGIN, check_feasible, load_mission, waypoint_reference
from quad_controller.position_gains import PositionGains, default_position_gains_path, load_position_gains
from quad_controller.reference import ReferencePoint
from quad_controller.scenario import scenario_path
from quad_controller.trajectories import MinimumSnap, SmoothedWaypoints, WaypointSteps, circle
from quad_controller.trajectory_spec import Tracking
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import VehicleParams

G = 9.81


@pytest.fixture(scope="module")
def position_gains() -> PositionGains:
    return load_position_gains(default_position_gains_path())


def refusal_time(message: str) -> float:
    found = re.search(r"\(at t = (\d+\.\d\d) s\)$", message)
    assert found, message
    return float(found.group(1))


@pytest.mark.parametrize("name", ["circle", "figure8", "square", "hold"])
def test_the_bundled_missions_are_feasible(params: VehicleParams, position_gains: PositionGains, name: str) -> None:
    m = load_mission(scenario=scenario_path(name))
    assert m.is_mission and m.reference is not None
    check_feasible(m.reference, duration=m.duration, vehicle=params, gains=position_gains, where=name)


@pytest.mark.parametrize("speed", [0.5, 1.0])
def test_the_square_smoothed_at_a_walking_pace_is_feasible(
    params: VehicleParams, position_gains: PositionGains, speed: float
) -> None:
    m = load_mission(scenario=None, waypoints=resolve("waypoints", "square", suffix=".txt"), smooth_speed=speed)
    assert m.reference is not None
    check_feasible(m.reference, duration=m.duration, vehicle=params, gains=position_gains, where="square")


def test_a_circle_too_fast_for_max_speed_is_refused(params: VehicleParams, position_gains: PositionGains) -> None:
    ref = circle(center=(0, 0), radius=5.0, altitude=1.5, speed=4.0, clockwise=False, ramp=2.0, duration=10.0)
    with pytest.raises(
        ConfigError, match=r"^fast: the reference moves at up to 4\.00 m/s, above the position loop's "
    ) as info:
        check_feasible(ref, duration=10.0, vehicle=params, gains=position_gains, where="fast")
    assert "max_speed 3 m/s" in str(info.value)
    assert 2.0 <= refusal_time(str(info.value)) <= 10.0  # at full speed, after the ramp


def test_a_circle_too_tight_for_max_tilt_is_refused_with_its_tilt(
    params: VehicleParams, position_gains: PositionGains
) -> None:
    speed, radius = 2.9, 1.0
    ref = circle(center=(0, 0), radius=radius, altitude=1.5, speed=speed, clockwise=True, ramp=2.0, duration=10.0)
    tilt = math.degrees(math.atan2(speed**2 / radius, G))  # centripetal v^2 / r against g: 40.6 deg
    assert f"{tilt:.1f}" == "40.6"
    with pytest.raises(
        ConfigError, match=r"^tight: the reference needs up to 40\.6 deg of tilt, above the position loop's "
    ) as info:
        check_feasible(ref, duration=10.0, vehicle=params, gains=position_gains, where="tight")
    assert "max_tilt 25 deg" in str(info.value)
    assert 2.0 <= refusal_time(str(info.value)) <= 10.0
    # 2 m/s on the same circle is 4 m/s^2: 22.2 deg, within the limit.
    ok = circle(center=(0, 0), radius=radius, altitude=1.5, speed=2.0, clockwise=True, ramp=2.0, duration=10.0)
    check_feasible(ok, duration=10.0, vehicle=params, gains=position_gains, where="ok")


def test_the_peak_of_a_fast_minimum_snap_is_named_with_its_time(
    params: VehicleParams, position_gains: PositionGains
) -> None:
    # One piece of 4 m in 1 s is the smoothstep: its speed peaks at the middle, 4 m/s x 35/16 = 8.75 m/s.
    path = minimum_snap([(0.0, 0.0, 1.0), (4.0, 0.0, 1.0)], [1.0])
    with pytest.raises(ConfigError, match=r"^m: the reference moves at up to 8\.75 m/s, .* \(at t = 0\.50 s\)$"):
        check_feasible(MinimumSnap(path, 0.0, 2.0), duration=2.0, vehicle=params, gains=position_gains, where="m")


def test_a_minimum_snap_that_dips_below_the_ground_is_refused(
    params: VehicleParams, position_gains: PositionGains
) -> None:
    # Down to z = 0 and on up to 2 m: the path overshoots the middle waypoint below the ground.
    path = minimum_snap([(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (3.0, 0.0, 2.0)], [math.sqrt(2.0), math.sqrt(8.0)])
    n = math.ceil(path.duration / CHECK_PERIOD)
    samples = [
        (min(i * CHECK_PERIOD, path.duration), path.derivatives(min(i * CHECK_PERIOD, path.duration), 0)[0][2])
        for i in range(n + 1)
    ]
    t_low, z_low = min(samples, key=lambda s: s[1])
    assert z_low < -0.2 and path.times[1] < t_low < path.times[2]  # after the waypoint at z = 0, not at it
    with pytest.raises(
        ConfigError,
        match=rf"^dip: the reference goes {-z_low:.3f} m below the ground \(z = 0\) \(at t = {t_low:.2f} s\)$",
    ):
        check_feasible(
            MinimumSnap(path, 0.0, path.duration),
            duration=path.duration,
            vehicle=params,
            gains=position_gains,
            where="dip",
        )


def test_a_path_down_faster_than_gravity_is_refused(params: VehicleParams, position_gains: PositionGains) -> None:
    path = minimum_snap([(0.0, 0.0, 3.0), (0.0, 0.0, 0.5)], [0.5])
    # The smoothstep's acceleration, L / T^2 s''(u): its largest downward value, where s'' peaks (u = 0.276).
    u = [i / 100000 for i in range(100001)]
    s2 = max(420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5 for x in u)
    assert s2 == pytest.approx(7.513, abs=1e-3)
    with pytest.raises(
        ConfigError, match=r"^down: the reference falls faster than gravity, by (\d+\.\d\d) m/s\^2"
    ) as info:
        check_feasible(MinimumSnap(path, 0.0, 1.0), duration=1.0, vehicle=params, gains=position_gains, where="down")
    by = float(re.search(r"by (\d+\.\d\d)", str(info.value)).group(1))  # type: ignore[union-attr]
    assert by == pytest.approx(2.5 / 0.25 * s2 - G, abs=0.1)  # sampled every 10 ms, near the peak
    assert refusal_time(str(info.value)) == pytest.approx(0.276 * 0.5, abs=0.011)


@dataclass(frozen=True)
class Constant:
    """A reference that accelerates the same way at every time (to reach a limit no smooth path reaches first)."""

    acceleration: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    duration: float = 1.0

    def at(self, t: float) -> ReferencePoint:
        return ReferencePoint(self.position, (0.0, 0.0, 0.0), self.acceleration, 0.0)

    def held_over(self, t: float) -> tuple[float, float]:
        return (t, t)


def test_more_thrust_than_the_rotors_margin_is_refused(params: VehicleParams, position_gains: PositionGains) -> None:
    available = len(params.rotors) * params.max_thrust / params.mass  # 4 x 3.5 N / 0.48 kg = 29.2 m/s^2
    limit = THRUST_MARGIN * available
    assert limit == pytest.approx(23.33, abs=0.01)
    with pytest.raises(
        ConfigError,
        match=r"^up: the reference needs up to 24\.8 m/s\^2 of thrust, above 80% of what the rotors give "
        r"\(23\.3 m/s\^2\) \(at t = 0\.00 s\)$",
    ):
        check_feasible(Constant((0.0, 0.0, 15.0)), duration=1.0, vehicle=params, gains=position_gains, where="up")
    check_feasible(
        Constant((0.0, 0.0, limit - G - 0.01)), duration=1.0, vehicle=params, gains=position_gains, where="up"
    )


def test_a_non_finite_reference_is_refused_with_its_time(params: VehicleParams, position_gains: PositionGains) -> None:
    with pytest.raises(ConfigError, match=r"^nan: the reference is not a finite number at t = 0\.00 s$"):
        check_feasible(Constant((math.nan, 0.0, 0.0)), duration=1.0, vehicle=params, gains=position_gains, where="nan")


def test_the_first_limit_broken_is_named_in_the_order_ground_fall_speed_tilt_thrust(
    params: VehicleParams, position_gains: PositionGains
) -> None:
    both = Constant((20.0, 0.0, 0.0), position=(0.0, 0.0, -1.0))  # below the ground and 64 deg of tilt
    with pytest.raises(ConfigError, match=r"goes 1\.000 m below the ground"):
        check_feasible(both, duration=1.0, vehicle=params, gains=position_gains, where="both")
    with pytest.raises(ConfigError, match=r"needs up to 63\.9 deg of tilt"):
        check_feasible(Constant((20.0, 0.0, 0.0)), duration=1.0, vehicle=params, gains=position_gains, where="tilt")


# -- load_mission -------------------------------------------------------------------------------


def test_a_waypoint_file_alone_starts_hovering_at_its_first_waypoint(tmp_path: Path, params: VehicleParams) -> None:
    path = tmp_path / "route.txt"
    path.write_text("3.0 1 2 1.5 0\n4.5 -1 2 2.0 90\n2.5 -1 -1 1.0 180\n")
    m = load_mission(scenario=None, waypoints=path)
    assert (m.name, m.source, m.initial_position, m.rotor_speed) == ("route", str(path), (1.0, 2.0, 1.5), "hover")
    assert m.initial_rotor_speed(params) == params.hover_speed
    assert m.duration == 10.0  # the sum of the waits
    assert isinstance(m.reference, WaypointSteps) and m.is_mission
    assert m.tracking == Tracking()
    assert (m.altitude, m.roll, m.pitch, m.yaw) == ((), (), (), ())


def test_a_waypoint_file_smoothed_lasts_first_wait_path_and_last_wait(tmp_path: Path) -> None:
    path = tmp_path / "route.txt"
    path.write_text("3.0 0 0 1.5 0\n4.5 2 0 1.5 90\n2.5 2 2 1.5 180\n")
    m = load_mission(scenario=None, waypoints=path, smooth_speed=0.5)
    assert isinstance(m.reference, SmoothedWaypoints)
    assert m.duration == pytest.approx(3.0 + 4.0 / 0.5 + 2.5)
    assert m.initial_position == (0.0, 0.0, 1.5)


def test_a_scenario_with_waypoints_keeps_its_initial_state_and_takes_their_reference(tmp_path: Path) -> None:
    path = tmp_path / "route.txt"
    path.write_text("3.0 1 2 1.5 0\n4.5 -1 2 2.0 90\n")
    m = load_mission(scenario=scenario_path("hover"), waypoints=path)
    assert m.initial_position == (0.0, 0.0, 1.0) and m.duration == 7.5 and m.name == "route"
    assert isinstance(m.reference, WaypointSteps) and m.is_mission
    assert (m.altitude, m.roll, m.pitch, m.yaw) == ((), (), (), ())


def test_a_mission_scenario_is_read_as_it_is() -> None:
    m = load_mission(scenario=scenario_path("circle"))
    assert m.name == "circle" and m.duration == 20.0 and m.initial_position == (1.0, 0.0, 1.5)


def test_what_is_not_a_mission_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^a mission needs a scenario with a trajectory, or a waypoint file$"):
        load_mission(scenario=None)
    paper = scenario_path("paper")
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(paper))}: has setpoints, not a trajectory"):
        load_mission(scenario=paper)


@pytest.mark.parametrize(
    ("text", "speed", "match"),
    [
        ("3 0 0 1 0\n", 1.0, r"smoothing needs at least two waypoints"),
        ("3 0 0 1 0\n2 0 0 1 90\n", 1.0, r"two consecutive waypoints are the same point \(0\.0, 0\.0, 1\.0\)"),
        ("3 0 0 1 0\n2 1 0 1 90\n", 0.0, r"average speed must be a finite number > 0 m/s, got 0\.0"),
    ],
)
def test_a_waypoint_file_that_cannot_be_smoothed_is_named(tmp_path: Path, text: str, speed: float, match: str) -> None:
    path = tmp_path / "wp.txt"
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}: {match}"):
        waypoint_reference(path, smooth_speed=speed)
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}: {match}"):
        load_mission(scenario=None, waypoints=path, smooth_speed=speed)


def test_a_bad_waypoint_file_is_named_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "wp.txt"
    path.write_text("3 0 0 1 0\n3 0 0 1\n")
    with pytest.raises(ConfigError, match=rf"^{re.escape(str(path))}:2: expected 5 numbers"):
        load_mission(scenario=None, waypoints=path)


def test_a_written_mission_scenario_loads_as_a_mission(tmp_path: Path) -> None:
    data = yaml.safe_load(scenario_path("circle").read_text())
    data["trajectory"]["radius"] = {"value": 2.0, "unit": "m"}
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(data))
    m = load_mission(scenario=path)
    assert m.reference is not None
    assert math.dist(m.reference.at(12.0).position[:2], (0.0, 0.0)) == pytest.approx(2.0)
