"""The fly options: their parser, and the FlightPlan they describe (quadsim fly, and each campaign flight).

add_arguments defines them; plan_from_args checks them (the scenario, a vehicle or gains
file) before anything starts and turns them into the node parameters of the graph;
run_plan flies a plan into its directory as ``quadsim fly`` does.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from datetime import datetime
from pathlib import Path

from quad_controller.gains import load_gains
from quad_controller.scenario import Scenario, load_scenario
from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.frame_steps import publication_delay
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.runtime import localhost_default
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.errors import SimConfigError
from quad_sim.node.sim_settings import MAX_READER_WINDOW, TimeoutPolicy
from quad_sim.node.sim_vehicle import vehicle_namespaces
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera import DEFAULT_RENDERER, Renderer
from quad_sim.sensors.camera_config import check_camera_rate
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.world.cameras import MAX_WORKERS, check_workers
from quad_sim.world.formation import Formation, formation_positions
from quad_tools.bridge import DEFAULT_PORT as FOXGLOVE_PORT
from quad_tools.bridge import WHAT as FOXGLOVE_WHAT
from quad_tools.errors import CliError
from quad_tools.netports import check_distinct, check_free, port_number
from quad_tools.view.plan import GRPC_PORT, WEB_PORT, ViewPlan

from . import missions
from .flight import SENSOR_RATE, FlightPlan, Layout, fly
from .graph import NodeSpec
from .interrupt import CtrlC
from .missions import Mission


def _positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (NaN and inf would slip through float)."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _steps(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of steps, got {excerpt(text)}") from None
    if not 0 <= value <= MAX_READER_WINDOW:
        raise argparse.ArgumentTypeError(f"expected 0 to {MAX_READER_WINDOW} steps, got {value}")
    return value


def _non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = _number(text)
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def _camera_workers(text: str) -> int:
    """argparse type: camera_workers, checked as sim_node checks it."""
    try:
        return check_workers(int(text))
    except (ValueError, SimConfigError):
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_WORKERS}], got {text}") from None


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def _vehicle_count(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default=None,
        help="name in config/scenarios/ or a path (default: paper; with --waypoints, the initial state only)",
    )
    parser.add_argument("--duration", type=_positive_float, default=None, help="sim seconds (default: the scenario's)")
    parser.add_argument("--out", type=Path, default=None, help="run directory (default: runs/<scenario>-<time>)")
    parser.add_argument("--gui", action="store_true", help="open the PyBullet window (needs a display)")
    parser.add_argument(
        "--realtime",
        type=_positive_float,
        nargs="?",
        const=1.0,
        default=None,
        metavar="FACTOR",
        help="free-run at FACTOR x real time instead of lockstep (default factor 1)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    parser.add_argument(
        "--aero",
        default="none",
        metavar="NAME|PATH",
        help="aerodynamics in config/aero/: none (default) or outdoor (rotor and body drag, ground effect, wind)",
    )
    parser.add_argument(
        "--world",
        default="empty",
        metavar="NAME|PATH",
        help="static world in config/worlds/: empty (default: the bare ground), checkerboard (textured, objects) "
        "or fiducials (checkerboard with AprilTags on a landing pad and boxes)",
    )
    parser.add_argument(
        "--sensors",
        default="ideal",
        metavar="NAME|PATH",
        help="sensor suite in config/sensors/: ideal (default), adis16448 (IMU noise, GPS, barometer) "
        "camera (ideal plus a 30 Hz colour and depth camera, forward and 20 deg down) or camera_down (the same, "
        "looking straight down)",
    )
    parser.add_argument(
        "--camera-renderer",
        choices=[r.value for r in Renderer],
        default=DEFAULT_RENDERER.value,
        help="renderer of the suite's camera: raycast (default: numpy, on any backend, TinyRenderer's pixels but "
        "for a few on edges, several times faster), tiny (PyBullet's CPU TinyRenderer, the reference the ray "
        "caster is tested against) or egl (OpenGL through libEGL, where it loads)",
    )
    parser.add_argument(
        "--camera-workers",
        type=_camera_workers,
        default=0,
        metavar="N",
        help="processes that render the camera while the physics steps (default 0: in the simulator, each frame "
        "on its own step; N: each frame is published a fixed number of steps after the step it shows, 16 at "
        "30 Hz with 1; worth it with free cores)",
    )
    parser.add_argument(
        "--gyro-noise", type=_non_negative_float, default=0.0, metavar="STD", help="white gyro noise, rad/s (0)"
    )
    parser.add_argument(
        "--accel-noise", type=_non_negative_float, default=0.0, metavar="STD", help="white accel noise, m/s^2 (0)"
    )
    parser.add_argument(
        "--attitude-source",
        choices=("filter", "ground_truth"),
        default="filter",
        help="what the PID closes the attitude loop on (default: filter, as in the paper)",
    )
    parser.add_argument("--params-file", default="", help="vehicle file (default: the Hummingbird)")
    parser.add_argument(
        "--gains",
        default="",
        metavar="FILE",
        help="controller gains file of the form of config/controller/pid.yaml (default: that file, Table II)",
    )
    parser.add_argument("--lockstep-timeout", type=_positive_float, default=20.0, help="wall seconds (default 20)")
    parser.add_argument(
        "--startup-timeout",
        type=_positive_float,
        default=30.0,
        metavar="S",
        help="wall seconds for every node to appear before the first step (default 30); then fly ends with 5",
    )
    parser.add_argument(
        "--discovery-settle",
        type=_non_negative_float,
        default=3.0,
        metavar="S",
        help="lockstep: at most S wall seconds before the first step for readers already running in other "
        "processes to be discovered, so they get the run from step 0 (default 3; 0: start at once)",
    )
    parser.add_argument(
        "--reader-window",
        type=_steps,
        default=250,
        metavar="N",
        help="lockstep: wait for reliable readers in other processes to acknowledge every N steps "
        "(default 250, at most 500; 0: never)",
    )
    parser.add_argument(
        "--on-timeout",
        choices=[p.value for p in TimeoutPolicy],
        default=TimeoutPolicy.STOP.value,
        help="when a controller does not answer within the lockstep timeout: stop the run (default), "
        "hold its last command, or turn the motors to idle; the run then goes on free-running",
    )
    parser.add_argument("--no-record", action="store_true", help="do not record the run into DIR/bag/")
    parser.add_argument(
        "--compress", action="store_true", help="zstd-compress the bag's MCAP chunks (a camera bag: 3.3x smaller)"
    )
    parser.add_argument("--no-plot", action="store_true", help="do not write the paper's figures into DIR/")
    layout = parser.add_mutually_exclusive_group()
    layout.add_argument(
        "--composed",
        action="store_true",
        help="every node in this process on one executor, talking intra-process (the default)",
    )
    layout.add_argument(
        "--isolated",
        action="store_true",
        help="one process per node, talking over DDS (for swapping a node, or watching one with its own log)",
    )
    parser.add_argument(
        "--no-intra-process",
        action="store_true",
        help="composed, but every message still goes through DDS (to compare the two paths)",
    )
    parser.add_argument(
        "--vehicles",
        type=_vehicle_count,
        default=1,
        metavar="N",
        help="N vehicles in one world, vehicle i under the namespace quad<i> with its own filter, "
        "controller and setpoints (default 1: no namespace)",
    )
    parser.add_argument(
        "--formation",
        choices=[f.value for f in Formation],
        default=Formation.LINE.value,
        help="where the vehicles start: in a line along +x (default) or a grid; vehicle 0 at the scenario's start",
    )
    parser.add_argument(
        "--spacing", type=_positive_float, default=1.0, metavar="M", help="m between neighbours (default 1)"
    )
    parser.add_argument(
        "--stagger",
        type=_non_negative_float,
        default=0.0,
        metavar="DZ",
        help="vehicle i's altitude setpoints are raised by i * DZ m (default 0), so each flies its own scenario",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    _add_view_arguments(parser)
    missions.add_arguments(parser, _positive_float)


def _add_view_arguments(parser: argparse.ArgumentParser) -> None:
    view = parser.add_argument_group("live view (docs/live-view.md)")
    view.add_argument(
        "--view", action="store_true", help="draw the flight live in the browser (Rerun), and serve it until Ctrl-C"
    )
    view.add_argument("--web-port", type=port_number, default=WEB_PORT, help=f"the page's port (default {WEB_PORT})")
    view.add_argument(
        "--grpc-port", type=port_number, default=GRPC_PORT, help=f"the recording's gRPC port (default {GRPC_PORT})"
    )
    view.add_argument(
        "--view-linger",
        type=_non_negative_float,
        default=None,
        metavar="S",
        help="serve the view S wall seconds after the flight, then exit (default: until Ctrl-C)",
    )

    bridge = parser.add_argument_group("Foxglove bridge (docs/foxglove.md)")
    bridge.add_argument(
        "--foxglove",
        type=port_number,
        nargs="?",
        const=FOXGLOVE_PORT,
        default=None,
        metavar="PORT",
        help=f"serve every topic to Foxglove or Lichtblick on ws://127.0.0.1:PORT (default {FOXGLOVE_PORT})",
    )


def _view_plan(args: argparse.Namespace) -> ViewPlan | None:
    """--view's ports, checked free now: a taken port is one line before anything starts."""
    if not args.view:
        return None
    from quad_tools.view.server import check_ports

    check_ports(args.web_port, args.grpc_port)
    return ViewPlan(args.web_port, args.grpc_port, args.view_linger)


def _foxglove_port(args: argparse.Namespace) -> int | None:
    """--foxglove's port, checked free and apart from the view's now, before anything starts."""
    if args.foxglove is None:
        return None
    if args.view:
        from quad_tools.view.server import GRPC, WEB

        check_distinct([(FOXGLOVE_WHAT, args.foxglove), (WEB, args.web_port), (GRPC, args.grpc_port)])
    check_free(args.foxglove, FOXGLOVE_WHAT)
    port: int = args.foxglove
    return port


def graph_specs(
    scenario: Scenario, scenario_path: Path, args: argparse.Namespace, duration: float, mission: Mission | None = None
) -> list[NodeSpec]:
    vehicle = load_vehicle(args.params_file) if args.params_file else None
    lockstep = args.realtime is None
    common: dict[str, object] = {"use_sim_time": True}
    sim: dict[str, object] = {
        **common,
        "lockstep": lockstep,
        "lockstep_timeout": float(args.lockstep_timeout),
        "startup_timeout": float(args.startup_timeout),
        "discovery_settle": float(args.discovery_settle),
        "reader_window": int(args.reader_window),
        "on_timeout": str(args.on_timeout),
        "end_on": ",".join(scenario.end_on) or "none",
        "real_time_factor": float(args.realtime or 1.0),
        "initial_position": [float(v) for v in scenario.initial_position],
        "initial_rotor_speed": float(scenario.initial_rotor_speed(vehicle) if vehicle else _default_speed(scenario)),
        "duration": float(duration),
        "gui": bool(args.gui),
        "seed": int(args.seed),
        "sensors": str(args.sensors),
        "aero": str(args.aero),
        "world": str(args.world),
        "camera_renderer": str(args.camera_renderer),
        "camera_workers": int(args.camera_workers),
        "gyro_noise_std": float(args.gyro_noise),
        "accel_noise_std": float(args.accel_noise),
        "sensor_rate": SENSOR_RATE,
        # The chain's readers of odom, our monitor and (when recording) our recorder:
        # wait for all of them so the run is whole from step 0.
        "wait_for_subscribers": missions.odom_readers(mission, record=not args.no_record),
    }
    if mission is not None and mission.starts is not None:  # each vehicle from its own waypoint file
        sim["initial_positions"] = [float(v) for start in mission.starts for v in start]
    if args.vehicles > 1:
        sim.update(vehicles=int(args.vehicles), formation=str(args.formation), spacing=float(args.spacing))
    if args.params_file:
        sim["params_file"] = str(args.params_file)
    pid: dict[str, object] = {**common, "attitude_source": args.attitude_source, "wait_for_setpoint": lockstep}
    if args.params_file:
        pid["params_file"] = str(args.params_file)
    if args.gains:
        pid["gains_file"] = str(_gains_path(args.gains))
    specs = [NodeSpec("sim_node", "quad_sim.node.sim_node", sim, "SimNode")]
    # The sim node places vehicle i by the same formation rule, so its setpoints follow it.
    places = formation_positions(args.vehicles, Formation(args.formation), float(args.spacing))
    for i, (ns, (dx, dy, _)) in enumerate(zip(vehicle_namespaces(args.vehicles), places, strict=True)):
        if mission is not None:
            specs += missions.vehicle_nodes(
                mission,
                index=i,
                namespace=ns,
                offset=(dx, dy, i * float(args.stagger)),
                common=common,
                pid=pid,
                lockstep=lockstep,
                params_file=str(args.params_file),
                world=str(args.world),
                sensors=str(args.sensors),
                seed=int(args.seed),
                frame_delay_steps=_frame_delay(str(args.sensors), int(args.camera_workers)),
            )
            continue
        setpoint: dict[str, object] = {**common, "scenario": str(scenario_path)}
        if ns:
            setpoint["offset"] = [dx, dy, i * float(args.stagger)]
        specs += [
            NodeSpec("filter_node", "quad_controller.filter_node", dict(common), "FilterNode", ns),
            NodeSpec("pid_node", "quad_controller.pid_node", pid, "PidNode", ns),
            NodeSpec("setpoint_node", "quad_controller.setpoint_node", setpoint, "SetpointNode", ns),
        ]
    return specs


def _gains_path(name: str) -> Path:
    """The gains file the pid_node will read, loaded here once so a bad one fails before anything starts."""
    try:
        path = resolve("controller", name)
        load_gains(path)
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    return path.resolve()


def _default_speed(scenario: Scenario) -> float:
    from quad_msgs_bridge.paths import default_vehicle

    return scenario.initial_rotor_speed(load_vehicle(default_vehicle()))


def _frame_delay(sensors: str, workers: int) -> int:
    """Steps after its own that the simulator publishes a frame on, for this suite's camera (0: none)."""
    camera = load_sensors(resolve("sensors", sensors)).camera
    return publication_delay(camera.rate, round(1e9 / SENSOR_RATE), workers) if camera.enabled else 0


def _check_sensors(name: str) -> None:
    """The sensor suite, read once up front (the sim node reads it again) with its camera's rate."""
    sensors = load_sensors(resolve("sensors", name))
    if sensors.camera.enabled:
        try:
            check_camera_rate(sensors.camera.rate, SENSOR_RATE)
        except SimConfigError as exc:
            raise ConfigError(f"{sensors.source}: {exc}") from None


def plan_from_args(args: argparse.Namespace) -> FlightPlan:
    """The flight the options describe; CliError (before any process or directory) for a bad one."""
    try:
        mission = missions.mission_from_args(args)
        scenario_path = resolve("scenarios", args.scenario or "paper")
        scenario = mission.scenario if mission is not None else load_scenario(scenario_path)
        # The world file is read here once too: a typo in it is one line now, not a node that dies at start-up.
        load_scenery(resolve("worlds", args.world))
        _check_sensors(args.sensors)
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    # Both are > 0 already: --duration by its argparse type, the scenario's by its loader.
    duration = args.duration if args.duration is not None else scenario.duration
    out = args.out or Path("runs") / f"{scenario.name}-{datetime.now():%Y%m%d-%H%M%S}"
    plan = FlightPlan(
        scenario=scenario.name,
        duration=duration,
        out=out,
        specs=graph_specs(scenario, scenario_path, args, duration, mission),  # loads a --params-file: fail before mkdir
        vehicles=args.vehicles,
        layout=Layout.ISOLATED if args.isolated else Layout.COMPOSED,
        intra_process=not args.no_intra_process,
        record=not args.no_record,
        compress=args.compress,
        plot=not args.no_plot,
        quiet=args.quiet,
        realtime=args.realtime,
        startup_timeout=args.startup_timeout,
        on_timeout=args.on_timeout,
        tracking=scenario.tracking,
        view=_view_plan(args),
        foxglove=_foxglove_port(args),
    )
    _check_starts(plan.specs[0].parameters)
    return plan


def _check_starts(sim: Mapping[str, object]) -> None:
    """No vehicle starts inside a scenery object: the simulator's own check on the simulator's own
    reading of its parameters, done here so that it is one line before anything starts."""
    from quad_msgs_bridge.paths import default_vehicle
    from quad_sim.errors import SimError
    from quad_sim.node.sim_settings import PARAMETERS, world_spec
    from quad_sim.world.factory import check_clear

    values = {name: param.default for name, param in PARAMETERS.items()} | dict(sim)
    try:
        vehicle = load_vehicle(str(values["params_file"] or default_vehicle()))
        check_clear(world_spec(values, vehicle, resolve=resolve))
    except (SimError, ConfigError) as exc:
        raise CliError(str(exc)) from None


def run_plan(plan: FlightPlan) -> int:
    """Fly ``plan`` into plan.out (never over an earlier bag) with Ctrl-C handled; fly's exit code."""
    out = plan.out
    if plan.record and (out / "bag").exists():
        raise CliError(f"{out / 'bag'} exists already: a run never overwrites a bag; choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    localhost_default()
    with CtrlC() as ctrl_c:
        return fly(plan, ctrl_c)
