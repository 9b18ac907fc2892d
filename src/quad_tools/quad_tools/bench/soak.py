"""Long campaigns stay flat (issue 21 item 4): a process's threads, descriptors and memory over many flights.

A campaign worker flies flight after flight in its own process (campaign/flights.py). ``soak``
flies short flights the same way, one after the other in this process, and samples the process
after each one: its threads (/proc/self/task), its open file descriptors (/proc/self/fd) and its
resident memory (VmRSS). The growth per flight is the slope from a later flight on: the first
flights load libraries and fill caches once.

Before the fix each flight left its PyBullet world open: 35 MB of native memory a flight, 3.5 GB
over 100 flights. Threads and descriptors were flat already (fly shuts its executor down since
the campaign fix). What is left, about 0.05 MB a flight, is in rclpy and Fast DDS.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

FLIGHT_S = 0.1  # sim s of each soak flight: long enough for every node to answer, short for 100 flights
# quadsim bench's soak: about a minute on two cores (each flight 2.3 s of wall time, most of it
# discovery's settle and the wait for the last messages), the growth taken from flight 5 on.
BENCH_FLIGHTS = 25
BENCH_SINCE = 5


@dataclass(frozen=True)
class Sample:
    """The process after one flight."""

    threads: int
    fds: int
    rss_mb: float


def sample(proc: Path = Path("/proc/self")) -> Sample:
    """This process now: its threads, its open descriptors (the one listing them aside) and VmRSS."""
    threads = len(os.listdir(proc / "task"))
    fds = len(os.listdir(proc / "fd")) - 1  # os.listdir holds one open while it reads the directory
    rss_kb = 0
    for line in (proc / "status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            rss_kb = int(line.split()[1])
    return Sample(threads, fds, rss_kb / 1024)


@dataclass
class Soak:
    """Every flight's sample and status, in order (flight 1 first)."""

    samples: list[Sample] = field(default_factory=list)
    statuses: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    flight_s: float = FLIGHT_S
    date: str = ""

    def at(self, flight: int) -> Sample:
        """The sample after flight ``flight`` (1-based)."""
        return self.samples[flight - 1]

    def growth(self, since: int) -> dict[str, float]:
        """Per flight, from after flight ``since`` to after the last: threads, fds and RSS (MB)."""
        first, last = self.at(since), self.samples[-1]
        n = max(len(self.samples) - since, 1)
        return {
            "threads": (last.threads - first.threads) / n,
            "fds": (last.fds - first.fds) / n,
            "rss_mb": (last.rss_mb - first.rss_mb) / n,
        }

    def worst(self, since: int) -> dict[str, float]:
        """The most any later flight was above flight ``since``: threads, fds and RSS (MB)."""
        first = self.at(since)
        later = self.samples[since:] or [first]
        return {
            "threads": max(s.threads for s in later) - first.threads,
            "fds": max(s.fds for s in later) - first.fds,
            "rss_mb": max(s.rss_mb for s in later) - first.rss_mb,
        }

    def report(self, since: int) -> dict[str, Any]:
        """What ``quadsim bench`` keeps: the absolute figures, the growth per flight and the worst."""
        return {
            "date": self.date,
            "flights": len(self.samples),
            "flight_s": self.flight_s,
            "since": since,
            "wall_s": self.wall_s,
            "ok": sum(s == "ok" for s in self.statuses),
            "first": asdict(self.samples[0]),
            "at_since": asdict(self.at(since)),
            "last": asdict(self.samples[-1]),
            "growth_per_flight": self.growth(since),
            "worst_above_since": self.worst(since),
        }


def soak(
    flights: int,
    out: Path,
    *,
    flight_s: float = FLIGHT_S,
    record: bool = True,
    log: Path | None = None,
    say: Callable[[str], None] | None = None,
) -> Soak:
    """Fly ``flights`` flights of the paper's test in this process, as a campaign worker does.

    Each is campaign.flights.fly_point (its own domain, its gains file, ``quadsim fly``'s plan,
    composed and lockstep; a bag when ``record``), into ``out``; its directory is removed once
    its summary is read, so the disk stays flat too. ``log``: the flights' own output (the nodes'
    log lines, fly's summary lines) goes there instead of this process's stdout and stderr.
    """
    from quad_tools.campaign.flights import fly_point
    from quad_tools.campaign.spec import Sweep

    if flights < 1:
        raise ValueError(f"a soak flies at least one flight, got {flights}")
    sweep = Sweep(scenario="paper", duration=flight_s, fly={}, grid={}, seeds=list(range(flights)), record=record)
    result = Soak(flight_s=flight_s, date=f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC")
    domain = os.environ.get("ROS_DOMAIN_ID")
    start = time.monotonic()
    try:
        for point in sweep.points():
            with _output_to(log):
                row = fly_point(sweep, point, out)
            shutil.rmtree(out / point.name, ignore_errors=True)
            result.statuses.append(str(row.get("status")))
            result.samples.append(sample())
            if say is not None and (point.index + 1) % 10 == 0:
                s = result.samples[-1]
                say(f"  soak: {point.index + 1} flights: {s.threads} threads, {s.fds} fds, {s.rss_mb:.1f} MB")
    finally:
        # fly_point moves the process to each flight's domain: back to the caller's.
        if domain is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = domain
    result.wall_s = time.monotonic() - start
    return result


@contextlib.contextmanager
def _output_to(log: Path | None) -> Iterator[None]:
    """stdout and stderr, the descriptors themselves (the nodes log from C), appended to ``log``."""
    if log is None:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = (os.dup(1), os.dup(2))
    try:
        with log.open("ab") as f:
            os.dup2(f.fileno(), 1)
            os.dup2(f.fileno(), 2)
            try:
                yield
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


def measure(
    flights: int = BENCH_FLIGHTS, *, since: int = BENCH_SINCE, say: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """``quadsim bench``'s soak: ``flights`` flights in a temporary directory (their output in its log,
    not on the terminal), reported from flight ``since`` on (Soak.report)."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="quadsim-soak-") as tmp:
        result = soak(flights, Path(tmp) / "flights", log=Path(tmp) / "flights.log", say=say)
    return result.report(min(since, flights))
