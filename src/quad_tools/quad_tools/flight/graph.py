"""Start, watch and stop the node processes of one run (our stand-in for ros2 launch).

Each node runs as its own process in its own session, so a Ctrl-C reaches only
this script, which then stops the nodes in order and by process id. Each node
also gets this script's pid in QUADSIM_PARENT_PID and ends itself when that
parent is gone (quad_msgs_bridge.runtime), so even a SIGKILL of this script
leaves no orphans.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from quad_msgs_bridge.runtime import PARENT_PID_VAR, localhost_default


@dataclass(frozen=True)
class NodeSpec:
    name: str
    module: str  # python -m target; the same code that lib/<package>/<name> runs
    parameters: Mapping[str, object] = field(default_factory=dict)
    node_class: str = ""  # the Node subclass in module, for running it in-process (fly --composed)
    namespace: str = ""  # e.g. quad1 for a vehicle's own nodes; its topics resolve under it
    remappings: tuple[tuple[str, str], ...] = ()  # topic remapping rules (from, to), as ros2 run -r takes them

    @property
    def key(self) -> str:
        """The node's name under its namespace (quad1/pid_node): unique within a graph."""
        return f"{self.namespace}/{self.name}" if self.namespace else self.name

    def remaps(self) -> list[str]:
        """The --ros-args remapping rules that name the node and place it in its namespace."""
        rules = ["-r", f"__node:={self.name}"]
        rules += ["-r", f"__ns:=/{self.namespace}"] if self.namespace else []
        for source, target in self.remappings:
            rules += ["-r", f"{source}:={target}"]
        return rules


def ros_value(value: object) -> str:
    """A parameter value in the YAML form that --ros-args -p takes."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(ros_value(v) for v in value) + "]"
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def node_command(spec: NodeSpec) -> list[str]:
    cmd = [sys.executable, "-m", spec.module, "--ros-args", *spec.remaps()]
    for key, value in spec.parameters.items():
        cmd += ["-p", f"{key}:={ros_value(value)}"]
    return cmd


def graph_env(base: Mapping[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ if base is None else base)
    localhost_default(env)
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    env[PARENT_PID_VAR] = str(os.getpid())
    return env


def peak_rss_kb(pid: int) -> int | None:
    """VmHWM of a process from /proc, kB; None if it is gone (or this is not Linux)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return None


@dataclass
class Running:
    spec: NodeSpec
    process: subprocess.Popen[bytes]
    log_path: Path
    log: IO[bytes]

    def tail(self, lines: int = 15) -> str:
        if not self.log.closed:  # closed once the graph has stopped
            self.log.flush()
        text = self.log_path.read_text(errors="replace").splitlines()
        return "\n".join(text[-lines:])


class Graph:
    """The processes of one run; a context manager that always stops them."""

    def __init__(self, specs: Sequence[NodeSpec], *, log_dir: Path, env: Mapping[str, str] | None = None) -> None:
        self.specs = list(specs)
        self.log_dir = log_dir
        self.env = graph_env(env)
        self.running: list[Running] = []
        self.peak_kb: dict[str, int] = {}  # see sample_memory
        self.stop_seconds: dict[str, float] = {}  # each node stop() ended: wall s from its first signal to its exit

    def __enter__(self) -> Graph:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        try:
            for spec in self.specs:
                path = self.log_dir / f"{spec.key.replace('/', '.')}.log"
                log = path.open("wb")
                try:
                    proc = subprocess.Popen(
                        node_command(spec), stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True
                    )
                except BaseException:
                    log.close()
                    raise
                self.running.append(Running(spec, proc, path, log))
        except BaseException:
            # __exit__ does not run when __enter__ raises: stop the nodes already started.
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def exited(self) -> list[Running]:
        return [r for r in self.running if r.process.poll() is not None]

    def get(self, key: str) -> Running:
        """The node called ``key`` (NodeSpec.key: quad1/pid_node under a namespace)."""
        return next(r for r in self.running if r.spec.key == key)

    def sample_memory(self) -> None:
        """Note each live node's peak resident memory (the kernel's VmHWM) while it still runs."""
        for r in self.running:
            kb = peak_rss_kb(r.process.pid) if r.process.poll() is None else None
            if kb is not None:
                self.peak_kb[r.spec.key] = max(kb, self.peak_kb.get(r.spec.key, 0))

    def exit_codes(self) -> dict[str, int | None]:
        """Each node's exit code (negative: the signal that ended it), None while it runs."""
        return {r.spec.key: r.process.poll() for r in self.running}

    def stop(self, *, grace: float = 5.0) -> None:
        """SIGINT (the node shuts down cleanly), then SIGTERM, then SIGKILL; our own pids only.

        A Ctrl-C while stopping skips to the next signal instead of leaving
        processes behind; it is raised again once every process has ended.
        """
        interrupted = False
        first = time.monotonic()
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            alive = [r for r in self.running if r.process.poll() is None]
            if not alive:
                break
            for r in alive:
                try:
                    r.process.send_signal(sig)
                    # A stopped (SIGSTOP) process acts on nothing but SIGKILL until continued.
                    r.process.send_signal(signal.SIGCONT)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            try:
                # Polled, not waited for one by one: each node's own time to exit is noted.
                while alive:
                    now = time.monotonic()
                    for r in [r for r in alive if r.process.poll() is not None]:
                        self.stop_seconds[r.spec.key] = now - first
                        alive.remove(r)
                    if not alive or now >= deadline:
                        break
                    time.sleep(0.01)
            except KeyboardInterrupt:
                interrupted = True
        for r in self.running:
            r.log.close()
        if interrupted:
            raise KeyboardInterrupt
