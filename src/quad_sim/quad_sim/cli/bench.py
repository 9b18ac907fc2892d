"""``quadsim bench``: measure the simulator and the graph on this machine; JSON and Markdown out.

Every figure is a rate within one run, repeated; the report gives median, min and max and
compares them with the targets of the benchmark issue. Nothing here fails on a slow
machine: a missed target is reported with the reason.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from .errors import CliError

MODES: dict[str, tuple[str, ...]] = {
    "multi-process, recorder on": (),
    "multi-process, recorder off": ("--no-record",),
    "composed, recorder on": ("--composed",),
    "composed, recorder off": ("--composed", "--no-record"),
}

# Scaling with the number of vehicles: composed (one process), recorder on, as a user flies.
SWARM_SIZES = (1, 4, 16)


def swarm_mode(n: int) -> tuple[str, ...]:
    return ("--composed", "--vehicles", str(n), "--formation", "grid")


PEERS = (
    "gym-pybullet-drones: about 16x real time for one drone (240 Hz physics, 48 Hz control, no ROS)",
    "PX4 SITL in lockstep: 3-4x on notebooks, 6-10x on desktops (250 Hz)",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=5, help="runs of each measurement (default 5)")
    parser.add_argument("--duration", type=float, default=6.0, help="sim seconds of each flight (default 6: the paper)")
    parser.add_argument("--physics-seconds", type=float, default=2.0, help="wall seconds per physics measurement")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="directory for benchmarks.json and .md")
    parser.add_argument(
        "--swarm-duration", type=float, default=2.0, help="sim seconds of each many-vehicle flight (default 2)"
    )
    parser.add_argument("--skip-graph", action="store_true", help="physics only (no ROS graph runs)")


def bench(args: argparse.Namespace) -> int:
    if args.repeats < 1:
        raise CliError(f"--repeats must be >= 1, got {args.repeats}")
    if not args.duration > 0 or not args.physics_seconds > 0 or not args.swarm_duration > 0:
        raise CliError("--duration, --swarm-duration and --physics-seconds must be > 0")
    from .. import bench as core

    say = _say
    report: dict[str, Any] = {"machine": core.machine(), "repeats": args.repeats, "duration": args.duration}
    physics: dict[str, Any] = {}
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
            for n in (1, 4, 16)
        },
    }
    for name, measure in cases.items():
        values = [measure() for _ in range(args.repeats)]
        if any(v is None for v in values):
            physics[name] = None
            say(f"physics: {name}: not installed")
            continue
        physics[name] = asdict(core.Stat.of([float(v) for v in values if v is not None]))
        say(f"physics: {name}: {core.Stat.of([float(v) for v in values if v is not None]).text(0)} steps/s")
    report["physics_steps_per_second"] = physics
    splits = [core.period_split_us() for _ in range(args.repeats)]
    report["period_split_us"] = {k: asdict(core.Stat.of([x[k] for x in splits])) for k in splits[0]}
    medians = {k: round(v["median"], 1) for k, v in report["period_split_us"].items()}
    say(f"physics: one sensor period, us: {medians}")

    graph: dict[str, Any] = {}
    if not args.skip_graph:
        for mode, extra in MODES.items():
            runs = []
            for i in range(args.repeats):
                run = core.fly_once(extra, duration=args.duration)
                runs.append(run)
                say(f"graph: {mode}: run {i + 1}/{args.repeats}: {run.real_time_factor:.2f}x real time")
            graph[mode] = _summarise(runs, core.Stat)
    report["graph"] = graph
    swarm: dict[str, Any] = {}
    if not args.skip_graph:
        for n in SWARM_SIZES:
            runs = []
            for i in range(args.repeats):
                run = core.fly_once(swarm_mode(n), duration=args.swarm_duration)
                runs.append(run)
                say(f"swarm: {n} vehicles: run {i + 1}/{args.repeats}: {run.real_time_factor:.2f}x real time")
            swarm[str(n)] = _summarise(runs, core.Stat)
    report["swarm"] = swarm
    report["swarm_duration"] = args.swarm_duration
    report["targets"] = [asdict(t) | {"met": t.met} for t in _targets(report, core.Target)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmarks.json").write_text(core.to_json(report) + "\n")
    (args.out / "benchmarks.md").write_text(render_markdown(report))
    print(f"wrote {args.out / 'benchmarks.md'} and {args.out / 'benchmarks.json'}", flush=True)
    return 0


def _summarise(runs: list[Any], stat: Any) -> dict[str, Any]:
    def of(field: str) -> dict[str, float] | None:
        values = [getattr(r, field) for r in runs if getattr(r, field) is not None]
        return asdict(stat.of(values)) if values else None

    return {
        f: of(f) for f in ("real_time_factor", "startup_time", "peak_memory_mb", "physics_us", "publish_us", "wait_us")
    }


def _median(report: dict[str, Any], mode: str, field: str = "real_time_factor") -> float | None:
    entry = (report.get("graph") or {}).get(mode) or {}
    value = entry.get(field)
    return None if value is None else float(value["median"])


def _swarm_median(report: dict[str, Any], n: int) -> float | None:
    entry = (report.get("swarm") or {}).get(str(n)) or {}
    value = entry.get("real_time_factor")
    return None if value is None else float(value["median"])


def _targets(report: dict[str, Any], target: Any) -> list[Any]:
    physics = report["physics_steps_per_second"].get("simulator, ADIS16448 IMU") or {}
    on, off = _median(report, "multi-process, recorder on"), _median(report, "multi-process, recorder off")
    kept = None if on is None or off is None else on / off
    return [
        target(
            "multi-process lockstep, recorder on",
            on,
            3.0,
            "x real time",
            "each step crosses three processes; rclpy's reliable publish writes to every reader in the "
            "calling thread and two cores are shared by five Python processes (see the per-step split)",
        ),
        target(
            "composed lockstep, recorder on",
            _median(report, "composed, recorder on"),
            10.0,
            "x real time",
            "one Python thread serialises, sends over DDS loopback, takes and deserialises every message "
            "of the chain; rclpy has no intra-process path, so each hop still costs a DDS round trip",
        ),
        target(
            "physics alone, one vehicle with sensors",
            physics.get("median"),
            50_000.0,
            "steps/s",
            "the sensors (IMU average and noise, state and frame records) cost more than Bullet's calls (see the "
            "split of one step); keeping numpy's bits rules out pure-float rewrites of the rotations (numpy's BLAS "
            "uses fused multiply-adds), so a compiled step would close it",
        ),
        target(
            "rate kept with the recorder on (multi-process)",
            kept,
            0.75,
            "of recorder off",
            "the recorder shares the fly process with the monitor and adds readers to every topic",
        ),
        target(
            "16 vehicles, composed lockstep, recorder on",
            _swarm_median(report, 16),
            1.0,
            "x real time",
            "the physics of 16 vehicles runs about 2x real time alone (the physics table), but every vehicle adds "
            "its own chain to the one thread: per step 16 x 3 sim messages, 16 setpoints, 16 estimates, 16 commands "
            "and a /clock read by every node's time source, each a DDS round trip (see the per-step split)",
        ),
    ]


def render_markdown(report: dict[str, Any]) -> str:
    m = report["machine"]
    lines = [
        "# Benchmarks",
        "",
        "Written by `quadsim bench` (`make bench`); every figure is a rate measured within one run, "
        f"repeated {report['repeats']} times: median (min - max).",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, {m['memory']}; {m['os']}; Python {m['python']}, "
        f"pybullet {m['pybullet']}, rclpy {m['rclpy']}; {m['date']}.",
        "",
        "## Physics alone (no ROS), 1 kHz physics, 500 Hz IMU",
        "",
        "| world | physics steps per second |",
        "|---|---|",
    ]
    for name, value in report["physics_steps_per_second"].items():
        lines.append(f"| {name} | {_fmt(value, 0) if value else 'not installed'} |")
    split = report.get("period_split_us")
    if split:
        lines += [
            "",
            "One `Simulator.step` (a sensor period: two physics steps, ADIS16448 IMU), us:",
            "",
            "| part | us per sensor period |",
            "|---|---|",
            f"| the whole step | {_fmt(split['step'], 1)} |",
            f"| the engine: Bullet's calls, loads in and state out | {_fmt(split['engine'], 1)} |",
            f"| the sensors: IMU average and noise, state and frame records | {_fmt(split['sensors'], 1)} |",
            "| the rest: motor model, rotor loads, loop | the difference |",
        ]
    lines += [
        "",
        f"## The paper's test over the ROS 2 graph, lockstep, {report['duration']:g} s of sim time",
        "",
        "| mode | real-time factor | start-up, s | peak memory, MB | per step: physics / publish / wait, us |",
        "|---|---|---|---|---|",
    ]
    lines += _graph_rows(report.get("graph") or {})
    lines += [
        "",
        "Peak memory is the sum of every process's own peak (VmHWM), an upper bound of the graph's peak.",
        "",
        f"## Many vehicles: the paper's test for each, composed lockstep, recorder on, "
        f"{report.get('swarm_duration', 0):g} s of sim time",
        "",
        "Vehicles in a grid 1 m apart, each with its own filter, controller and setpoints under quad<i>/.",
        "",
        "| vehicles | real-time factor | start-up, s | peak memory, MB | per step: physics / publish / wait, us |",
        "|---|---|---|---|---|",
    ]
    lines += _graph_rows({f"{n}": entry for n, entry in (report.get("swarm") or {}).items()})
    lines += [
        "",
        "## Targets",
        "",
        "| target | measured | wanted | met | why not |",
        "|---|---|---|---|---|",
    ]
    for t in report["targets"]:
        measured = "not measured" if t["measured"] is None else f"{t['measured']:.2f}"
        met = {True: "yes", False: "no", None: "-"}[t["met"]]
        why = "" if t["met"] else t["why_missed"]
        lines.append(f"| {t['name']} | {measured} | >= {t['target']:g} {t['unit']} | {met} | {why} |")
    lines += ["", "## Peers (published figures, other setups)", ""]
    lines += [f"- {p}" for p in PEERS]
    lines.append("")
    return "\n".join(lines)


def _graph_rows(entries: dict[str, Any]) -> list[str]:
    rows = []
    for mode, entry in entries.items():
        split = " / ".join(_fmt(entry.get(k), 0, median_only=True) for k in ("physics_us", "publish_us", "wait_us"))
        rows.append(
            f"| {mode} | {_fmt(entry['real_time_factor'], 2)} | {_fmt(entry.get('startup_time'), 2)} | "
            f"{_fmt(entry.get('peak_memory_mb'), 0)} | {split} |"
        )
    return rows or ["| (not run: --skip-graph) | | | | |"]


def _fmt(value: dict[str, float] | None, digits: int, *, median_only: bool = False) -> str:
    if value is None:
        return "-"
    if median_only:
        return f"{value['median']:.{digits}f}"
    return f"{value['median']:.{digits}f} ({value['min']:.{digits}f} - {value['max']:.{digits}f})"


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
