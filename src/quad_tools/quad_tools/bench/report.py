"""docs/benchmarks.md from a ``quadsim bench`` report: the targets first, then every figure behind them."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def render_markdown(report: dict[str, Any], peers: Sequence[str] = ()) -> str:
    m = report["machine"]
    lines = [
        "# Benchmarks",
        "",
        "Written by `quadsim bench` (`make bench`). Every target is a ratio of two figures measured in the same "
        f"repeat; {report['repeats']} repeats, median (min - max), with the day's absolute figures (medians) "
        "beside it. Compare ratios between days, not absolute times: this machine has run 3.5x slower on one "
        "day than on another.",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, {m['memory']}; {m['os']}; Python {m['python']}, "
        f"pybullet {m['pybullet']}, rclpy {m['rclpy']}; {m['date']}.",
        "",
        "## Targets",
        "",
        "| target | ratio | at most | met | absolute (this run) | what the ratio compares |",
        "|---|---|---|---|---|---|",
    ]
    for t in report["targets"]:
        ratio = "not measured" if t["ratio"] is None else _fmt(t["ratio"], 2)
        met = {True: "yes", False: "**no**", None: "-"}[t["met"]]
        lines.append(f"| {t['name']} | {ratio} | {t['limit']:g} | {met} | {t['absolute']} | {t['of']} |")
    missed = [t for t in report["targets"] if t["met"] is False and t["note"]]
    if missed:
        lines += ["", "Missed: " + "; ".join(f"{t['name']}: {t['note']}" for t in missed) + "."]
    lines += [
        "",
        "## The unit: one physics step, measured alone",
        "",
        "One control period (2 ms: two 1 kHz physics steps, the motors, the ideal IMU), hovering, no ROS.",
        "",
        "| vehicles | us per control period |",
        "|---|---|",
    ]
    lines += [f"| {n} | {_fmt(v, 1)} |" for n, v in (report.get("physics_step_us") or {}).items()]
    lines += [
        "",
        f"## The paper's test over the ROS 2 graph, lockstep, {report['duration']:g} s of sim time",
        "",
        "The last row flies the first seconds of the circle instead: a mission, with the position loop "
        "(trajectory_node, position_node) on top of the paper's loops.",
        "",
        "| layout | us per control step | real-time factor | start-up, s | peak memory, MB |",
        "|---|---|---|---|---|",
    ]
    graph = report.get("graph") or {}
    for mode, e in graph.items():
        lines.append(
            f"| {mode} | {_fmt(e['us_per_step'], 0)} | {_fmt(e['real_time_factor'], 2)} | "
            f"{_fmt(e.get('startup_time'), 2)} | {_fmt(e.get('peak_memory_mb'), 0)} |"
        )
    if not graph:
        lines.append("| (not run: --skip-graph) | | | | |")
    lines += [
        "",
        "Peak memory is the sum of every process's own peak (VmHWM), an upper bound of the graph's peak.",
        "",
        "## Where a step goes (default layout)",
        "",
        "From the simulator's own timing and the intra-process path's per-node accounting, us per control step. "
        "The other nodes run inside the simulator's wait; serialising (for the recorder) happens inside the "
        "publishes of whoever published.",
        "",
    ]
    lines += _split_table(report.get("split_us") or {})
    lines += [
        "",
        "## The floor: the same message pattern with empty callbacks (`quad_tools.bench.replica`)",
        "",
        "The graph's four nodes and fly's listener and recorder, sending the same types on the same topics "
        "with the same QoS, lockstep and time sources, but building and computing nothing.",
        "",
        "| replica | us per control step |",
        "|---|---|",
    ]
    replicas = report.get("replica_us") or {}
    lines += [f"| {name} | {_fmt(v, 0)} |" for name, v in replicas.items()] or ["| (not run) | |"]
    lines += [
        "",
        f"## Many vehicles: the paper's test for each, default layout, recorder on, "
        f"{report.get('swarm_duration', 0):g} s of sim time",
        "",
        "Vehicles in a grid 1 m apart, each with its own filter, controller and setpoints under quad<i>/.",
        "",
        "| vehicles | us per control step | real-time factor | per physics step of as many vehicles |",
        "|---|---|---|---|",
    ]
    physics = report.get("physics_step_us") or {}
    for n, e in (report.get("swarm") or {}).items():
        unit = physics.get(n)
        per = "-" if unit is None else f"{e['us_per_step']['median'] / unit['median']:.1f}x"
        lines.append(f"| {n} | {_fmt(e['us_per_step'], 0)} | {_fmt(e['real_time_factor'], 2)} | {per} |")
    lines += view_section(report.get("view"))
    lines += readers_section(report.get("readers"))
    lines += camera_section(report.get("camera"), skipped="--skip-camera")
    lines += _campaign_table(report.get("campaign"))
    lines += soak_section(report.get("soak"))
    lines += ["", "## Physics alone (no ROS), 1 kHz physics, 500 Hz IMU", "", "| world | physics steps per second |"]
    lines.append("|---|---|")
    for name, value in report["physics_steps_per_second"].items():
        lines.append(f"| {name} | {_fmt(value, 0) if value else 'not installed'} |")
    split = report.get("period_split_us")
    if split:
        lines += [
            "",
            "One `Simulator.step` with the ADIS16448 IMU, us:",
            "",
            "| part | us per sensor period |",
            "|---|---|",
            f"| the whole step | {_fmt(split['step'], 1)} |",
            f"| the engine: Bullet's calls, loads in and state out | {_fmt(split['engine'], 1)} |",
            f"| the sensors: IMU average and noise, state and frame records | {_fmt(split['sensors'], 1)} |",
            "| the rest: motor model, rotor loads, loop | the difference |",
        ]
    if peers:
        lines += ["", "## Peers (published figures, other setups)", ""]
        lines += [f"- {p}" for p in peers]
    lines.append("")
    return "\n".join(lines)


def render_camera_markdown(report: dict[str, Any]) -> str:
    """benchmarks-camera.md, from ``quadsim bench --camera-only``: the machine and the camera section."""
    m = report["machine"]
    lines = [
        "# Benchmarks: the camera",
        "",
        "Written by `quadsim bench --camera-only`: the camera section of `quadsim bench` alone "
        f"(benchmarks.md has the rest). {report['repeats']} repeats, median (min - max); the flights' "
        "comparison is within each repeat.",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, {m['memory']}; {m['os']}; Python {m['python']}, "
        f"pybullet {m['pybullet']}, rclpy {m['rclpy']}; {m['date']}.",
        *camera_section(report.get("camera"), skipped="--skip-camera"),
        "",
    ]
    return "\n".join(lines)


# Said beside the flights: the camera's switch costs a camera-off flight nothing.
CAMERA_OFF_NOTE = (
    "The camera-off rows are the flight of the default-layout targets (composed, recorder on, camera off: "
    "the Targets table of benchmarks.md), here in the checkerboard world: nothing is added to the camera-off "
    "path, so a flight without the camera costs what it did before the camera existed, and those targets "
    "show it."
)


def readers_section(readers: dict[str, Any] | None) -> list[str]:
    """What the promise to readers outside the process costs (quad_tools.bench.readers)."""
    lines = ["", "## Readers outside the process (lockstep)", ""]
    if not readers:
        return [*lines, "Not run (--skip-graph)."]
    lines += [
        "The paper's test in the default layout, four flights a repeat, back to back: the gate off "
        "(`--reader-window 0 --discovery-settle 0`), the gate on with no reader outside "
        "(`--discovery-settle 0`), the defaults (discovery's settle before step 0), and the defaults with a "
        "logger in another process (reliable, keep-all, on /odom, /clock and /tf) started before the flight. "
        "*vs gate off* is the ratio of us per step within each repeat (median). *waited* is the simulator's "
        "own account of its waits for acknowledgements, and *gate* the wall time of its every window (checks "
        "and waits) per step; the rest of a flight's extra time with a reader is the writing to DDS for it "
        "(nothing is written to DDS without one) and the reader's own CPU on the two cores.",
        "",
        "| flight | us per step | vs gate off | gate, us per step | start-up, s | settle, s | windows waited "
        "| waited, s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, e in readers.items():
        lines.append(
            f"| {case} | {_fmt(e['us_per_step'], 0)} | {_fmt(e.get('vs_gate_off'), 2)} "
            f"| {_fmt(e.get('gate_us_per_step'), 2)} | {_fmt(e['startup_time'], 2)} "
            f"| {_fmt(e['settle_s'], 2)} | {_fmt(e['windows'], 0)} | {_fmt(e['waited_s'], 3)} |"
        )
    return lines


def soak_section(soak: dict[str, Any] | None) -> list[str]:
    """Threads, descriptors and memory of one process over many flights (quad_tools.bench.soak)."""
    lines = ["", "## A long campaign in one process (`quad_tools.bench.soak`)", ""]
    if not soak:
        return [*lines, "Not run (--skip-graph)."]
    n, since = soak["flights"], soak["since"]
    rows = [
        ("after flight 1", soak["first"]),
        (f"after flight {since}", soak["at_since"]),
        (f"after flight {n}", soak["last"]),
    ]
    growth, worst = soak["growth_per_flight"], soak["worst_above_since"]
    lines += [
        f"Measured {soak['date']}: {n} flights of {soak['flight_s']:g} s of the paper's test, one after the other "
        "in one process as a campaign worker flies them (`campaign.flights.fly_point`: a domain of its own, "
        f"composed, lockstep, a bag each, its freed memory handed back after it; {soak['ok']} ok), "
        f"{soak['wall_s']:.0f} s in all, the process sampled after each flight. The first flights load "
        f"libraries and fill caches once; the growth is taken from flight {since} on.",
        "",
        "| | threads | file descriptors | resident memory, MB |",
        "|---|---|---|---|",
        *(f"| {label} | {s['threads']} | {s['fds']} | {s['rss_mb']:.1f} |" for label, s in rows),
        f"| growth per flight, flights {since} to {n} | {growth['threads']:+.2f} | {growth['fds']:+.2f} | "
        f"{growth['rss_mb']:+.3f} |",
        f"| most above flight {since} | {worst['threads']:+d} | {worst['fds']:+d} | {worst['rss_mb']:+.1f} |",
        "",
        "Before the fix (issue 21 item 4) every flight left its PyBullet world open, 35 MB of native memory a "
        "flight. What is left is in rclpy and Fast DDS (about 7 kB per node a context makes), and Ray replaces "
        "a campaign's worker after 200 flights. `test/integration/test_soak.py` flies 100 such flights and "
        "fails on a thread or descriptor more than at flight 10, or on 16 MB more memory.",
    ]
    return lines


def view_section(view: dict[str, Any] | None) -> list[str]:
    """The live view's callbacks per control step, beside Simulator.step (quad_tools.bench.view)."""
    lines = ["", "## The live view's callbacks", ""]
    if not view:
        return [*lines, "Not run (--skip-graph)."]
    lines += [
        "A LiveView fed one control step's messages (/clock, odom, imu/data, setpoint, motor_speeds; with the "
        "camera a 320x240 colour and depth frame at 30 Hz) per step, its batches to Rerun included, against "
        "Simulator.step measured just before in the same repeat. The flights with `--view` and `--foxglove` "
        "are in the table above and the Targets.",
        "",
        "| | view, us per step | physics step, us | view / physics step | frames dropped |",
        "|---|---|---|---|---|",
    ]
    for key, e in view.items():
        lines.append(
            f"| {key} | {_fmt(e['view_us'], 1)} | {_fmt(e['physics_us'], 1)} | {_fmt(e['ratio'], 2)} | "
            f"{', '.join(str(d) for d in e['dropped_frames'])} |"
        )
    return lines


def camera_section(camera: dict[str, Any] | None, *, skipped: str) -> list[str]:
    """The Camera section: ms per frame per renderer and resolution; a flight with the camera off and on."""
    lines = ["", "## Camera", ""]
    if not camera:
        return [*lines, f"(not run: {skipped})"]
    resolutions = camera["resolutions"]
    lines += [
        f"ms per frame (colour and depth, one `render` of the camera), the mean of {camera['frames']} frames "
        "after a warm-up frame, median (min - max) over the repeats: a vehicle level at 1 m over the "
        f"{camera['world']} world, the default camera (config/sensors/camera.yaml: 60 deg across, looking "
        "forward and 20 deg down) at each size. EGL runs in a process of its own, in a fresh client.",
        "",
        "| renderer | " + " | ".join(resolutions) + " | what ran |",
        "|---|" + "---|" * (len(resolutions) + 1),
    ]
    for name, r in camera["renderers"].items():
        if not r["available"] and not any(r["ms_per_frame"].values()):
            cells = ["not available"] + ["-"] * (len(resolutions) - 1)
            lines.append(f"| {name} | " + " | ".join(cells) + f" | not available: {r['why_not']} |")
            continue
        cells = [_fmt(r["ms_per_frame"].get(res), 1) for res in resolutions]
        what = r["implementation"] or "-"
        if not r["available"]:
            what += f"; then failed: {r['why_not']}"
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {what} |")
    flight = camera.get("flight")
    if not flight:
        return [*lines, "", "The flight with the camera on: not run (--skip-graph)."]
    cam = flight["camera"]
    size = f"{cam['width']}x{cam['height']}"
    names = flight.get("flights") or ["camera off", "camera on"]
    workers = flight.get("workers") or {}
    costs = flight.get("costs") or {"camera on": flight}
    lines += _parts_table(camera)
    lines += [
        "",
        f"The paper's test in the {camera['world']} world, {flight['duration']:g} s of sim time, default layout, "
        f"recorder on, without and with `--sensors camera` (a {cam['rate']:g} Hz {size} camera): on "
        "TinyRenderer (`--camera-renderer tiny`) in process (`--camera-workers 0`, the default), with one render "
        "worker and with two, and on the ray caster (`--camera-renderer raycast`, the default) in process and "
        "with one worker; with workers a "
        "frame is published a fixed number of steps after the step it shows, and stamped with that step. "
        "The flights go one after the other in each repeat (the order alternates), with the physics step "
        "measured alone just before them:",
        "",
        "| flight | renderer | render processes | frame published, steps after its own | us per control step "
        "| real-time factor |",
        "|---|---|---|---|---|---|",
    ]
    delays = flight.get("delay_steps") or {}
    renderers = flight.get("renderers") or {}
    for name in names:
        shown = f"`--world {camera['world']}`" if name == "camera off" else "`--sensors camera`"
        lines.append(
            f"| {name}: {shown} | {renderers.get(name, '-' if name == 'camera off' else 'tiny')} | "
            f"{workers.get(name, '-')} | {delays.get(name, '-')} | "
            f"{_fmt(flight[name]['us_per_step'], 0)} | {_fmt(flight[name]['real_time_factor'], 2)} |"
        )
    cost_names = [n for n in names if n in costs]
    lines += [
        "",
        f"physics step alone (one control period, 1 vehicle): {_fmt(flight['physics_step_us'], 1)} us.",
        "",
        "| the camera's cost, within each repeat | " + " | ".join(cost_names) + " |",
        "|---|" + "---|" * len(cost_names),
        "| wall ms per sim second | " + " | ".join(_fmt(costs[n]["wall_ms_per_sim_s"], 1) for n in cost_names) + " |",
        f"| the same per frame ({cam['rate']:g} frames per sim second), ms | "
        + " | ".join(_fmt(costs[n]["wall_ms_per_frame"], 2) for n in cost_names)
        + " |",
        "| **per control step / one physics step** | "
        + " | ".join(_fmt(costs[n]["per_step_over_physics"], 2) for n in cost_names)
        + " |",
        "",
        f"A {cam['rate']:g} Hz {size} camera ({flight.get('target_flight', 'camera on')}, the target's way) costs "
        f"{_median(flight['wall_ms_per_sim_s'], 1)} wall ms per sim second, beside a physics step of "
        f"{_median(flight['physics_step_us'], 1)} us (both medians of this run).",
    ]
    images = (flight.get("images_recorded") or {}).get("camera on") or []
    if images and all(n == 0 for n in images):
        lines += [
            "",
            "The camera-on flights recorded no image: the simulator published none (in this build the camera "
            "is not wired into sim_node yet), so the difference above is only the noise between two flights.",
        ]
    elif images and all(n is not None for n in images):
        shown = ", ".join(str(n) for n in images)
        lines += ["", f"Images (colour and depth) in the camera-on flight's bag, per repeat: {shown}."]
    return [*lines, "", CAMERA_OFF_NOTE]


def _parts_table(camera: dict[str, Any]) -> list[str]:
    """Where one frame's time goes: what skipping the outputs nobody reads could buy."""
    parts = camera.get("parts_ms")
    if not parts:
        return []
    names = camera.get("part_names") or {}
    lines = [
        "",
        "Where one 320x240 TinyRenderer frame's time goes (`quad_tools.bench.camera.frame_parts_ms`): each part "
        f"timed {camera['frames']} times, interleaved, median per repeat, then median (min - max) over the "
        "repeats, ms:",
        "",
        "| part | ms |",
        "|---|---|",
    ]
    lines += [f"| {names.get(k, k)} | {_fmt(v, 2)} |" for k, v in parts.items()]
    return lines


def _median(value: dict[str, float] | None, digits: int) -> str:
    return "-" if value is None else f"{value['median']:.{digits}f}"


def _campaign_table(campaign: dict[str, Any] | None) -> list[str]:
    lines = ["", "## A design campaign: 27 flights of the paper's test (`quad_tools.bench.campaign`)", ""]
    if not campaign:
        return [*lines, "(not run: --skip-campaign or --skip-graph)"]
    sweep, loop = campaign["sweep"], campaign["loop"]
    lines += [
        "A 3 x 3 grid of roll.kp x roll.kd with 3 noise seeds (ADIS16448), no bags, flown once each way, "
        "back to back in this run. The sweep's time is the whole command, Ray's start included.",
        "",
        "| how | flights (ok) | wall time, s | flights per minute |",
        "|---|---|---|---|",
        f"| `quadsim sweep --workers {campaign['workers']}` (Ray) | {sweep['flights']} ({sweep['ok']}) | "
        f"{sweep['wall_time_s']:.1f} | {sweep['flights_per_minute']:.1f} |",
        f"| a shell loop of `quadsim fly`, one after the other | {loop['flights']} ({loop['ok']}) | "
        f"{loop['wall_time_s']:.1f} | {loop['flights_per_minute']:.1f} |",
        "",
        f"The sweep took {1 / campaign['speedup']:.2f} of the loop's time ({campaign['speedup']:.2f}x as many "
        "flights per minute).",
    ]
    parallel = campaign.get("parallel_speedup")
    if parallel:
        lines += [
            "",
            f"What the machine allowed: {campaign['workers']} CPU-bound processes at once did "
            + " and ".join(f"{v:.2f}x" for v in parallel)
            + " the work of one (before and after the campaign; ideal "
            f"{campaign['workers']}x). The sweep's gain over the loop is bounded by that figure times what "
            "a flight saves by not starting a process.",
        ]
    return lines


def _split_table(splits: dict[str, Any]) -> list[str]:
    shown = [mode for mode in splits if "vehicles" not in mode or mode.startswith("16")]
    if not shown:
        return ["(not measured)"]
    rows: list[str] = []
    for mode in shown:
        for part in splits[mode]:
            if part not in rows:
                rows.append(part)
    lines = ["| part | " + " | ".join(shown) + " |", "|---|" + "---|" * len(shown)]
    for part in rows:
        cells = [_fmt(splits[mode].get(part), 1, median_only=True) for mode in shown]
        lines.append(f"| {part} | " + " | ".join(cells) + " |")
    return lines


def _fmt(value: dict[str, float] | None, digits: int, *, median_only: bool = False) -> str:
    if value is None:
        return "-"
    if median_only or value["min"] == value["max"]:
        return f"{value['median']:.{digits}f}"
    return f"{value['median']:.{digits}f} ({value['min']:.{digits}f} - {value['max']:.{digits}f})"
