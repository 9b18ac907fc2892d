"""One flight of a campaign, where a worker runs it: its gains file(s), a domain of its own, its row.

The flight is ``quadsim fly`` in this process (composed, lockstep), so a worker that flies
many pays the imports once. A flight that crashes, flips or times out is a row with its
status, never an exception: only a worker that dies loses the flight (and Ray retries it).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.bagfile import RUN_BAG
from quad_tools.errors import CliError
from quad_tools.flight import ledger
from quad_tools.trajectory.scoring import SUMMARY_KEY, record_in_summary, score

from .domains import held_domain
from .gains import write_gains, write_position_gains
from .sensors import SENSORS, write_camera_suite
from .spec import Point, Sweep

ATTEMPTS = "attempts"  # a file in the flight's directory: one line per start, so retries are counted
GAINS = "gains.yaml"  # the pid_node's gains of the flight (pid.yaml's form)
POSITION_GAINS = "position_gains.yaml"  # the position_node's, when the point sets any (position.yaml's form)
FLATTENED = ("roll_segments", "waypoint_settling_s", "waypoint_final_error_m")  # lists in summary.json, a column each
# A Ray worker process flies at most this many flights, then Ray starts a fresh one (max_calls):
# what a flight leaves behind is bounded whatever it is. Measured (quad_tools.bench.soak): what
# is left is about 0.04 MB a flight, in rclpy and Fast DDS (about 7 kB per node a context makes);
# a new worker costs its imports, about 2 s, once per this many flights of 2 s or more each.
FLIGHTS_PER_WORKER = 200


def fly_point(sweep: Sweep, point: Point, out: Path) -> dict[str, Any]:
    """Fly ``point`` into ``out/<point.name>/`` and return its row of results."""
    # The fly options themselves, so a campaign flight is exactly the flight `quadsim fly` with
    # these options flies (and its directory says how to fly it again).
    from quad_tools.flight.options import add_arguments, plan_from_args, run_plan

    here = out / point.name
    here.mkdir(parents=True, exist_ok=True)
    with (here / ATTEMPTS).open("a") as f:
        f.write(f"{os.getpid()}\n")
    attempts = len((here / ATTEMPTS).read_text().split())
    # A worker killed mid-flight leaves what it had written: this attempt starts clean.
    shutil.rmtree(here / "bag", ignore_errors=True)
    (here / "summary.json").unlink(missing_ok=True)
    # Each flight has a DDS domain of its own, where no reader waits: no time for discovery of one.
    argv = [*sweep.fly_argv(point), *gains_argv(point, here), *sensors_argv(sweep, point, here)]
    argv += ["--discovery-settle", "0", "--out", str(here)]
    parser = argparse.ArgumentParser(prog="quadsim fly")
    add_arguments(parser)
    args = parser.parse_args(argv)
    start = time.monotonic()
    with held_domain() as domain:
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        try:
            code = run_plan(plan_from_args(args))
        except CliError as exc:
            code = exc.code
    give_back_memory()
    row: dict[str, Any] = {"flight": point.name, "index": point.index, **point.gains, "seed": point.seed}
    row |= {"exit_code": code, "attempts": attempts, "wall_time_s": round(time.monotonic() - start, 3)}
    row |= {"worker_pid": os.getpid(), "node": _node_id()}
    scoring_errors = score_flight(sweep, here)
    return row | summary_figures(here / "summary.json") | scoring_errors


def sensors_argv(sweep: Sweep, point: Point, here: Path) -> list[str]:
    """Write the sweep's suite with the point's camera into ``here``, when the point sets one; its fly arguments."""
    if not point.camera:
        return []
    write_camera_suite(here / SENSORS, str(sweep.fly.get("sensors", "ideal")), point.camera)
    return ["--sensors", str(here / SENSORS)]  # after the fly: block's --sensors, so this one counts


def score_flight(sweep: Sweep, here: Path) -> dict[str, str]:
    """Score each of the sweep's estimates on the flight's bag, into its summary.json (quadsim eval's
    numbers); the bag is then removed unless the sweep records. An estimate that cannot be scored
    (the flight crashed before its first, a topic the flight did not have) is a column saying why."""
    if not sweep.eval:
        return {}
    bag, summary, errors = here / RUN_BAG, here / "summary.json", {}
    try:
        for scoring in sweep.eval:
            topic = topic_name("", scoring.estimate)
            try:
                _, result = score(bag, topic, alignment=scoring.align, frame=scoring.frame)
                if summary.is_file():
                    record_in_summary(summary, topic, result)
            except CliError as exc:
                errors[f"{topic}.eval_error"] = str(exc)[:300]
    finally:
        if not sweep.record:
            shutil.rmtree(bag, ignore_errors=True)
    return errors


def gains_argv(point: Point, here: Path) -> list[str]:
    """Write the point's gains file(s) into ``here``; the fly arguments that fly them.

    The pid_node's file is always written (Table II when the point sets none of its gains); the
    position_node's only when the point sets one of its gains, so a flight on setpoints is as before.
    """
    write_gains(here / GAINS, point.pid_gains)
    argv = ["--gains", str(here / GAINS)]
    if point.position_gains:
        write_position_gains(here / POSITION_GAINS, point.position_gains)
        argv += ["--position-gains", str(here / POSITION_GAINS)]
    return argv


def summary_figures(path: Path) -> dict[str, Any]:
    """The scalar figures of a flight's summary.json under their names, each roll peak and each waypoint.

    The waypoints are numbered as fly prints them: waypoint 0 is the start (its settling time
    null, not scored), 1 the first waypoint flown to. A mission (a flight with tracking figures)
    has no roll peaks.
    """
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return {"status": "no_summary"}
    scalars = {k: v for k, v in summary.items() if isinstance(v, (int, float, str, bool)) or v is None}
    row = {k: v for k, v in scalars.items() if k not in FLATTENED}  # a list that is null has no column
    # A mission's roll setpoint is the position loop's, a new "segment" every step (5000 in 10 s):
    # its roll peaks are no figure, and would be as many columns. A mission is scored by its tracking.
    mission = summary.get("tracking_from_s") is not None
    for i, segment in enumerate([] if mission else summary.get("roll_segments") or [], start=1):
        row[f"roll_peak_{i}_deg"] = segment.get("peak_deg")
    for i, settling in enumerate(summary.get("waypoint_settling_s") or []):
        row[f"waypoint_{i}_settling_s"] = settling
    for i, error in enumerate(summary.get("waypoint_final_error_m") or []):
        row[f"waypoint_{i}_final_error_m"] = error
    # Status incomplete says that a message was lost; this column says where (only when one was).
    lost = [
        f"{who} {ledger.describe(summary[key], have)}"
        for key, who, have in (("missing", "bag", "recorded"), ("listener_missing", "listener", "received"))
        if isinstance(summary.get(key), dict) and summary[key]
    ]
    if lost:
        row["missing"] = "; ".join(lost)
    # An estimate's scores (quadsim eval's, or a sweep's eval:): a column each, under its topic.
    for topic, figures in (summary.get(SUMMARY_KEY) or {}).items():
        for name, value in (figures or {}).items():
            if isinstance(value, (int, float, str, bool)):
                row[f"{topic}.{name}"] = value
    return row


def give_back_memory() -> None:
    """Hand what the flight freed back to the system (glibc's malloc_trim), so a worker's size is its use.

    Without it the heap kept a flight's freed memory at times: in one of 100 flights the resident
    size rose 22 MB and stayed, all of it free (malloc_trim gave it back). Nothing where the C
    library has no malloc_trim.
    """
    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return
    trim(0)


def _node_id() -> str:
    """The Ray node this worker runs on; '' outside Ray (a test, a plain loop of flights).

    Asked only of a Ray that is up: ray.get_runtime_context() starts a local cluster when there
    is none (measured: 4.5 s and a dozen processes, from a soak of flights in one process).
    """
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return ""
    try:
        return str(ray.get_runtime_context().get_node_id())
    except Exception:  # noqa: BLE001 - a worker without a node id still has its row
        return ""
