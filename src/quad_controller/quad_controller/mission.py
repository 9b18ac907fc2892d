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
    )


def check_feasible(
    reference: Reference, *, duration: float, vehicle: VehicleParams, gains: PositionGains, where: str
) -> None:
    """ConfigError naming ``where`` and the first time the reference asks the impossible."""
    g = vehicle.gravity
    tan_tilt = math.tan(gains.max_tilt)
    max_accel = THRUST_MARGIN * len(vehicle.rotors) * vehicle.max_thrust / vehicle.mass
    for t, point in samples(reference, period=CHECK_PERIOD, until=duration):
        x, y, z = point.position
        vx, vy, _ = point.velocity
        ax, ay, az = point.acceleration
        if not all(map(math.isfinite, (x, y, z, vx, vy, ax, ay, az, point.yaw))):
            raise ConfigError(f"{where}: the reference is not a finite number at t = {t:.2f} s")
        if z < 0.0:
            raise ConfigError(f"{where}: at t = {t:.2f} s the reference is below the ground (z = {z:.3f} m)")
        speed = math.hypot(vx, vy)
        if speed > gains.max_speed:
            raise ConfigError(
                f"{where}: at t = {t:.2f} s the reference moves at {speed:.2f} m/s, above the position loop's "
                f"max_speed {gains.max_speed:g} m/s"
            )
        vertical = g + az
        if vertical <= 0.0:
            raise ConfigError(
                f"{where}: at t = {t:.2f} s the reference falls faster than gravity (a_z = {az:.2f} m/s^2)"
            )
        horizontal = math.hypot(ax, ay)
        if horizontal > vertical * tan_tilt:
            tilt = math.degrees(math.atan2(horizontal, vertical))
            raise ConfigError(
                f"{where}: at t = {t:.2f} s the reference needs {tilt:.1f} deg of tilt "
                f"({horizontal:.2f} m/s^2 sideways), above the position loop's max_tilt "
                f"{math.degrees(gains.max_tilt):g} deg"
            )
        if math.hypot(horizontal, vertical) > max_accel:
            raise ConfigError(
                f"{where}: at t = {t:.2f} s the reference needs {math.hypot(horizontal, vertical):.1f} m/s^2 of "
                f"thrust, above {THRUST_MARGIN:.0%} of what the rotors give ({max_accel / THRUST_MARGIN:.1f} m/s^2)"
            )
