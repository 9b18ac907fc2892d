"""A mission: the scenario a position reference is flown in, and whether the vehicle can fly it.

``load_mission`` gives the Scenario for a scenario file with a trajectory, or for a RotorS
waypoint file (``fly --waypoints``): then the flight starts hovering at the first waypoint
unless a scenario gives the initial state, and lasts as long as the waypoints do.
``check_feasible`` refuses, before anything starts, a reference the vehicle cannot follow:
below the ground, faster than the position loop's speed limit, or needing more tilt or
thrust than the position gains and the rotors allow.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.vehicle import VehicleParams

from .errors import ControllerError
from .position_gains import PositionGains
from .reference import Reference, samples
from .scenario import Scenario, load_scenario
from .trajectories import WaypointSteps, smoothed
from .trajectory_spec import Tracking
from .waypoints import load_waypoints

# How finely check_feasible looks at a reference (s): a 2 ms step would cost a second for a long flight.
CHECK_PERIOD = 0.01
# The share of the rotors' total thrust a reference may ask for, leaving the rest to the attitude loops.
THRUST_MARGIN = 0.8


def waypoint_reference(path: str | Path, *, smooth_speed: float | None = None) -> Reference:
    """A RotorS waypoint file as steps, or smoothed (minimum snap) at an average speed (m/s)."""
    waypoints = load_waypoints(path)
    if smooth_speed is None:
        return WaypointSteps(waypoints)
    try:
        return smoothed(waypoints, smooth_speed)
    except ControllerError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def load_mission(
    *, scenario: str | Path | None, waypoints: str | Path | None = None, smooth_speed: float | None = None
) -> Scenario:
    """The mission flown: a scenario file (with a trajectory, unless waypoints replace it) or a waypoint file."""
    if waypoints is None:
        if scenario is None:
            raise ConfigError("a mission needs a scenario with a trajectory, or a waypoint file")
        mission = load_scenario(scenario)
        if not mission.is_mission:
            raise ConfigError(f"{scenario}: has setpoints, not a trajectory (a position reference)")
        return mission
    reference = waypoint_reference(waypoints, smooth_speed=smooth_speed)
    name = Path(waypoints).stem
    if scenario is None:
        first = reference.at(0.0).position
        return Scenario(
            name=name,
            initial_position=first,
            rotor_speed="hover",
            duration=reference.duration,
            reference=reference,
            tracking=Tracking(),
            source=str(waypoints),
        )
    base = load_scenario(scenario)
    return replace(
        base,
        name=name,
        duration=reference.duration,
        reference=reference,
        tracking=Tracking(),
        altitude=(),
        roll=(),
        pitch=(),
        yaw=(),
        source=str(waypoints),  # what a refusal names: the reference's file, not the initial state's
    )


def check_feasible(
    reference: Reference, *, duration: float, vehicle: VehicleParams, gains: PositionGains, where: str
) -> None:
    """ConfigError naming ``where`` when the reference asks the impossible: the first limit broken,
    with the worst it asks of that limit and when."""
    g = vehicle.gravity
    max_accel = THRUST_MARGIN * len(vehicle.rotors) * vehicle.max_thrust / vehicle.mass
    worst: dict[str, tuple[float, float]] = {}  # limit -> (worst value, its time)

    def note(limit: str, value: float, t: float) -> None:
        if limit not in worst or value > worst[limit][0]:
            worst[limit] = (value, t)

    for t, point in samples(reference, period=CHECK_PERIOD, until=duration):
        x, y, z = point.position
        vx, vy, _ = point.velocity
        ax, ay, az = point.acceleration
        if not all(map(math.isfinite, (x, y, z, vx, vy, ax, ay, az, point.yaw))):
            raise ConfigError(f"{where}: the reference is not a finite number at t = {t:.2f} s")
        note("depth", -z, t)
        note("speed", math.hypot(vx, vy), t)
        vertical = g + az
        note("fall", -vertical, t)
        note("tilt", math.degrees(math.atan2(math.hypot(ax, ay), max(vertical, 1e-9))), t)
        note("thrust", math.hypot(ax, ay, vertical), t)
    checks = (
        ("depth", 0.0, "goes {v:.3f} m below the ground (z = 0)"),
        ("fall", 0.0, "falls faster than gravity, by {v:.2f} m/s^2"),
        ("speed", gains.max_speed, "moves at up to {v:.2f} m/s, above the position loop's max_speed {lim:g} m/s"),
        (
            "tilt",
            math.degrees(gains.max_tilt),
            "needs up to {v:.1f} deg of tilt, above the position loop's max_tilt {lim:g} deg",
        ),
        (
            "thrust",
            max_accel,
            "needs up to {v:.1f} m/s^2 of thrust, above " + f"{THRUST_MARGIN:.0%}" + " of what the rotors give "
            "({lim:.1f} m/s^2)",
        ),
    )
    for limit, bound, text in checks:
        value, t = worst[limit]
        if value > bound:
            raise ConfigError(f"{where}: the reference {text.format(v=value, lim=bound)} (at t = {t:.2f} s)")
