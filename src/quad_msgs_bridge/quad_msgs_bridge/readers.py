"""Readers outside the process, in lockstep: what the simulator does so that they lose nothing.

A lockstep run can go far faster than real time; a reliable writer keeps its last
``depth`` messages, and overwrites the oldest whether a reader has them or not. Two
rules close that gap (docs/topics-and-lockstep.md, "Readers outside the process"):

- :class:`Settle`: before step 0, discovery of the readers already running is given
  time to finish (bounded), so that they are matched when the run starts.
- :class:`AckGate`: every ``window`` steps, the simulator waits until every reliable
  reader outside the process has acknowledged what was published, so it never runs
  more than a window ahead of one (a window is far less than a writer's depth). A
  reader that does not acknowledge within ``timeout`` is named in a warning and no
  longer waited for; once it is gone from the graph, the others are waited for again.

Both are plain schedules over small protocols: the node hands them its publishers and
the wall clock, so the rules are tested without a graph.

A reader is named by its endpoint's GUID: Fast DDS puts the low 16 bits of the process
id at bytes 4-5 of the participant's prefix (checked in the tests against a real reader),
so whether its process still runs can be read from /proc on this host (discovery is on
loopback).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol


class Acked(Protocol):
    """A publisher as the gate sees it."""

    @property
    def topic_name(self) -> str: ...

    def outside_readers(self) -> int:
        """Readers matched outside this process (the ones the gate waits for)."""
        ...

    def wait_acked(self, seconds: float) -> bool:
        """Block up to ``seconds`` until every reliable reader acknowledged everything; True if they did."""
        ...


@dataclass
class _Stalled:
    readers: int  # outside readers matched when it stalled: fewer means the stalled one has gone


@dataclass
class AckGate:
    """Every ``window`` steps, wait for the acknowledgements of reliable readers outside the process.

    ``publishers()`` is asked at each window (a node may add publishers); ``name_readers(topic)``
    says who reads a topic that stalled, for the warning given to ``warn``. ``window`` 0
    turns the gate off.
    """

    publishers: Callable[[], Sequence[Acked]]
    window: int
    timeout: float  # wall s a reader may take to acknowledge
    warn: Callable[[str], None]
    name_readers: Callable[[str], str] = lambda topic: "a reader"
    # Whether a reader of the topic is in a process that has gone (killed: DDS keeps it matched
    # until its lease runs out). Asked every ``gone_check`` s of a wait: such a topic is given
    # up at once rather than after ``timeout``.
    gone: Callable[[str], bool] = lambda topic: False
    gone_check: float = 0.1
    now: Callable[[], float] = time.monotonic
    slice_s: float = 0.005  # one blocking wait; short, so that nothing else is held for long
    seconds: float = 0.0  # wall time spent waiting
    waits: int = 0  # windows at which some reader outside was waited for
    windows: int = 0  # windows checked
    checked: float = 0.0  # wall time of every window, waits included: the gate's whole cost
    stalled: dict[str, _Stalled] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.window < 0:
            raise ValueError(f"reader window must be >= 0 steps, got {self.window}")
        if not self.timeout > 0.0:
            raise ValueError(f"reader timeout must be > 0 s, got {self.timeout}")

    def after_step(self, step: int) -> None:
        """Call after step ``step`` (1, 2, ...) was published: waits at every ``window``-th."""
        if self.window and step % self.window == 0:
            self.wait()

    def wait(self) -> None:
        """Wait for every publisher that has readers outside (not those that stalled)."""
        entered = self.now()
        waited = False
        for pub in self.publishers():
            n = pub.outside_readers()
            topic = pub.topic_name
            stalled = self.stalled.get(topic)
            if stalled is not None:
                if n >= stalled.readers:
                    continue  # the stalled reader is still matched: not waited for
                del self.stalled[topic]  # it has gone; the others are waited for again
            if n == 0:
                continue
            waited = True
            start = self.now()
            check = start + self.gone_check
            while not pub.wait_acked(self.slice_s):
                now = self.now()
                if now - start > self.timeout:
                    self._stall(topic, n, f"did not acknowledge within {self.timeout:g} s (reader_timeout)")
                    break
                if now >= check:
                    check = now + self.gone_check
                    if self.gone(topic):
                        self._stall(topic, n, f"did not acknowledge in {now - start:.2f} s: its process has gone")
                        break
            self.seconds += self.now() - start
        self.waits += waited
        self.windows += 1
        self.checked += self.now() - entered

    def _stall(self, topic: str, readers: int, why: str) -> None:
        self.stalled[topic] = _Stalled(readers=readers)
        self.warn(f"{topic}: {self.name_readers(topic)} {why}; no longer waited for on {topic}")

    def is_stalled(self, topic: str) -> bool:
        return topic in self.stalled


@dataclass
class Settle:
    """Before step 0: wait until discovery has settled, at most ``bound`` wall s from ``start``.

    Settled means: the participant is at least ``min_age`` s old (the time it takes here to
    discover the participants already running: they announce themselves every 0.5 s with
    config/dds/fastdds.xml), the graph's state has not changed for ``quiet`` s, and nothing
    is ``pending``: every topic's readers in the graph are matched by its writer, and every
    node in the graph shows its readers (discovery learns a node's name before its
    endpoints). Measured here with a CPU-bound process beside: a participant's topic
    readers came up to 1.15 s after it, and up to 0.32 s after its other endpoints.
    ``bound`` 0 means no wait at all.
    """

    born: float  # when this process's participant came up (wall, monotonic), or later
    start: float
    bound: float
    min_age: float = 1.0
    quiet: float = 0.3
    _state: Hashable = None
    _since: float = 0.0

    def __post_init__(self) -> None:
        self._since = self.start

    def update(self, state: Hashable, pending: Sequence[str], now: float) -> bool:
        """True when the run may start: settled, or out of time (then ``timed_out`` says so)."""
        if state != self._state:
            self._state, self._since = state, now
        if self.timed_out(now):
            return True
        return now - self.born >= self.min_age and now - self._since >= self.quiet and not pending

    def timed_out(self, now: float) -> bool:
        return now - self.start >= self.bound


_BORN: weakref.WeakKeyDictionary[object, float] = weakref.WeakKeyDictionary()


def note_birth(context: object, now: float | None = None) -> None:
    """Remember when ``context``'s first node (and with it its DDS participant) was made; later calls keep it."""
    if context not in _BORN:
        _BORN[context] = time.monotonic() if now is None else now


def born(context: object, default: float) -> float:
    """When ``context``'s participant came up (note_birth), else ``default``."""
    return _BORN.get(context, default)


# -- who a reader is -------------------------------------------------------------------


def guid_pid16(gid: bytes) -> int:
    """The low 16 bits of the process id in a Fast DDS endpoint GUID."""
    if len(gid) < 12:
        raise ValueError(f"an endpoint GUID has at least 12 bytes of prefix, got {len(gid)}")
    return int.from_bytes(gid[4:6], "little")


def participant_of(gid: bytes) -> bytes:
    """The participant part of an endpoint GUID (its first 12 bytes): one per rclpy context."""
    return bytes(gid[:12])


def process_state(pid16: int, proc: Path = Path("/proc")) -> str:
    """What became of the process(es) whose pid ends in ``pid16``: 'gone', 'stopped' or 'running'."""
    states = []
    try:
        entries = list(proc.iterdir())
    except OSError:
        return "unknown"
    for entry in entries:
        if not entry.name.isdigit() or int(entry.name) & 0xFFFF != pid16:
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        # "pid (comm) S ...": the state follows the last ')', since comm may hold spaces or ')'.
        rest = stat[stat.rfind(")") + 1 :].split()
        if rest:
            states.append(rest[0])
    if not states:
        return "gone"
    if all(s in ("T", "t") for s in states):
        return "stopped"
    if all(s in ("Z", "X") for s in states):
        return "gone"
    return "running"


def pid_is_16_bits(proc: Path = Path("/proc")) -> bool:
    """Whether every process id fits in 16 bits here, so a GUID's pid bits are the whole pid."""
    try:
        return int((proc / "sys" / "kernel" / "pid_max").read_text()) <= 0x10000
    except (OSError, ValueError):
        return False


@dataclass(frozen=True)
class Reader:
    node: str  # fully qualified node name
    pid16: int
    state: str  # process_state's word
    whole_pid: bool = True  # pid16 is the whole process id (pid_is_16_bits)

    def describe(self) -> str:
        pid = f"pid {self.pid16}" if self.whole_pid else f"pid = {self.pid16} mod 65536"
        return f"{self.node} ({pid}, {self.state})"


def describe_readers(readers: Sequence[Reader]) -> str:
    """One line: the readers that stalled first (their process gone or stopped), or all of them."""
    if not readers:
        return "a reader outside the process"
    suspects = [r for r in readers if r.state in ("gone", "stopped")] or list(readers)
    word = "reader" if len(suspects) == 1 else "readers"
    return f"outside {word} " + ", ".join(r.describe() for r in suspects)
