"""The fly options of a mission: a scenario with a trajectory, or ``--waypoints``; its nodes per vehicle.

A mission replaces each vehicle's setpoint_node with trajectory_node (the reference on
command/trajectory) and position_node (the outer loop, its setpoint into pid_node). The
reference of every vehicle is checked here, against the vehicle and the position gains,
before anything starts, as trajectory_node checks it again when it runs alone.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from quad_controller.mission import check_feasible, load_mission
from quad_controller.position_gains import load_position_gains
from quad_controller.scenario import Scenario, load_scenario
from quad_controller.trajectory_spec import waypoint_file_path
from quad_msgs_bridge import contract
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.sensor_config import load_sensors
from quad_tools.errors import CliError

from .graph import NodeSpec

Vec3 = tuple[float, float, float]
COMPENSATIONS = ("none", "odom")
GROUND_TRUTH = "odom"
MOCAP_RATE = 30.0  # Hz, mocap_node's default


@dataclass(frozen=True)
class PositionSource:
    """An estimate the loop closes on instead of ground truth (``--position-source``)."""

    topic: str  # relative to the vehicle's namespace
    rate: float  # Hz: the estimate's schedule (its camera's, or mocap's); 0 = not waited for
    estimator: tuple[str, str, str] | None  # (node, module, class) of a bundled estimator fly starts, or None
    estimate_type: str = "pose_with_covariance"  # fusion_node's estimate_type


# Bundled estimators: the names --position-source takes for them, and their topics.
ESTIMATORS = {
    "mocap": ("mocap/pose", ("mocap_node", "quad_estimators.mocap_node", "MocapNode")),
    "fiducial": ("fiducial/pose", ("fiducial_node", "quad_estimators.fiducial_node", "FiducialNode")),
    "vo": ("vo/odom", ("rgbd_odometry_node", "quad_estimators.rgbd_odometry_node", "RgbdOdometryNode")),
}


@dataclass(frozen=True)
class Mission:
    """What each vehicle's reference is and where each vehicle starts."""

    scenario: Scenario  # vehicle 0's mission (name, initial state, duration, tracking)
    scenario_path: Path | None  # the scenario file whose trajectory is flown, if no waypoint file
    waypoint_files: tuple[Path, ...]  # none, one for all, or one per vehicle
    smooth_speed: float | None  # m/s: the waypoints as a minimum-snap path
    starts: tuple[Vec3, ...] | None  # per vehicle, when each flies its own file
    position_gains: Path
    compensation: str  # the filter's acceleration compensation
    position_source: PositionSource | None = None  # None: ground truth (odom)

    @property
    def per_vehicle_files(self) -> bool:
        return len(self.waypoint_files) > 1


def add_arguments(parser: argparse.ArgumentParser, number: Callable[[str], float]) -> None:
    """The mission options of quadsim fly; ``number`` is fly's argparse type of a speed."""
    parser.add_argument(
        "--waypoints",
        nargs="+",
        metavar="FILE",
        default=None,
        help="fly RotorS waypoint files (wait_time[s] x[m] y[m] z[m] yaw[deg] per line) with the position loop: "
        "one for every vehicle (offset by its formation place) or one per vehicle; a name in config/waypoints/ "
        "or a path",
    )
    parser.add_argument(
        "--smooth",
        type=number,
        default=None,
        metavar="SPEED",
        help="fly --waypoints as a minimum-snap path at this average speed (m/s) instead of one step per waypoint",
    )
    parser.add_argument(
        "--position-gains",
        default="",
        metavar="FILE",
        help="position gains file of the form of config/controller/position.yaml (default: that file)",
    )
    parser.add_argument(
        "--position-source",
        default=GROUND_TRUTH,
        metavar="SOURCE",
        help="what the position and altitude loops close on: odom (ground truth, the default), mocap (motion "
        "capture, noisy truth at 30 Hz), fiducial (AprilTags in the camera: --sensors camera --world fiducials), "
        "vo (RGB-D visual odometry: --sensors camera, a textured world), "
        "or the topic of your own estimator (PoseWithCovarianceStamped on the camera's frames); through fusion_node "
        "with the IMU, and in lockstep each frame's estimate is waited for",
    )
    parser.add_argument(
        "--filter-compensation",
        choices=COMPENSATIONS,
        default=None,
        help="the filter's acceleration compensation: odom (the default of a mission: odom's acceleration "
        "is taken out of the accelerometer) or none (the paper's filter, the default without a trajectory)",
    )


def mission_from_args(args: argparse.Namespace) -> Mission | None:
    """The mission the options describe, checked; None for a flight on setpoints. ConfigError for a bad one."""
    if args.smooth is not None and not args.waypoints:
        raise CliError("--smooth is for --waypoints: it smooths a waypoint file into a minimum-snap path")
    scenario_path = resolve("scenarios", args.scenario) if args.scenario else None
    files = tuple(waypoint_file_path(name, None) for name in args.waypoints or ())
    if len(files) > 1 and len(files) != args.vehicles:
        raise CliError(f"--waypoints: {len(files)} files for {args.vehicles} vehicles (give one, or one per vehicle)")
    if files:
        missions = [load_mission(scenario=scenario_path, waypoints=f, smooth_speed=args.smooth) for f in files]
    else:
        first = load_scenario(scenario_path or resolve("scenarios", "paper"))
        if not first.is_mission:
            if args.position_gains:
                raise CliError(f"--position-gains: {first.name!r} flies setpoints, not a trajectory")
            if str(args.position_source).strip("/") != GROUND_TRUTH:
                raise CliError(
                    f"--position-source: {first.name!r} flies setpoints, so no position loop closes on it "
                    "(fly a trajectory scenario such as hold, or --waypoints)"
                )
            return None
        missions = [first]
    vehicle = load_vehicle(args.params_file or default_vehicle())
    gains_path = resolve("controller", args.position_gains or "position")
    gains = load_position_gains(gains_path)
    for m in missions:
        assert m.reference is not None
        duration = args.duration if args.duration is not None else m.duration
        check_feasible(m.reference, duration=duration, vehicle=vehicle, gains=gains, where=m.source)
    return Mission(
        scenario=missions[0],
        scenario_path=None if files else scenario_path,
        waypoint_files=files,
        smooth_speed=args.smooth,
        starts=tuple(m.initial_position for m in missions) if len(missions) > 1 else None,
        position_gains=gains_path.resolve(),
        compensation=_compensation(args),
        position_source=position_source(args),
    )


def _compensation(args: argparse.Namespace) -> str:
    if args.position_source == GROUND_TRUTH:
        return str(args.filter_compensation or "odom")
    if args.filter_compensation == "odom":
        raise CliError(
            "--filter-compensation odom takes the acceleration from odom, the ground truth, which "
            "--position-source replaces: use none"
        )
    return "none"


def position_source(args: argparse.Namespace) -> PositionSource | None:
    """The estimate of --position-source, checked against the sensors and the world; None for odom."""
    name = str(args.position_source).strip("/")
    if name == GROUND_TRUTH:
        return None
    camera = load_sensors(resolve("sensors", args.sensors)).camera
    bundled = next((k for k, (topic, _) in ESTIMATORS.items() if name in (k, topic)), None)
    if bundled == "mocap":
        return PositionSource(ESTIMATORS["mocap"][0], MOCAP_RATE, ESTIMATORS["mocap"][1])
    if not camera.enabled:
        raise CliError(
            f"--position-source {name}: a vision estimate needs a camera, and the sensor suite {args.sensors!r} "
            "has none (use --sensors camera)"
        )
    if bundled == "fiducial":
        if not load_scenery(resolve("worlds", args.world)).tags:
            raise CliError(
                f"--position-source fiducial: the world {args.world!r} has no AprilTags (use --world fiducials)"
            )
        return PositionSource(ESTIMATORS["fiducial"][0], camera.rate, ESTIMATORS["fiducial"][1])
    if bundled == "vo":
        return PositionSource(ESTIMATORS["vo"][0], camera.rate, ESTIMATORS["vo"][1], "odometry")
    return PositionSource(name, camera.rate, None)


def vehicle_nodes(
    mission: Mission,
    *,
    index: int,
    namespace: str,
    offset: Vec3,
    common: dict[str, object],
    pid: dict[str, object],
    lockstep: bool,
    params_file: str,
    world: str = "empty",
    sensors: str = "ideal",
    seed: int = 0,
    frame_delay_steps: int = 0,
) -> list[NodeSpec]:
    """The nodes of vehicle ``index``: filter, pid, position loop and reference (and, closed on an
    estimate, fusion_node and the estimator)."""
    reference: dict[str, object] = {**common, "position_gains_file": str(mission.position_gains)}
    if mission.waypoint_files:
        reference["waypoints"] = str(mission.waypoint_files[index if mission.per_vehicle_files else 0])
        if mission.smooth_speed is not None:
            reference["smooth_speed"] = float(mission.smooth_speed)
    else:
        reference["scenario"] = str(mission.scenario_path)
    if namespace and not mission.per_vehicle_files:
        reference["offset"] = list(offset)
    position: dict[str, object] = {
        **common,
        "position_gains_file": str(mission.position_gains),
        "wait_for_reference": lockstep,
    }
    if params_file:
        reference["params_file"] = position["params_file"] = params_file
    filt = {**common, "acceleration_compensation": mission.compensation}
    source = mission.position_source
    if source is None:
        return [
            NodeSpec("filter_node", "quad_controller.filter_node", filt, "FilterNode", namespace),
            NodeSpec("pid_node", "quad_controller.pid_node", pid, "PidNode", namespace),
            NodeSpec("position_node", "quad_controller.position_node", position, "PositionNode", namespace),
            NodeSpec("trajectory_node", "quad_controller.trajectory_node", reference, "TrajectoryNode", namespace),
        ]
    # Closed on an estimate: fusion_node turns it and the IMU into estimate/odom at every step,
    # and the position loop and pid_node's altitude loop read that instead of the ground truth.
    fused = contract.ESTIMATE_ODOM.name
    position |= {"state_topic": fused, "state_type": "odometry"}
    start = mission.starts[index] if mission.starts is not None else mission.scenario.initial_position
    if mission.starts is None:  # the simulator places vehicle i at its formation offset, on the same height
        start = (start[0] + offset[0], start[1] + offset[1], start[2])
    fusion: dict[str, object] = {
        **common,
        "estimate_topic": source.topic,
        "estimate_type": source.estimate_type,
        "camera_rate": source.rate,
        # The simulator publishes frame k this many steps after its own (its render workers):
        # the estimate of frame k cannot come before that step.
        "frame_delay_steps": int(frame_delay_steps),
        "wait_for_estimate": lockstep,
        "initial_position": [float(v) for v in start],
    }
    if params_file:
        fusion["params_file"] = params_file
    specs = [
        NodeSpec("filter_node", "quad_controller.filter_node", filt, "FilterNode", namespace),
        NodeSpec("fusion_node", "quad_controller.fusion_node", fusion, "FusionNode", namespace),
        NodeSpec("pid_node", "quad_controller.pid_node", pid, "PidNode", namespace, ((contract.ODOM.name, fused),)),
        NodeSpec("position_node", "quad_controller.position_node", position, "PositionNode", namespace),
        NodeSpec("trajectory_node", "quad_controller.trajectory_node", reference, "TrajectoryNode", namespace),
    ]
    if source.estimator is not None:
        name, module, cls = source.estimator
        settings: dict[str, dict[str, object]] = {
            "mocap_node": {"rate": source.rate, "seed": seed + index},
            "fiducial_node": {"world": world, "sensors": sensors},
            "rgbd_odometry_node": {"sensors": sensors, "initial_position": [float(v) for v in start], "seed": seed},
        }
        specs.append(NodeSpec(name, module, {**common, **settings[name]}, cls, namespace))
    return specs


def odom_readers(mission: Mission | None, *, record: bool) -> int:
    """How many readers of each vehicle's odom the simulator waits for before step 0."""
    if mission is not None and mission.position_source is not None:
        # pid and position read estimate/odom; of the chain only motion capture reads the truth.
        chain = int(mission.position_source.topic == ESTIMATORS["mocap"][0])
    else:
        chain = 1 if mission is None else 2 + (mission.compensation == "odom")  # pid (+ position, + filter)
    return chain + 1 + record  # fly's monitor, and its recorder
