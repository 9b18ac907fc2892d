"""What the promise to readers outside the process costs (``quadsim bench``, its readers section).

Four flights of the paper's test per repeat, in the default layout, back to back:

- ``gate off``: ``--reader-window 0 --discovery-settle 0``, the flight as before the promise;
- ``gate on``: ``--discovery-settle 0``, the acknowledgement gate on with no reader outside
  (its cost then is a matched-count query per publisher every window: it should be nil);
- ``settle``: the defaults, no reader outside: the start-up that discovery's settle adds;
- ``outside reader``: the defaults with a user's logger running in another process before
  the flight (reliable, keep-all, on /odom, /clock and /tf, taking every message): what
  waiting for its acknowledgements costs.

The ratios are within one repeat (the same machine, minutes apart); the report gives medians.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
WAITED = re.compile(
    r"readers outside: discovery settled in ([0-9.]+) s; waited for acknowledgements at (\d+) windows "
    r"of (\d+) steps, ([0-9.]+) s in all; the gate's (\d+) windows took ([0-9.]+) ms"
)
CASES = ("gate off", "gate on", "settle", "outside reader")


@dataclass(frozen=True)
class ReaderFlight:
    us_per_step: float  # wall time from the first to the last /clock, per step
    startup_time: float  # s from fly's start to the first step
    settle_s: float  # the simulator's own account: discovery's settle
    windows: int  # windows at which a reader outside was waited for
    waited_s: float  # wall time spent waiting for acknowledgements
    gate_us_per_step: float  # the gate's whole wall time (its checks and waits), per step


def _fly(extra: Sequence[str], *, duration: float, env: dict[str, str]) -> ReaderFlight:
    with tempfile.TemporaryDirectory(prefix="quadsim-bench-readers-") as tmp:
        out = Path(tmp) / "run"
        args = [QUADSIM, "fly", "--duration", f"{duration:g}", "--out", str(out), "--no-plot", "--quiet", *extra]
        proc = subprocess.run(args, capture_output=True, text=True, env=env, timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(args)} exited with {proc.returncode}:\n{proc.stderr[-2000:]}")
        summary = json.loads((out / "summary.json").read_text())
    found = WAITED.search(proc.stderr)
    settle, windows, waited, gate_ms = (
        (float(found[1]), int(found[2]), float(found[4]), float(found[6])) if found else (0.0, 0, 0.0, 0.0)
    )
    steps = max(int(summary["steps"]) - 1, 1)
    return ReaderFlight(
        us_per_step=float(summary["wall_time"]) / steps * 1e6,
        startup_time=float(summary.get("startup_time") or 0.0),
        settle_s=settle,
        windows=windows,
        waited_s=waited,
        gate_us_per_step=gate_ms * 1e3 / steps,
    )


LOGGER = """
import rclpy
from nav_msgs.msg import Odometry
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from quad_msgs_bridge.runtime import localhost_default
localhost_default()
rclpy.init()
node = rclpy.create_node("bench_logger")
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
got = [0]
for topic, kind in (("/odom", Odometry), ("/clock", Clock), ("/tf", TFMessage)):
    node.create_subscription(kind, topic, lambda msg: got.__setitem__(0, got[0] + 1), qos)
try:
    rclpy.spin(node)
except Exception:
    pass
"""


def _logger(env: dict[str, str]) -> subprocess.Popen[bytes]:
    """A user's reader in a process of its own, started before the flight; given time to come up."""
    logger = subprocess.Popen([sys.executable, "-c", LOGGER], stdout=subprocess.DEVNULL, env=env)
    time.sleep(3.0)  # its imports and its node; discovery of it is the settle's job
    return logger


def reader_costs(*, duration: float, repeat: int = 0) -> dict[str, ReaderFlight]:
    """One repeat: each case once, the outside reader stopped by its pid afterwards.

    The gate off and on swap places from one repeat to the next: a few per cent between two
    flights in a row is the machine, and should not read as the gate's cost."""
    env = dict(os.environ)
    pair = {
        "gate off": ("--reader-window", "0", "--discovery-settle", "0"),
        "gate on": ("--discovery-settle", "0"),
    }
    order = list(pair) if repeat % 2 == 0 else list(reversed(pair))
    flights = {case: _fly(pair[case], duration=duration, env=env) for case in order}
    flights["settle"] = _fly((), duration=duration, env=env)
    logger = _logger(env)
    try:
        flights["outside reader"] = _fly((), duration=duration, env=env)
    finally:
        logger.kill()
        logger.wait()
    return flights
