"""For the quadsim graph-tool tests: a free-running sim_node and a runner for CLI processes.

Every process is started in its own session and stopped by its pid in a
finally, pass or fail. Timeouts here are hang guards, never pass criteria.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
SIM_ARGS = [
    "run",
    "quad_sim",
    "sim_node",
    "--ros-args",
    "-p",
    "lockstep:=false",
    "-p",
    "real_time_factor:=1.0",
    "-p",
    "initial_position:=[0.0, 0.0, 1.0]",
    "-p",
    "initial_rotor_speed:=411.64",
]


def stop(process: subprocess.Popen[bytes], *, grace: float = 5.0) -> None:
    """SIGINT, then SIGKILL, to this one pid."""
    if process.poll() is not None:
        return
    try:
        os.kill(process.pid, signal.SIGINT)
        process.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=grace)
    except ProcessLookupError:
        pass


@contextmanager
def running_sim(log: Path, env: Mapping[str, str] | None = None) -> Iterator[subprocess.Popen[bytes]]:
    with log.open("wb") as out:
        process = subprocess.Popen(
            [QUADSIM, *SIM_ARGS],
            stdout=out,
            stderr=subprocess.STDOUT,
            env=dict(os.environ if env is None else env),
            start_new_session=True,
        )
        try:
            yield process
        finally:
            stop(process)


@dataclass
class Result:
    code: int
    stdout: str
    stderr: str


def quadsim(*args: str, env: Mapping[str, str] | None = None, guard: float = 120.0) -> Result:
    """Run ``quadsim ARGS`` to its end; killed by pid if it outlives the hang guard or the test fails."""
    process = subprocess.Popen(
        [QUADSIM, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=dict(os.environ if env is None else env),
        start_new_session=True,
    )
    try:
        out, err = process.communicate(timeout=guard)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
    return Result(process.returncode, out.decode(errors="replace"), err.decode(errors="replace"))
