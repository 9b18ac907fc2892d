"""``quadsim bench``: measure the simulator and the graph on this machine; JSON and Markdown out.

Every target is a ratio of two figures measured in the same repeat (a flight against the
physics step measured alone just before it, a layout against the replica of its message
pattern), so it holds on a slow day and a fast one; the report gives each ratio's median,
min and max over the repeats with the day's absolute figures beside it. Nothing here fails
on a slow machine: a missed target is reported.

The camera section (quad_tools.bench.camera) has its own repeats: ms per frame per renderer and
resolution, and the checkerboard flight with the camera off and on beside the physics step.
``--camera-only`` runs it alone into benchmarks-camera.json and .md, so that a quick run never
overwrites the full report.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from quad_tools.bench.report import render_camera_markdown, render_markdown
from quad_tools.errors import CliError

# The paper's test in each layout (lockstep, ideal sensors).
MODES: dict[str, tuple[str, ...]] = {
    "composed (default), recorder on": (),
    "composed (default), recorder off": ("--no-record",),
    "composed over DDS, recorder on": ("--no-intra-process",),
    "isolated, recorder on": ("--isolated",),
    "isolated, recorder off": ("--isolated", "--no-record"),
    # A mission: the position loop (trajectory_node, position_node) on top, the filter compensating.
    "the circle (a mission), composed, recorder off": ("--scenario", "circle", "--no-record"),
}
DEFAULT_ON, DEFAULT_OFF = "composed (default), recorder on", "composed (default), recorder off"
# The default layout again with a viewer attached: each flight gets ports of its own (viewers()).
VIEW = "composed (default), recorder on, --view (live view)"
FOXGLOVE = "composed (default), recorder on, --foxglove (bridge)"
MISSION = "the circle (a mission), composed, recorder off"
ISOLATED_ON, ISOLATED_OFF = "isolated, recorder on", "isolated, recorder off"

# The replica of the message pattern with empty callbacks (quad_tools.bench.replica), per layout.
REPLICAS: dict[str, dict[str, bool]] = {
    "isolated, recorder on": {"isolated": True, "recorder": True},
    "isolated, recorder off": {"isolated": True, "recorder": False},
    "composed, intra-process, recorder on": {"isolated": False, "recorder": True},
    "composed, intra-process, recorder off": {"isolated": False, "recorder": False},
}

# Many vehicles in the default layout, recorder on, as a user flies them.
SWARM_SIZES = (1, 4, 16)

# The nodes whose callbacks are "the controller side" (filter, PID, setpoint or the position loop and
# its reference, their message handling).
CONTROLLER_NODES = ("filter_node", "pid_node", "setpoint_node", "position_node", "trajectory_node")

PEERS = (
    "gym-pybullet-drones: about 16x real time for one drone (240 Hz physics, 48 Hz control, no ROS)",
    "PX4 SITL in lockstep: 3-4x on notebooks, 6-10x on desktops (250 Hz)",
)


def swarm_mode(n: int) -> tuple[str, ...]:
    return ("--vehicles", str(n), "--formation", "grid")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=5, help="runs of each measurement (default 5)")
    parser.add_argument("--duration", type=float, default=6.0, help="sim seconds of each flight (default 6: the paper)")
    parser.add_argument("--physics-seconds", type=float, default=2.0, help="wall seconds per physics measurement")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="directory for benchmarks.json and .md")
    parser.add_argument(
        "--swarm-duration", type=float, default=2.0, help="sim seconds of each many-vehicle flight (default 2)"
    )
    parser.add_argument("--skip-graph", action="store_true", help="physics only (no ROS graph runs)")
    parser.add_argument(
        "--skip-campaign", action="store_true", help="no 27-flight campaign (sweep on Ray against a shell loop)"
    )
    parser.add_argument("--campaign-workers", type=int, default=2, metavar="N", help="the sweep's --workers (2)")
    parser.add_argument(
        "--skip-camera", action="store_true", help="no camera section (ms per frame, a flight with the camera on)"
    )
    parser.add_argument(
        "--camera-only",
        action="store_true",
        help="the camera section alone, into benchmarks-camera.json and .md (benchmarks.* are left as they are)",
    )
    parser.add_argument(
        "--camera-frames", type=int, default=20, metavar="N", help="frames timed per renderer and resolution (20)"
    )
    parser.add_argument(
        "--soak-flights",
        type=int,
        default=25,
        metavar="N",
        help="in-process flights of the soak: threads, fds and memory per flight (25, about a minute)",
    )


def main(args: argparse.Namespace) -> int:
    if args.repeats < 1 or args.campaign_workers < 1:
        raise CliError(f"--repeats and --campaign-workers must be >= 1, got {args.repeats}, {args.campaign_workers}")
    if not args.duration > 0 or not args.physics_seconds > 0 or not args.swarm_duration > 0:
        raise CliError("--duration, --swarm-duration and --physics-seconds must be > 0")
    if args.camera_frames < 1:
        raise CliError(f"--camera-frames must be >= 1, got {args.camera_frames}")
    if args.soak_flights < 1:
        raise CliError(f"--soak-flights must be >= 1, got {args.soak_flights}")
    if args.camera_only and args.skip_camera:
        raise CliError("--camera-only and --skip-camera exclude each other")
    from quad_tools.bench import measure as core

    if args.camera_only:
        return _camera_only(args, core)
    report: dict[str, Any] = {
        "machine": core.machine(),
        "repeats": args.repeats,
        "duration": args.duration,
        "swarm_duration": args.swarm_duration,
    }
    report["physics_steps_per_second"] = _physics_rates(args, core)
    splits = [core.period_split_us() for _ in range(args.repeats)]
    report["period_split_us"] = {k: asdict(core.Stat.of([x[k] for x in splits])) for k in splits[0]}
    runs: list[dict[str, Any]] = []
    for i in range(args.repeats):
        runs.append(_repeat(args, core, i))
    report["runs"] = runs
    report["physics_step_us"] = _stats(runs, "physics_step_us", core.Stat)
    report["graph"] = _stats(runs, "graph", core.Stat)
    report["replica_us"] = _stats(runs, "replica_us", core.Stat)
    report["swarm"] = _stats(runs, "swarm", core.Stat)
    report["split_us"] = _splits(runs, core.Stat)
    report["targets"] = [asdict(t) | {"met": t.met} for t in targets(runs, core)]
    report["camera"] = None if args.skip_camera else _camera(args)
    camera = camera_target(report["camera"], core)
    if camera is not None:
        report["targets"].append(camera)
    report["view"] = None if args.skip_graph else _view(args)
    report["readers"] = None if args.skip_graph else _readers(args)
    if not (args.skip_graph or args.skip_campaign):
        report["campaign"] = _campaign(args)
    report["soak"] = None if args.skip_graph else _soak(args)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmarks.json").write_text(core.to_json(report) + "\n")
    (args.out / "benchmarks.md").write_text(render_markdown(report, PEERS))
    print(f"wrote {args.out / 'benchmarks.md'} and {args.out / 'benchmarks.json'}", flush=True)
    return 0


def _camera_only(args: argparse.Namespace, core: Any) -> int:
    """The camera section alone, into files of its own: a quick run never overwrites the full report."""
    report: dict[str, Any] = {
        "machine": core.machine(),
        "repeats": args.repeats,
        "duration": args.duration,
        "camera": _camera(args),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = args.out / "benchmarks-camera.json", args.out / "benchmarks-camera.md"
    json_path.write_text(core.to_json(report) + "\n")
    md_path.write_text(render_camera_markdown(report))
    print(f"wrote {md_path} and {json_path}", flush=True)
    return 0


def _camera(args: argparse.Namespace) -> dict[str, Any]:
    """The camera section, its own repeats: each renderer and resolution, then (unless --skip-graph) the
    physics step alone and the checkerboard flight with the camera off and on."""
    from quad_tools.bench import camera as cam

    unavailable: dict[str, str] = {}
    renders: list[dict[str, Any]] = []
    flights: list[dict[str, Any]] = []
    parts: list[dict[str, float]] = []
    for i in range(args.repeats):
        _say(f"camera repeat {i + 1}/{args.repeats}")
        renders.append(cam.render_repeat(frames=args.camera_frames, unavailable=unavailable, say=_say))
        parts.append(cam.frame_parts_ms(frames=args.camera_frames))
        _say("  camera: a frame's parts: " + ", ".join(f"{k} {v:.2f} ms" for k, v in parts[-1].items()))
        if not args.skip_graph:
            flights.append(cam.flight_repeat(duration=args.duration, camera_first=i % 2 == 1, say=_say))
    return cam.summarise(
        renders,
        flights,
        frames=args.camera_frames,
        duration=args.duration if flights else None,
        unavailable=unavailable,
        part_runs=parts,
    )


def camera_target(camera: dict[str, Any] | None, core: Any) -> dict[str, Any] | None:
    """Issue 22's target from the camera section: the default camera's cost per control step, in physics
    steps of the same repeat; None when the flights were not flown."""
    flight = (camera or {}).get("flight")
    if not flight:
        return None
    ratio = flight["per_step_over_physics"]
    name = flight.get("target_flight", "camera on")
    # The cost within each repeat, as the ratio takes it; a report from before it was kept: the
    # difference of the two flights' medians, which the machine's drift between repeats blurs.
    within = ((flight.get("costs") or {}).get(name) or {}).get("us_per_step")
    cost = (
        within["median"]
        if within
        else flight[name]["us_per_step"]["median"] - flight["camera off"]["us_per_step"]["median"]
    )
    renderer = (flight.get("renderers") or {}).get(name, "tiny")
    workers = (flight.get("workers") or {}).get(name, 1)
    way = "in process" if workers == 0 else f"{workers} render worker{'s' if workers > 1 else ''}"
    target = core.Target(
        f"the camera ({flight['camera']['rate']:g} Hz {flight['camera']['width']}x{flight['camera']['height']}, "
        f"{renderer}, {way})",
        core.Stat(**ratio),
        flight["target"],
        "the camera's wall time per control step (flight with it minus without) / one physics step",
        f"{cost:.0f} us / {flight['physics_step_us']['median']:.0f} us",
        "the render itself (its CPU time a frame, the camera section) and publishing and recording two "
        "images a frame; a worker hides the render only as far as a free core allows",
    )
    return asdict(target) | {"met": target.met}


def _physics_rates(args: argparse.Namespace, core: Any) -> dict[str, Any]:
    cases: dict[str, Callable[[], float | None]] = {
        "simulator, ideal IMU": lambda: core.simulator_steps_per_second(seconds=args.physics_seconds),
        "simulator, ADIS16448 IMU": lambda: core.simulator_steps_per_second(
            noise="adis16448", seconds=args.physics_seconds
        ),
        "bare PyBullet stepSimulation": lambda: core.bare_pybullet_steps_per_second(seconds=args.physics_seconds),
        "RotorPy Multirotor.step": lambda: core.rotorpy_steps_per_second(seconds=args.physics_seconds),
        **{
            f"{n} vehicles in one world, ideal IMUs": (
                lambda n=n: core.vehicles_steps_per_second(n, seconds=args.physics_seconds)  # type: ignore[misc]
            )
            for n in SWARM_SIZES
        },
    }
    physics: dict[str, Any] = {}
    for name, measure in cases.items():
        values = [measure() for _ in range(args.repeats)]
        if any(v is None for v in values):
            physics[name] = None
            _say(f"physics: {name}: not installed")
            continue
        stat = core.Stat.of([float(v) for v in values if v is not None])
        physics[name] = asdict(stat)
        _say(f"physics: {name}: {stat.text(0)} steps/s")
    return physics


def _repeat(args: argparse.Namespace, core: Any, i: int) -> dict[str, Any]:
    """One repeat: each physics step alone, then the flights and replicas it is compared with."""
    run: dict[str, Any] = {
        "physics_step_us": {str(n): core.physics_step_us(vehicles=n) for n in SWARM_SIZES},
        "graph": {},
        "replica_us": {},
        "swarm": {},
        "split_us": {},
    }
    _say(f"repeat {i + 1}/{args.repeats}: physics step {run['physics_step_us']['1']:.1f} us")
    if args.skip_graph:
        return run
    steps = round(args.duration * 500)
    for mode, extra in {**MODES, **viewers()}.items():
        fly = core.fly_once(extra, duration=args.duration)
        run["graph"][mode] = {
            "us_per_step": fly.us_per_step,
            "real_time_factor": fly.real_time_factor,
            "startup_time": fly.startup_time,
            "peak_memory_mb": fly.peak_memory_mb,
        }
        run["split_us"][mode] = fly.split
        _say(f"  graph: {mode}: {fly.us_per_step:.0f} us per step ({fly.real_time_factor:.2f}x real time)")
    for name, kind in REPLICAS.items():
        run["replica_us"][name] = core.replica_us(steps=steps, **kind)
        _say(f"  replica: {name}: {run['replica_us'][name]:.0f} us per step")
    for n in SWARM_SIZES:
        fly = core.fly_once(swarm_mode(n), duration=args.swarm_duration)
        run["swarm"][str(n)] = {"us_per_step": fly.us_per_step, "real_time_factor": fly.real_time_factor}
        run["split_us"][f"{n} vehicles"] = fly.split
        _say(f"  swarm: {n} vehicles: {fly.us_per_step:.0f} us per step ({fly.real_time_factor:.2f}x real time)")
    return run


def viewers() -> dict[str, tuple[str, ...]]:
    """The default layout with the live view, and with the Foxglove bridge, on ports free now."""
    from quad_tools.netports import free_port

    web, grpc, ws = free_port(), free_port(), free_port()
    return {
        VIEW: ("--view", "--web-port", str(web), "--grpc-port", str(grpc), "--view-linger", "0"),
        FOXGLOVE: ("--foxglove", str(ws)),
    }


def _view(args: argparse.Namespace) -> dict[str, Any]:
    """The live view's callbacks per control step beside Simulator.step, each repeat measuring both."""
    from quad_tools.bench.measure import Stat
    from quad_tools.bench.view import view_cost

    out: dict[str, Any] = {}
    for camera in (False, True):
        costs = [view_cost(steps=round(args.duration * 500), camera=camera) for _ in range(args.repeats)]
        key = "camera" if camera else "no camera"
        out[key] = {
            "view_us": asdict(Stat.of([c.view_us for c in costs])),
            "physics_us": asdict(Stat.of([c.physics_us for c in costs])),
            "ratio": asdict(Stat.of([c.ratio for c in costs])),
            "dropped_frames": [c.dropped_frames for c in costs],
        }
        _say(f"view ({key}): {out[key]['view_us']['median']:.1f} us per step, ratio {out[key]['ratio']['median']:.2f}")
    return out


def _readers(args: argparse.Namespace) -> dict[str, Any]:
    """The gate and the settle with no reader outside, and with one: medians over the repeats."""
    from quad_tools.bench.measure import Stat
    from quad_tools.bench.readers import CASES, reader_costs

    repeats = [reader_costs(duration=args.duration, repeat=i) for i in range(args.repeats)]
    out: dict[str, Any] = {}
    for case in CASES:
        flights = [r[case] for r in repeats]
        out[case] = {k: asdict(Stat.of([float(getattr(f, k)) for f in flights])) for k in asdict(flights[0])}
        out[case]["vs_gate_off"] = asdict(Stat.of([r[case].us_per_step / r["gate off"].us_per_step for r in repeats]))
        _say(
            f"readers: {case}: {out[case]['us_per_step']['median']:.0f} us per step "
            f"({out[case]['vs_gate_off']['median']:.2f}x gate off), waited {out[case]['waited_s']['median']:.3f} s"
        )
    return out


def _soak(args: argparse.Namespace) -> dict[str, Any]:
    """Threads, descriptors and memory of this process over --soak-flights in-process flights."""
    from quad_tools.bench.soak import measure

    return measure(args.soak_flights, say=_say)


def _campaign(args: argparse.Namespace) -> dict[str, Any]:
    """The 27-flight campaign once each way, back to back (minutes each: one run, not repeats)."""
    from quad_tools.bench import campaign as c

    sweep = c.campaign(args.duration)
    before = c.parallel_speedup(args.campaign_workers)
    ray = c.sweep_run(sweep, workers=args.campaign_workers, say=_say)
    loop = c.loop_run(sweep, say=_say)
    after = c.parallel_speedup(args.campaign_workers)
    _say(f"  campaign: {args.campaign_workers} processes at once did {before:.2f}x, then {after:.2f}x one's work")
    return {
        "parallel_speedup": [before, after],
        "spec": c.spec_text(sweep),
        "workers": args.campaign_workers,
        "sweep": asdict(ray) | {"flights_per_minute": ray.flights_per_minute},
        "loop": asdict(loop) | {"flights_per_minute": loop.flights_per_minute},
        "speedup": loop.wall_time_s / ray.wall_time_s,
    }


def _stats(runs: list[dict[str, Any]], key: str, stat: Any) -> dict[str, Any]:
    """Per entry (and per field of it), median/min/max over the repeats."""
    out: dict[str, Any] = {}
    for name in runs[0][key]:
        values = [r[key][name] for r in runs if name in r[key]]
        if isinstance(values[0], dict):
            out[name] = {
                f: asdict(stat.of([v[f] for v in values if v.get(f) is not None]))
                if any(v.get(f) is not None for v in values)
                else None
                for f in values[0]
            }
        else:
            out[name] = asdict(stat.of([float(v) for v in values]))
    return out


def controller_side_us(split: dict[str, Any] | None) -> float | None:
    """The controller side's callbacks per step (every vehicle's filter, PID and setpoint), us."""
    nodes = (split or {}).get("nodes")
    if not nodes:
        return None
    return float(sum(us for name, us in nodes.items() if name.rsplit("/", 1)[-1] in CONTROLLER_NODES))


def grouped_split(split: dict[str, Any] | None) -> dict[str, float] | None:
    """A step's wall time by role: physics, publishing, each kind of node (all vehicles together), the rest."""
    if not split or "nodes" not in split:
        return None
    out = {"physics": float(split["physics"]), "simulator publishing": float(split["publish"])}
    for name, us in split["nodes"].items():
        role = name.rsplit("/", 1)[-1]
        label = {"sim_node": "simulator: commands in", "quadsim_monitor": "fly's listener and recorder"}.get(role, role)
        out[label] = out.get(label, 0.0) + float(us)
    out["serialising (inside the above)"] = float(split.get("serialize", 0.0))
    inside = sum(
        v for k, v in out.items() if k not in ("physics", "simulator publishing", "serialising (inside the above)")
    )
    out["the rest of the wait: executor, hand-over"] = max(float(split["wait"]) - inside, 0.0)
    return out


def _splits(runs: list[dict[str, Any]], stat: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for mode in runs[0]["split_us"]:
        grouped = [grouped_split(r["split_us"].get(mode)) for r in runs]
        present = [g for g in grouped if g]
        if present:
            out[mode] = {k: asdict(stat.of([g[k] for g in present if k in g])) for k in present[0]}
    return out


def targets(runs: list[dict[str, Any]], core: Any) -> list[Any]:
    """issue 11's targets, each a ratio within one repeat, over the repeats."""

    def ratio(num: Callable[[dict[str, Any]], float | None], den: Callable[[dict[str, Any]], float | None]) -> Any:
        values = []
        for r in runs:
            a, b = num(r), den(r)
            if a is not None and b:
                values.append(a / b)
        return core.Stat.of(values) if values else None

    def median(f: Callable[[dict[str, Any]], float | None]) -> float | None:
        values = [v for v in (f(r) for r in runs) if v is not None]
        return core.Stat.of(values).median if values else None

    def graph(mode: str) -> Callable[[dict[str, Any]], float | None]:
        return lambda r: (r["graph"].get(mode) or {}).get("us_per_step")

    def physics(n: int) -> Callable[[dict[str, Any]], float | None]:
        return lambda r: r["physics_step_us"].get(str(n))

    def replica(name: str) -> Callable[[dict[str, Any]], float | None]:
        return lambda r: r["replica_us"].get(name)

    def swarm(n: int) -> Callable[[dict[str, Any]], float | None]:
        return lambda r: (r["swarm"].get(str(n)) or {}).get("us_per_step")

    def controller(r: dict[str, Any]) -> float | None:
        return controller_side_us(r["split_us"].get(DEFAULT_OFF))

    def mission_controller(r: dict[str, Any]) -> float | None:
        return controller_side_us(r["split_us"].get(MISSION))

    def added(mode: str) -> Callable[[dict[str, Any]], float | None]:
        def extra(r: dict[str, Any]) -> float | None:
            a, b = graph(mode)(r), graph(DEFAULT_ON)(r)
            return None if a is None or b is None else a - b

        return extra

    def beside(num: Callable[[dict[str, Any]], float | None], den: Callable[[dict[str, Any]], float | None]) -> str:
        a, b = median(num), median(den)
        return "-" if a is None or b is None else f"{a:.0f} us / {b:.0f} us"

    return [
        core.Target(
            "default layout, recorder on",
            ratio(graph(DEFAULT_ON), physics(1)),
            5.0,
            "wall time per control step / one physics step",
            beside(graph(DEFAULT_ON), physics(1)),
            "see the per-step split: what is left is Python in the nodes, the listener and the recorder",
        ),
        core.Target(
            "default layout, recorder off",
            ratio(graph(DEFAULT_OFF), physics(1)),
            3.0,
            "wall time per control step / one physics step",
            beside(graph(DEFAULT_OFF), physics(1)),
            "see the per-step split",
        ),
        core.Target(
            "16 vehicles, default layout, recorder on",
            ratio(swarm(16), physics(16)),
            5.0,
            "wall time per control step / one 16-vehicle physics step",
            beside(swarm(16), physics(16)),
            "every vehicle brings its own chain of nodes and about seven recorded messages a step",
        ),
        core.Target(
            "one process per node, recorder on",
            ratio(graph(ISOLATED_ON), replica(ISOLATED_ON)),
            1.25,
            "wall time per control step / the replica's (same processes, empty callbacks)",
            beside(graph(ISOLATED_ON), replica(ISOLATED_ON)),
        ),
        core.Target(
            "one process per node, recorder off",
            ratio(graph(ISOLATED_OFF), replica(ISOLATED_OFF)),
            1.25,
            "wall time per control step / the replica's (same processes, empty callbacks)",
            beside(graph(ISOLATED_OFF), replica(ISOLATED_OFF)),
        ),
        core.Target(
            "the controller side",
            ratio(controller, physics(1)),
            1.0,
            "filter, PID and setpoint callbacks per step (default layout, recorder off) / one physics step",
            beside(controller, physics(1)),
        ),
        core.Target(
            "the controller side of a mission",
            ratio(mission_controller, physics(1)),
            1.0,
            "filter, PID, position loop and reference callbacks per step (the circle, default layout, "
            "recorder off) / one physics step",
            beside(mission_controller, physics(1)),
            "see the per-step split of the circle",
        ),
        # The viewers must not slow the flight much: what each adds to a control step of the
        # default layout, in physics steps (its threads included: they share the two cores).
        core.Target(
            "the live view (fly --view)",
            ratio(added(VIEW), physics(1)),
            1.0,
            "wall time per control step with --view minus without / one physics step",
            beside(added(VIEW), physics(1)),
            "the Rerun server's threads and the view's batches compete with the flight for the two cores",
        ),
        core.Target(
            "the Foxglove bridge (fly --foxglove), no client",
            ratio(added(FOXGLOVE), physics(1)),
            1.0,
            "wall time per control step with --foxglove minus without / one physics step",
            beside(added(FOXGLOVE), physics(1)),
            "every message of the step is handed to the bridge's channels",
        ),
    ]


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
