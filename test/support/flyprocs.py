"""For the fault tests: a ``quadsim fly`` run whose every process carries a tag, found later from /proc.

The tag (an environment variable every child inherits) finds the node
processes of one run even after fly has gone, which a parent-pid walk cannot:
an orphan's parent is no longer fly. Only processes this test started carry it.
"""

from __future__ import annotations

import ast
import json
import os
import signal
import subprocess
import sys
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
TAG_VAR = "QUADSIM_TEST_TAG"


def tagged(tag: str) -> dict[int, str]:
    """Live (not zombie) processes carrying ``tag``: pid -> command line."""
    found: dict[int, str] = {}
    needle = f"{TAG_VAR}={tag}".encode()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if needle not in (entry / "environ").read_bytes().split(b"\0"):
                continue
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if state != "Z":
            found[int(entry.name)] = cmdline
    return found


@dataclass
class FlyRun:
    out: Path
    args: tuple[str, ...]
    tag: str = field(default_factory=lambda: uuid.uuid4().hex)
    process: subprocess.Popen[str] | None = None
    stdout: str = ""
    stderr: str = ""

    def start(self) -> FlyRun:
        env = {**os.environ, TAG_VAR: self.tag}
        self.process = subprocess.Popen(
            [QUADSIM, "fly", "--out", str(self.out), "--quiet", *self.args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            env=env,
        )
        return self

    @property
    def proc(self) -> subprocess.Popen[str]:
        assert self.process is not None, "not started"
        return self.process

    def node_pid(self, module: str) -> int | None:
        """The pid of the node process running ``python -m module``, or None."""
        return next((pid for pid, cmd in tagged(self.tag).items() if f"-m {module} " in cmd), None)

    def sim_log(self) -> str:
        path = self.out / "logs" / "sim_node.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def wait(self, timeout: float) -> int:
        self.stdout, self.stderr = self.proc.communicate(timeout=timeout)
        return self.proc.returncode

    def summary(self) -> dict[str, Any]:
        data: dict[str, Any] = json.loads((self.out / "summary.json").read_text())
        return data

    def published(self) -> dict[str, int]:
        """The simulator's own account of what it published (its last 'published' log line)."""
        lines = [line for line in self.sim_log().splitlines() if "published {" in line]
        assert lines, self.sim_log()
        counts = ast.literal_eval(lines[-1].split("published ", 1)[1])  # a dict literal; never eval
        return {("/" + k.lstrip("/")): int(v) for k, v in counts.items()}

    def kill_all(self) -> None:
        """Whatever of this run is still alive: by pid, fly first, then its tagged nodes."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.communicate()
        for pid in tagged(self.tag):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
