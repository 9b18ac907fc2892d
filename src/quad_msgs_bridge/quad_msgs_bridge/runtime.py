"""The one way every node of the project starts, spins and stops.

Nodes stay thin: they build their core objects in the constructor (refusing to
start on a bad config) and this module owns rclpy's life cycle, the executor,
the loopback default for DDS discovery and the mapping of errors to exit codes.
"""

from __future__ import annotations

import enum
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, MutableMapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import rclpy
import rclpy.logging
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from . import readers
from .errors import BridgeError, ConfigError
from .paths import config_dir

DISCOVERY_VAR = "ROS_AUTOMATIC_DISCOVERY_RANGE"
# Set by quadsim fly (cli/graph.py) to its own pid: a node whose parent is gone ends itself.
PARENT_PID_VAR = "QUADSIM_PARENT_PID"
PROFILES_VAR = "FASTRTPS_DEFAULT_PROFILES_FILE"

# Exit codes shared by nodes and the CLI.
EXIT_OK = 0
EXIT_ERROR = 1
EXIT_CONFIG = 2
EXIT_LOCKSTEP_TIMEOUT = 3
EXIT_VEHICLE_EVENT = 4  # the run ended on a crash or flip (the simulator's end_on)
EXIT_STARTUP = 5  # the run could not start: a reader it waits for never appeared


def localhost_default(env: MutableMapping[str, str] = os.environ) -> None:
    """Keep DDS discovery on loopback unless the user chose a range (docs/design.md pitfall 10).

    The deprecated ROS_LOCALHOST_ONLY is dropped when we set the new variable:
    set beside it, rcl warns and lets the old one win. Also points Fast DDS at
    the project's profile (config/dds/fastdds.xml: short discovery leases), unless
    the user chose a profile file.
    """
    if DISCOVERY_VAR not in env:
        env[DISCOVERY_VAR] = "LOCALHOST"
        env.pop("ROS_LOCALHOST_ONLY", None)
    if PROFILES_VAR not in env:
        try:
            profile = config_dir() / "dds" / "fastdds.xml"
        except ConfigError:
            return
        if profile.is_file():
            env[PROFILES_VAR] = str(profile)


class RunFailed(BridgeError):
    """A node ended its run on purpose with a non-zero exit code and a message."""

    def __init__(self, message: str, code: int = EXIT_ERROR) -> None:
        super().__init__(message)
        self.code = code


class Runnable(Protocol):
    """A node that drives its own loop (the simulator) instead of plain spinning.

    It returns soon after ``stop`` is set (Ctrl-C), at a point of its choosing:
    never in the middle of a step.
    """

    def run(self, executor: rclpy.executors.Executor, stop: threading.Event) -> None: ...


class ExecutorKind(enum.Enum):
    EVENTS = "events"
    SINGLE_THREADED = "single"


def make_executor(kind: ExecutorKind = ExecutorKind.EVENTS) -> rclpy.executors.Executor:
    """The nodes of the lockstep chain use EventsExecutor, driven with spin_once.

    It costs about a third less per message than the SingleThreadedExecutor here
    (docs/design.md pitfall 9). Observers (the fly monitor, tests) use the
    SingleThreadedExecutor: measured here, an EventsExecutor in the observing
    process received nothing of the first ~3 s of a run, while the
    SingleThreadedExecutor received every message. In the chain a missed
    message is harmless, the simulator re-sends the step.
    """
    if kind is ExecutorKind.SINGLE_THREADED:
        return rclpy.executors.SingleThreadedExecutor()
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


def spin_until_stopped(executor: rclpy.executors.Executor, stop: threading.Event) -> None:
    while rclpy.ok() and not stop.is_set():
        executor.spin_once(timeout_sec=0.1)


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Init rclpy, build the node, spin (or run) it, and always clean up; return an exit code.

    Ctrl-C (SIGINT) sets a flag that the loop checks between steps, instead of
    rclpy's handler, which would shut the context down at once, or Python's
    KeyboardInterrupt, which can land between a publish and its bookkeeping.
    With the context still up, the node then waits for its readers to
    acknowledge what it published last, so a recorder keeps every message up to
    the interrupt. A second Ctrl-C leaves at once.
    """
    localhost_default()
    stop = threading.Event()

    def on_sigint(signum: int, frame: object) -> None:
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    # Also when started with SIGINT ignored (as a shell does for a background job):
    # quadsim fly stops its nodes with SIGINT.
    signal.signal(signal.SIGINT, on_sigint)
    rclpy.init(args=sys.argv if args is None else args, signal_handler_options=SignalHandlerOptions.NO)
    watch_parent()
    node: Node | None = None
    executor: rclpy.executors.Executor | None = None
    code = EXIT_OK
    try:
        node = factory()
        # QUADSIM_EXECUTOR=single lets a benchmark compare the two executors.
        executor = make_executor(ExecutorKind(os.environ.get("QUADSIM_EXECUTOR", "events")))
        executor.add_node(node)
        run = getattr(node, "run", None)
        if callable(run):
            run(executor, stop)
        else:
            spin_until_stopped(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RunFailed as exc:
        _report(node, str(exc))
        code = exc.code
    except BridgeError as exc:
        # ConfigError and friends: a node refuses to start rather than fly a bad vehicle.
        _report(node, str(exc))
        code = EXIT_CONFIG
    finally:
        shut_down(node, executor)
    return code


def shut_down(node: Node | None, executor: rclpy.executors.Executor | None) -> ShutdownLog:
    """A node's way out, each step timed and logged in one line (``shutdown: flush 0.02 s, ...``).

    Flush (bounded, and not waiting for readers whose process is gone: flush_publishers), take
    the node off its executor and stop the executor's threads, destroy the node, shut rclpy
    down. A second Ctrl-C leaves at once: rclpy is still shut down, and the line says so.
    """
    steps = ShutdownLog()
    name = node.get_name() if node is not None else "node"
    try:
        if node is not None:
            with steps.step("flush"):
                steps.notes += flush_publishers(node).notes
        if executor is not None:
            with steps.step("executor"):
                if node is not None and node in executor.get_nodes():
                    executor.remove_node(node)
                executor.shutdown(timeout_sec=SHUTDOWN_WAIT)
        if node is not None:
            with steps.step("destroy"):
                node.destroy_node()
    except KeyboardInterrupt:
        during = steps.steps[-1][0] if steps.steps else "the shutdown"
        steps.notes.append(f"a second Ctrl-C during {during}: left without the rest")
    finally:
        with steps.step("rclpy.shutdown"):
            if rclpy.ok():
                rclpy.shutdown()
    # rclpy's logging outlives its context: the line goes where the node's log went.
    rclpy.logging.get_logger(name).info(steps.line())
    return steps


def watch_parent(env: MutableMapping[str, str] = os.environ, *, period: float = 0.5) -> threading.Thread | None:
    """When started by quadsim fly, end this process cleanly (as Ctrl-C would) once fly is gone.

    Without it a SIGKILLed fly leaves its nodes running: they live in their own
    sessions so that a terminal's Ctrl-C reaches fly alone.
    """
    value = env.get(PARENT_PID_VAR)
    if not value:
        return None
    try:
        parent = int(value)
    except ValueError:
        return None
    if os.getppid() != parent:  # started by something else that inherited the variable
        return None

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period)
        print(f"parent process {parent} is gone: shutting down", file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=watch, name="quadsim-parent-watch", daemon=True)
    thread.start()
    return thread


# A node's way out waits at most this long, wall s in all, for its readers to acknowledge.
FLUSH_BUDGET = 2.0
# A publisher that has a reader whose process is gone is waited for this much longer, then
# given up: that reader stays matched, acknowledging nothing, until its DDS lease runs out
# (5 s, config/dds/fastdds.xml), and it held a node's shutdown that long (issue 21 item 3).
# The live readers' acknowledgements of the last step take milliseconds.
GONE_GRACE = 0.2
FLUSH_SLICE = 0.02  # one wait_for_all_acked call, s: each publisher is asked in turn
SHUTDOWN_WAIT = 1.0  # executor.shutdown's wait for callbacks still running, s
_FASTDDS_VENDOR = b"\x01\x0f"  # eProsima's vendor id, the first two bytes of a Fast DDS GUID


@dataclass
class Flush:
    """What flush_publishers waited for, and what it gave up on."""

    waited: float = 0.0  # wall s
    gone: dict[str, list[int]] = field(default_factory=dict)  # topic -> pids of its readers that are gone
    unacknowledged: list[str] = field(default_factory=list)  # topics still unacknowledged at the budget's end
    budget: float = FLUSH_BUDGET

    @property
    def notes(self) -> list[str]:
        notes = []
        if self.gone:
            pids = sorted({pid for found in self.gone.values() for pid in found})
            notes.append(
                f"flush: stopped waiting for {', '.join(sorted(self.gone))}: a reader's process is gone "
                f"(pid {', '.join(map(str, pids))}), matched until its DDS lease runs out"
            )
        if self.unacknowledged:
            notes.append(f"flush: not acknowledged within {self.budget:g} s: {', '.join(self.unacknowledged)}")
        return notes


def flush_publishers(
    node: Node,
    budget: float = FLUSH_BUDGET,
    *,
    grace: float = GONE_GRACE,
    skip: Callable[[str], bool] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> Flush:
    """Let readers acknowledge what this node published last, before its writers go away.

    Bounded in total (a reader that is itself shutting down may never answer), and a publisher
    one of whose readers' processes is gone (killed: it left no goodbye in discovery) is given up
    after ``grace``: DDS would wait for that reader until its lease ran out (measured: a node
    whose reader was SIGKILLed 0.3 s before its shutdown flushed for 4.7 s). ``skip(topic)``:
    topics not to wait for at all (the simulator's, whose reader outside stalled already).
    """
    result = Flush(budget=budget)
    if not node.context.ok():
        return result
    start = clock()
    deadline = start + budget
    pending = [pub for pub in node.publishers if skip is None or not skip(pub.topic_name)]
    gone_since: dict[str, float] = {}
    while pending:
        still = []
        for pub in pending:
            wait_ns = int(min(FLUSH_SLICE, deadline - clock()) * 1e9)
            if wait_ns <= 0:
                still.append(pub)
                continue
            try:
                if pub.wait_for_all_acked(Duration(nanoseconds=wait_ns)):
                    continue
                gone = gone_readers(node, pub.topic_name)
            except Exception:  # noqa: BLE001 - best effort on the way out; never mask the real exit
                continue
            if gone:
                since = gone_since.setdefault(pub.topic_name, clock())
                if clock() - since >= grace:
                    result.gone[pub.topic_name] = gone
                    continue
            still.append(pub)
        pending = still
        if pending and int((deadline - clock()) * 1e9) <= 0:
            result.unacknowledged = [pub.topic_name for pub in pending]
            break
    result.waited = clock() - start
    return result


def node_participant(node: Node) -> bytes | None:
    """The GUID prefix of ``node``'s DDS participant, from one of its own endpoints in the graph
    (its /rosout publisher, which every rclpy node has, else any of its publishers)."""
    topics = ["/rosout", *(pub.topic_name for pub in node.publishers)]
    for topic in topics:
        for info in node.get_publishers_info_by_topic(topic):
            if info.node_name == node.get_name() and info.node_namespace == node.get_namespace():
                return readers.participant_of(bytes(info.endpoint_gid))
    return None


def readers_outside(node: Node, topic: str) -> list[readers.Reader]:
    """``topic``'s reliable readers in other participants of this machine, each with its process's state.

    A Fast DDS GUID carries its host's id (bytes 2-3) and the low 16 bits of its process id
    (bytes 4-5, readers.guid_pid16). A reader of another host or vendor is left out, and so is
    everything when this node's own GUID is not of that layout, or the system has no /proc.
    """
    if not Path("/proc/self/stat").exists():
        return []  # not Linux: nothing to tell a gone process by
    own = node_participant(node)
    if own is None or own[:2] != _FASTDDS_VENDOR or readers.guid_pid16(own) != os.getpid() & 0xFFFF:
        return []  # not the GUID layout this reads
    whole = readers.pid_is_16_bits()
    found = []
    for info in node.get_subscriptions_info_by_topic(topic):
        gid = bytes(info.endpoint_gid)
        if readers.participant_of(gid) == own or gid[:2] != _FASTDDS_VENDOR or gid[2:4] != own[2:4]:
            continue
        if info.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
            continue  # sends no acknowledgements: nobody waits for it
        pid = readers.guid_pid16(gid)
        name = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
        found.append(readers.Reader(node=name, pid16=pid, state=readers.process_state(pid), whole_pid=whole))
    return found


def gone_readers(node: Node, topic: str) -> list[int]:
    """The process ids (low 16 bits) of ``topic``'s readers outside whose process is gone."""
    return sorted({r.pid16 for r in readers_outside(node, topic) if r.state == "gone"})


@dataclass
class ShutdownLog:
    """The steps of a node's shutdown, each with its wall duration, said in one line."""

    steps: list[tuple[str, float]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @contextmanager
    def step(self, name: str) -> Iterator[None]:
        t0 = time.monotonic()
        try:
            yield
        finally:
            self.steps.append((name, time.monotonic() - t0))

    def line(self) -> str:
        text = "shutdown: " + ", ".join(f"{name} {seconds:.2f} s" for name, seconds in self.steps)
        return "; ".join([text, *self.notes])


def _report(node: Node | None, message: str) -> None:
    if node is not None:
        node.get_logger().error(message)
    else:
        print(f"error: {message}", file=sys.stderr, flush=True)


class RateLimitedLog:
    """Log each kind of problem once, then at most once per ``period`` wall seconds.

    rclpy's throttle follows the node's clock, which is sim time here and may
    stand still in lockstep, so this uses the monotonic wall clock.
    """

    def __init__(self, node: Node, *, period: float = 1.0) -> None:
        self._node = node
        self._period = period
        self._last: dict[str, float] = {}
        self.counts: dict[str, int] = {}  # problems seen, by kind
        self.logged: dict[str, int] = {}  # lines written, by kind

    def warn(self, kind: str, message: str) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        now = time.monotonic()
        last = self._last.get(kind)
        if last is None or now - last >= self._period:
            self._last[kind] = now
            self.logged[kind] = self.logged.get(kind, 0) + 1
            suffix = f" ({self.counts[kind]} so far)" if self.counts[kind] > 1 else ""
            self._node.get_logger().warning(f"{message}{suffix}")
