"""``quadsim sweep SPEC.yaml``: fly a grid of controller gains (and seeds) on Ray; one row per flight."""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
from collections.abc import Mapping, Sequence
from datetime import datetime
from pathlib import Path

from quad_controller.scenario import load_scenario
from quad_msgs_bridge import contract
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_sim.physics.scenery import load_scenery
from quad_tools.campaign.flights import POSITION_GAINS
from quad_tools.campaign.gains import write_position_gains
from quad_tools.campaign.runner import RESULTS, run_sweep
from quad_tools.campaign.sensors import SENSORS, write_camera_suite
from quad_tools.campaign.spec import CAMERA_NAMES, POSITION_NAMES, Sweep, load_sweep
from quad_tools.errors import CliError
from quad_tools.flight import missions
from quad_tools.flight.options import add_arguments as add_fly_arguments

FUSED = contract.ESTIMATE_ODOM.name  # fusion_node's output, when a flight closes its loop on an estimate
HELP = (
    "fly a grid of controller gains, camera settings and seeds over the node graph on Ray; "
    "results.csv, one row per flight"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC", help="sweep file: scenario, grid of gains, seeds (docs/campaigns.md)")
    add_ray_arguments(parser, verb="sweep", unit="flights")
    parser.add_argument("--resume", action="store_true", help="fly only the flights not yet in DIR/results.csv")


def add_ray_arguments(parser: argparse.ArgumentParser, *, verb: str, unit: str) -> None:
    """--workers, --address and --out: where a campaign's flights run and where its results go."""
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, metavar="N", help=f"{unit} at once (default: the cores)"
    )
    parser.add_argument("--address", default=None, help="join the Ray cluster at ADDR (default: start one here)")
    parser.add_argument("--out", type=Path, default=None, help=f"campaign directory (default: runs/{verb}-<time>)")


def fly_option_names() -> list[str]:
    """The fly verb's options by argparse dest: what a SPEC's fly: block may set."""
    parser = argparse.ArgumentParser()
    add_fly_arguments(parser)
    return [a.dest for a in parser._actions if a.option_strings and a.dest != "help"]


def check_flight(sweep: Sweep, *, gains: Mapping[str, Sequence[float]] | None = None, key: str = "grid") -> None:
    """Everything a flight will need, checked once before any starts: options, scenario, files.

    ``gains`` are the values the flights will take (default: the grid's), under the SPEC's ``key``.
    """
    parser = argparse.ArgumentParser(prog="quadsim fly", add_help=False)
    add_fly_arguments(parser)
    first = sweep.points()[0]
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            args = parser.parse_args(sweep.fly_argv(first))
    except SystemExit:
        raise CliError(f"{sweep.source}: fly: {err.getvalue().strip().splitlines()[-1]}") from None
    try:
        scenario = load_scenario(resolve("scenarios", args.scenario))
        resolve("sensors", args.sensors)
        resolve("aero", args.aero)
        load_scenery(resolve("worlds", args.world))
    except ConfigError as exc:
        raise CliError(f"{sweep.source}: {exc}") from None
    values = sweep.grid if gains is None else gains
    position = {name: list(v) for name, v in values.items() if name in POSITION_NAMES}
    if position:
        if not scenario.is_mission and not args.waypoints:
            raise CliError(
                f"{sweep.source}: {key}: {next(iter(position))}: the position loop flies a mission, and "
                f"{args.scenario!r} flies setpoints (fly a trajectory such as circle, or fly: {{waypoints: FILE}})"
            )
        _check_position_gains(sweep.source, key, args, position)
    _check_camera(sweep, args, {name: list(v) for name, v in values.items() if name in CAMERA_NAMES})
    _check_eval(sweep, args)


def _check_camera(sweep: Sweep, args: argparse.Namespace, values: dict[str, list[float]]) -> None:
    """Every camera value of the grid one the sensors loader takes, on a suite that has a camera."""
    if not values:
        return
    with tempfile.TemporaryDirectory() as tmp:
        for name, some in values.items():
            for value in some:
                try:
                    write_camera_suite(Path(tmp) / SENSORS, args.sensors, {name: value})
                except CliError as exc:
                    hint = "" if args.sensors != "ideal" else " (set fly: {sensors: camera})"
                    raise CliError(f"{sweep.source}: grid: {name}: {exc}{hint}") from None


def _check_eval(sweep: Sweep, args: argparse.Namespace) -> None:
    """A scored estimate is a lone vehicle's, and a bundled estimator's topic needs that estimator flying."""
    if not sweep.eval:
        return
    if args.vehicles > 1:
        raise CliError(
            f"{sweep.source}: eval: scores a lone vehicle's estimate, and fly: sets vehicles {args.vehicles}"
        )
    flying = str(args.position_source).strip("/")
    for scoring in sweep.eval:
        if scoring.estimate == FUSED and flying == missions.GROUND_TRUTH:
            raise CliError(
                f"{sweep.source}: eval: {FUSED}: fusion_node runs in a flight that closes its loop on an "
                "estimate (fly: {position_source: vo}, for one)"
            )
        for name, (topic, (node, _, _)) in missions.ESTIMATORS.items():
            if scoring.estimate == topic and flying not in (name, topic):
                raise CliError(
                    f"{sweep.source}: eval: {topic}: no flight publishes it; {node} runs in a flight "
                    f"that closes its loop on it (fly: {{position_source: {name}}})"
                )


def _check_position_gains(source: str, key: str, args: argparse.Namespace, values: dict[str, list[float]]) -> None:
    """Each position.* value one the loader takes, and the mission flyable with the least max_speed and max_tilt."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / POSITION_GAINS
        for name, some in values.items():
            for value in some:
                try:
                    write_position_gains(path, {name: value})
                except CliError as exc:
                    raise CliError(f"{source}: {key}: {str(exc).removeprefix(f'{path}: ')}") from None
        # The reference must stay within the position loop's limits: the lowest of each is the test.
        least = {n: min(v) for n, v in values.items() if n in ("position.max_speed", "position.max_tilt")}
        write_position_gains(path, least)
        args.position_gains = str(path)
        try:
            missions.mission_from_args(args)
        except (CliError, ConfigError) as exc:
            which = ", ".join(f"{n} {v:g}" for n, v in least.items())
            raise CliError(f"{source}: {key}: {which + ': ' if which else ''}{exc}") from None


def main(args: argparse.Namespace) -> int:
    if args.workers < 1:
        raise CliError(f"--workers must be >= 1, got {args.workers}")
    sweep = load_sweep(args.spec, fly_options=fly_option_names())
    check_flight(sweep)
    out = args.out or Path("runs") / f"sweep-{datetime.now():%Y%m%d-%H%M%S}"
    rows = run_sweep(sweep, out=out, workers=args.workers, address=args.address, resume=args.resume)
    bad = sum(1 for row in rows if row.get("status") != "ok")
    print(f"{len(rows)} flights, {bad} not ok: {out / RESULTS}")
    return 0
