"""A sweep on Ray: every flight a task, results written as they come, Ctrl-C and --resume safe.

Ray is the engine (not a pool of our own): ``ray.init()`` starts an embedded cluster of this
machine, ``address`` joins an existing one. A task is retried when its worker process dies
(max_retries); a flight that fails in the graph is a row with its status, not a retry. An
embedded cluster is kept on loopback like everything else the project starts (Ray would
otherwise bind its services to the host's address), and Ray's usage statistics stay off.
"""

from __future__ import annotations

import csv
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from quad_tools.errors import CliError

from .flights import FLIGHTS_PER_WORKER, fly_point
from .progress import Progress, end_line, terminal_say
from .spec import Point, Sweep

RESULTS = "results.csv"
RETRIES = 2  # a worker killed mid-flight: the flight is flown again, up to this many times
FIRST_COLUMNS = ("flight", "index", "seed", "status", "exit_code", "attempts", "wall_time_s", "node", "worker_pid")


def read_results(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def write_results(
    path: Path, rows: Sequence[dict[str, Any]], grid: Sequence[str], *, first: Sequence[str] = FIRST_COLUMNS
) -> None:
    """Every row so far, in index order, with the union of their columns (grid values after the first two)."""
    seen: dict[str, None] = dict.fromkeys([*first[:2], *grid, *first[2:]])
    for row in rows:
        seen.update(dict.fromkeys(row))
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(seen), restval="")
        writer.writeheader()
        writer.writerows(sorted(rows, key=lambda r: int(r["index"])))
    tmp.replace(path)  # a Ctrl-C never leaves half a file


def start_ray(workers: int, address: str | None) -> Any:
    """ray, initialised: an embedded cluster of ``workers`` CPUs on loopback, or the one at ``address``."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address is None:
        # Ray's own switch for "no cluster": every service on the loopback address.
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    import ray

    if address is None:
        # "local": a new cluster of our own even when one runs on this machine already (plain
        # ray.init() would join that one, with its CPUs and its other users).
        ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)
    return ray


def run_sweep(
    sweep: Sweep,
    *,
    out: Path,
    workers: int,
    address: str | None = None,
    resume: bool = False,
    say: Callable[[str], None] = lambda line: print(line, file=sys.stderr, flush=True),
    progress: Callable[[str], None] = terminal_say,
) -> list[dict[str, Any]]:
    """Fly every point of ``sweep`` not yet in out/results.csv; the rows of the whole sweep."""
    out.mkdir(parents=True, exist_ok=True)
    results = out / RESULTS
    earlier: list[dict[str, Any]] = list(read_results(results))
    if earlier and not resume:
        raise CliError(f"{results} holds {len(earlier)} flights already: --resume to fly the rest, or another --out")
    done = {row["flight"] for row in earlier}
    todo = [p for p in sweep.points() if p.name not in done]
    grid = list(sweep.grid)
    rows = earlier
    if not todo:
        say(f"every one of the {len(rows)} flights is in {results} already")
        return rows
    ray = start_ray(workers, address)
    pending: dict[Any, Point] = {}
    try:
        task = ray.remote(num_cpus=1, max_retries=RETRIES, max_calls=FLIGHTS_PER_WORKER)(fly_point)
        pending = {task.remote(sweep, p, out): p for p in todo}
        say(f"sweep: {len(todo)} flights on {workers if address is None else 'the cluster at ' + address}")
        bar = Progress(len(todo))
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=1.0)
            for ref in ready:
                point = pending.pop(ref)
                try:
                    row = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - a task that failed every retry is a row too
                    row = {"flight": point.name, "index": point.index, **point.gains, "seed": point.seed}
                    row |= {"status": "worker_failed", "error": f"{type(exc).__name__}: {exc}"[:300]}
                rows.append(row)
                write_results(results, rows, grid)
                bar.finished(ok=row.get("status") == "ok")
                progress(bar.line())
        end_line(progress)
    except KeyboardInterrupt:
        end_line(progress)
        for ref in pending:
            ray.cancel(ref, force=True)
        write_results(results, rows, grid)
        raise
    finally:
        ray.shutdown()
    return rows
