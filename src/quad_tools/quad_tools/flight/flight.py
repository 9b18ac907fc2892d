"""A flight over the node graph, as ``quadsim fly`` runs it: build the graph, run it, report.

The API under the fly verb, for anything that flies a scenario (a design campaign, a test):
a FlightPlan says what to fly and where the results go, fly(plan, ctrl_c) does it and writes
DIR/summary.json, the bag and the figures. It holds no argparse: cli/fly.py turns options into
a plan.
"""

from __future__ import annotations

import enum
import json
import os
import resource
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import rclpy
import rclpy.logging
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.executors import Executor
from rclpy.signals import SignalHandlerOptions

from quad_controller.trajectory_spec import Tracking
from quad_msgs_bridge import contract
from quad_msgs_bridge.intra import IntraProcess, IntraProcessExecutor, collections_deferred
from quad_msgs_bridge.runtime import (
    EXIT_LOCKSTEP_TIMEOUT,
    EXIT_OK,
    EXIT_STARTUP,
    EXIT_VEHICLE_EVENT,
    ExecutorKind,
    ShutdownLog,
    make_executor,
)
from quad_sim.node.sim_vehicle import vehicle_namespaces
from quad_tools.bag.recorder import LogTime, Recorder
from quad_tools.errors import CliError
from quad_tools.view.plan import ViewPlan

from . import ledger
from .composed import ComposedGraph, write_params_file
from .diagnose import CHAIN, MISSION_CHAIN, Stall, find_stall, unseen_answer
from .graph import Graph, NodeSpec, Running
from .interrupt import CtrlC
from .monitor import Monitor
from .pace import Pace, falling_behind, fell_behind
from .step_split import logged_split, step_split
from .summary import Summary, summarize, summary_lines

if TYPE_CHECKING:
    from quad_tools.bridge.foxglove import FoxgloveBridge
    from quad_tools.view.live import LiveView

SENSOR_RATE = 500.0
STARTUP = "startup_timeout"  # summary.json's status when the run could not start
# Wall s beyond the start-up timeout before fly gives up on a simulator that never began a step.
STARTUP_GRACE = 10.0
RUN_WIDE = ("steps", "sim_time", "wall_time", "real_time_factor")  # Summary fields shared by every vehicle


class Layout(enum.Enum):
    COMPOSED = "composed"  # every node in this process, on one executor
    ISOLATED = "isolated"  # one process per node, over DDS


@dataclass(frozen=True, kw_only=True)
class FlightPlan:
    """What to fly and where its results go; the node parameters are in ``specs``."""

    scenario: str  # its name, for the messages and summary.json
    duration: float  # sim s
    out: Path  # the run directory
    specs: Sequence[NodeSpec]  # the graph: sim_node first, then each vehicle's nodes
    vehicles: int = 1
    layout: Layout = Layout.COMPOSED
    intra_process: bool = True  # composed: hand messages over in Python (False: through DDS)
    record: bool = True  # a bag in out/bag
    compress: bool = False  # its MCAP chunks zstd-compressed
    plot: bool = True  # the paper's figures in out/ (needs the bag)
    quiet: bool = False  # no progress lines
    realtime: float | None = None  # None: lockstep; else the free-running real-time factor
    startup_timeout: float = 30.0  # wall s for every node to appear (the simulator's own bound)
    on_timeout: str = "stop"  # the simulator's policy, named in a stall's message
    tracking: Tracking | None = None  # a mission: how its tracking is scored (summary.json)
    view: ViewPlan | None = None  # --view: the live view's ports (view.rrd in out/)
    foxglove: int | None = None  # --foxglove: the bridge's port (loopback), checked free already

    def __post_init__(self) -> None:
        if self.layout is Layout.ISOLATED and not self.intra_process:
            raise CliError("--no-intra-process is for the composed layout; --isolated talks over DDS anyway")
        if self.compress and not self.record:
            raise CliError("--compress is for the bag; --no-record writes none")
        if self.plot and not self.record:
            object.__setattr__(self, "plot", False)  # the figures are drawn from the bag


def init_args(plan: FlightPlan) -> list[str]:
    """This process's rclpy arguments: composed, the nodes' parameters as a file of one section per
    node (as ros2 launch hands them out), written into the run directory and kept with it."""
    if plan.layout is not Layout.COMPOSED:
        return ["quadsim"]
    return ["quadsim", "--ros-args", "--params-file", str(write_params_file(plan.specs, plan.out / "params.yaml"))]


@dataclass
class Outcome:
    """How a run ended, for the exit code, the last lines and summary.json."""

    interrupted: bool = False
    failure: CliError | None = None
    stall: Stall | None = None  # a controller_timeout: who stopped answering
    reported: int = 0  # events printed so far
    node_codes: dict[str, int | None] = field(default_factory=dict)  # --composed: as processes would exit
    pace: Pace = field(default_factory=Pace)  # free-running: see _falling_behind
    step_split: dict[str, object] | None = None  # where a step's wall time went (step_split)
    published: dict[str, int] | None = None  # the simulator's ledger, /-names (ledger.py)
    missing: dict[str, dict[str, int]] = field(default_factory=dict)  # topics the bag lacks messages of
    unseen: dict[str, dict[str, int]] = field(default_factory=dict)  # topics fly's listener lacks messages of

    @property
    def status(self) -> str:
        if self.interrupted:
            return "interrupted"
        if self.failure is not None:
            return self.failure.status
        if self.stall is not None:
            return "controller_timeout"
        return ledger.INCOMPLETE if self.missing or self.unseen else "ok"


def fly(plan: FlightPlan, ctrl_c: CtrlC) -> int:
    """Build the graph of ``plan``, fly it, and report: summary.json, the summary lines, the figures.

    The exit code of the run (0, 130 on Ctrl-C); a failed run raises the CliError that says how.
    """
    duration, out, specs = plan.duration, plan.out, list(plan.specs)
    _say(
        f"quadsim: ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}, "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}",
        plan,
        force=True,
    )
    composed = plan.layout is Layout.COMPOSED
    intra = composed and plan.intra_process
    rclpy.init(args=init_args(plan), signal_handler_options=SignalHandlerOptions.NO)
    if intra:
        IntraProcess.enable(rclpy.get_default_context())  # before any node: they join it at creation
    # On the intra-process path the monitor takes message objects; over DDS it keeps the bytes.
    monitor = Monitor(namespaces=vehicle_namespaces(plan.vehicles), raw=not intra)
    # Composed, the chain's own nodes share this executor: QUADSIM_EXECUTOR picks it (as for a node).
    kind = ExecutorKind(os.environ.get("QUADSIM_EXECUTOR", "events")) if composed else ExecutorKind.SINGLE_THREADED
    executor = make_executor(kind)
    if intra:
        executor = IntraProcessExecutor(executor)
    executor.add_node(monitor)
    # The recorder shares the monitor's node and executor: one observer process.
    recorder = None
    if plan.record:
        recorder = Recorder(monitor, out / "bag", log=None, log_time=LogTime.SIM, compress=plan.compress)
    view = None if plan.view is None else _live_view(monitor, plan, plan.view)
    bridge = None if plan.foxglove is None else _bridge(monitor, plan.foxglove)
    if bridge is not None:
        _say(f"Foxglove bridge on {bridge.url}: open it in Foxglove or Lichtblick", plan, force=True)

    def received() -> int:
        return monitor.received + (recorder.message_count if recorder is not None else 0)

    outcome = Outcome()
    steps = ShutdownLog()  # the way out, timed: composed, the graph's flush and destroy come first
    graph = None if composed else Graph(specs, log_dir=out / "logs")
    started = time.monotonic()
    try:
        if graph is None:
            _say(f"flying {plan.scenario!r} for {duration:g} s of sim time, every node in this process", plan)
            _fly_composed(specs, monitor, executor, duration, plan, received, outcome, ctrl_c, steps)
        else:
            with graph:
                _say(f"flying {plan.scenario!r} for {duration:g} s of sim time; logs in {out / 'logs'}", plan)
                _watch(graph, monitor, executor, duration, plan, received, outcome, ctrl_c)
    except KeyboardInterrupt:
        # At any moment: starting, flying or stopping; the graph has stopped every node.
        outcome.interrupted = True
        _say("\ninterrupted: every node stopped", plan, force=True)
    except CliError as exc:
        outcome.failure = exc
    finally:
        try:
            if graph is not None:  # composed, this was done while the nodes still existed
                # The nodes flushed to us on their way out: take what is still in flight.
                _drain(executor, received, quiet_for=0.3)
        except KeyboardInterrupt:
            outcome.interrupted = True
        with steps.step("observers"):
            if recorder is not None:
                recorder.close()
            if view is not None:
                view.close()
            if bridge is not None:
                bridge.close()
            executor.remove_node(monitor)
            monitor.destroy_node()
        with steps.step("executor"):
            # Without it an EventsExecutor's native threads outlive the run: in a process that flies
            # many (a campaign worker) each later flight ran slower (measured: 4.0x real time, then
            # 3.5x, 2.9x, 1.6x over four 2 s flights; with it 3.8x each time).
            executor.shutdown()
        with steps.step("rclpy.shutdown"):
            rclpy.shutdown()
        # One line, each step with its wall time (composed, the nodes' flush and destroy first).
        rclpy.logging.get_logger("quadsim").info(steps.line())
    outcome.interrupted |= ctrl_c.requested
    _report_events(monitor, plan, outcome)
    if graph is not None:
        outcome.published = ledger.from_log(graph.get("sim_node").log_path)
    # What the listener received of each topic the simulator published, re-sends included.
    listener = None if outcome.published is None else ledger.seen(outcome.published, monitor.topic_counts())
    if outcome.published is not None and plan.realtime is None:
        # Lockstep promises the recorder and the listener every message; free-running makes no such promise.
        if recorder is not None:
            outcome.missing = ledger.missing(outcome.published, recorder.counts)
        outcome.unseen = ledger.unseen(outcome.published, monitor.topic_counts())
        if not outcome.interrupted:
            if outcome.missing:
                lost = ledger.describe(outcome.missing, "recorded")
                _say(f"warning: the bag lacks messages the simulator published: {lost}", plan, force=True)
            if outcome.unseen:
                lost = ledger.describe(outcome.unseen, "received")
                _say(f"warning: fly's listener lacks messages the simulator published: {lost}", plan, force=True)
    data: dict[str, object] = {
        "scenario": plan.scenario,
        "duration": duration,
        "lockstep": plan.realtime is None,
        "requested_real_time_factor": plan.realtime,
        "status": outcome.status,
        "startup_time": (monitor.first_wall - started) if monitor.first_wall else None,
        "interrupted": outcome.interrupted,
        "failure": str(outcome.failure) if outcome.failure else None,
        "stall": outcome.stall.describe() if outcome.stall else None,
        "events": [{"stamp": e.stamp_ns / 1e9, "name": e.name, "message": e.message} for e in monitor.events],
        "composed": composed,
        "layout": "composed" if composed else "isolated",
        "intra_process": intra,
        "peak_memory_mb": _peak_memory(graph),
        "node_exit_codes": outcome.node_codes if graph is None else graph.exit_codes(),
        # --isolated: wall s each node took to exit once told to (a clean stop is well under the 5 s grace).
        "node_stop_s": None if graph is None else {k: round(v, 3) for k, v in graph.stop_seconds.items()},
        "bag": None if recorder is None else {"path": str(out / "bag"), "counts": dict(recorder.counts)},
        "published": outcome.published,  # the simulator's own count per topic, re-sends included
        "missing": outcome.missing,  # per topic, when the bag holds fewer: status incomplete
        "listener": listener,  # per topic fly's listener subscribes: published and received, re-sends included
        "listener_missing": outcome.unseen,  # per topic, when the listener received fewer: status incomplete
        "step_split_us": outcome.step_split if graph is None else logged_split(graph.get("sim_node").log_path),
    }
    wall = (monitor.last_wall or 0.0) - (monitor.first_wall or 0.0)
    summaries: dict[str, Summary] = {}
    try:
        for ns, record in monitor.records.items():
            summaries[ns] = summarize(record, wall_time=wall, sensor_period=1.0 / SENSOR_RATE, tracking=plan.tracking)
    except ValueError as exc:
        # Stopped before the first steps: say so in the file rather than leave none.
        data["summary_error"] = str(exc)
        (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n")
        _say(f"no figures: {exc}", plan, force=True)
    else:
        if "" in summaries:  # a lone vehicle: its figures at the top, as ever
            data.update(summaries[""].to_dict())
        else:
            # The run's pace is the world's, the same for every vehicle: at the top, as for one.
            first = next(iter(summaries.values()))
            data.update({k: getattr(first, k) for k in RUN_WIDE})
            data["vehicles"] = {ns: summary.to_dict() for ns, summary in summaries.items()}
        (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n")
        for ns, summary in summaries.items():
            _print_summary(summary, ns)
        print(f"summary: {out / 'summary.json'}", flush=True)
    if recorder is not None and plan.plot and "summary_error" not in data:
        _plot(out, plan)
    if view is not None:
        _serve_view(
            view, plan.view.linger if plan.view else None, ctrl_c, linger=not (outcome.interrupted or ctrl_c.requested)
        )
    if outcome.interrupted or ctrl_c.requested:  # the latter: a Ctrl-C while drawing the figures
        return 130
    if outcome.failure is not None:
        raise outcome.failure
    if outcome.stall is not None:
        raise CliError(f"{outcome.stall.describe()}; the run went on with on_timeout={plan.on_timeout}", 3)
    return 0


def _live_view(monitor: Monitor, plan: FlightPlan, view: ViewPlan) -> LiveView:
    """The live view on the monitor node (the recorder's too), with the flight's own vehicle file."""
    from quad_msgs_bridge.paths import default_vehicle
    from quad_msgs_bridge.vehicle import load_vehicle
    from quad_tools.view.live import LiveView

    params_file = str(plan.specs[0].parameters.get("params_file") or default_vehicle())
    return LiveView(
        monitor,
        namespaces=vehicle_namespaces(plan.vehicles),
        vehicle=load_vehicle(params_file),
        rrd=plan.out / "view.rrd",
        web_port=view.web_port,
        grpc_port=view.grpc_port,
    )


def _bridge(monitor: Monitor, port: int) -> FoxgloveBridge:
    """The Foxglove bridge on the monitor node (the recorder's too): every topic, as its raw bytes."""
    from quad_tools.bridge.foxglove import FoxgloveBridge

    return FoxgloveBridge(monitor, port=port, log=None)


def _serve_view(view: LiveView, seconds: float | None, ctrl_c: CtrlC, *, linger: bool) -> None:
    """After the flight: serve what was drawn until Ctrl-C (or ``seconds``, --view-linger), then stop the servers."""
    try:
        if linger:
            print(f"live view: {view.url} (Ctrl-C to stop)", flush=True)
            deadline = None if seconds is None else time.monotonic() + seconds
            while not ctrl_c.requested and (deadline is None or time.monotonic() < deadline):
                time.sleep(0.1)
            ctrl_c.requested = False  # that Ctrl-C ended the view, not the flight
            ctrl_c.event.clear()
    finally:
        view.shutdown()


def _plot(out: Path, plan: FlightPlan) -> None:
    """The paper's Fig. 7 and 8 (and filter vs truth, the camera's contact sheet if it has one, and a
    mission's path and position error if it has a reference), from the bag alone, like `quadsim plot`;
    with several vehicles, each vehicle's in DIR/<namespace>/."""
    from quad_tools.bag.bagdata import read_flight
    from quad_tools.figures.contact_sheet import write_contact_sheet
    from quad_tools.figures.paper import write_figures
    from quad_tools.figures.tracking import write_tracking_figures

    def say(line: str) -> None:
        _say(line, plan)

    settle_time = plan.tracking.settle_time if plan.tracking is not None else None
    for ns in vehicle_namespaces(plan.vehicles):
        data = read_flight(out / "bag", ns)
        (out / ns).mkdir(exist_ok=True)
        paths = write_figures(data, out / ns, progress=say)
        sheet = write_contact_sheet(out / "bag", ns, out / ns, progress=say)
        tracking = write_tracking_figures(data, out / ns, progress=say, settle_time=settle_time)
        for path in [*paths, *([sheet] if sheet is not None else []), *tracking]:
            print(f"figure: {path}", flush=True)


def _watch(
    graph: Graph,
    monitor: Monitor,
    executor: Executor,
    duration: float,
    plan: FlightPlan,
    received: Callable[[], int],
    outcome: Outcome,
    ctrl_c: CtrlC,
) -> None:
    """Spin the monitor until the simulator ends its run; raise CliError when a node dies or the run fails."""
    started = last_check = last_print = time.monotonic()
    sim = graph.get("sim_node")
    # The simulator bounds its own start-up wait; this bounds a simulator that never gets there.
    startup_deadline = started + plan.startup_timeout + STARTUP_GRACE
    while True:
        ctrl_c.check()
        executor.spin_once(timeout_sec=0.05)
        now = time.monotonic()
        if now - last_check < 0.1:
            continue
        last_check = now
        _report_events(monitor, plan, outcome)
        code = sim.process.poll()
        if code == EXIT_STARTUP:
            raise CliError(_last_line(sim, "start-up:") or "sim_node: start-up did not complete", code, status=STARTUP)
        if code is None and now > startup_deadline and monitor.sim_time == 0.0:
            raise CliError(
                f"start-up did not complete: no step from sim_node within {plan.startup_timeout + STARTUP_GRACE:g} s "
                f"(--startup-timeout {plan.startup_timeout:g}); {_not_in_graph(graph, monitor)}; "
                f"last lines of {sim.log_path}:\n{sim.tail(5)}",
                EXIT_STARTUP,
                status=STARTUP,
            )
        if code in (EXIT_OK, EXIT_LOCKSTEP_TIMEOUT, EXIT_VEHICLE_EVENT):
            # The simulator ended the run itself and flushed: everything it sent is on its way.
            _drain(executor, received)
            line = fell_behind(outcome.pace, monitor, plan.realtime)
            if line:
                _say(line, plan, force=True)
            _progress(monitor, duration, plan, end="\n")
            _report_events(monitor, plan, outcome)
            _sim_ended(code, monitor, outcome, plan)
            return
        dead = graph.exited()
        if dead:
            r = dead[0]
            raise CliError(
                f"{r.spec.key} exited with code {r.process.returncode}; last lines of {r.log_path}:\n{r.tail()}",
                1,
                status="node_died",
            )
        if now - last_print >= 0.5:
            last_print = now
            graph.sample_memory()
            _falling_behind(monitor, plan, outcome)
            _progress(monitor, duration, plan)


def _not_in_graph(graph: Graph, monitor: Monitor) -> str:
    """Which of the run's nodes the graph does not show yet (what a start-up is waiting for)."""
    seen = {f"{ns.rstrip('/')}/{name}".lstrip("/") for name, ns in monitor.get_node_names_and_namespaces()}
    missing = [r.spec.key for r in graph.running if r.spec.key not in seen]
    if not missing:
        return "every node is in the graph"
    shown = ", ".join(missing[:8]) + (f" and {len(missing) - 8} more" if len(missing) > 8 else "")
    return f"{len(missing)} of {len(graph.running)} nodes not in the graph yet: {shown}"


def _last_line(running: Running, marker: str) -> str:
    """The last line of a node's log that holds ``marker``, from the marker on ('' if none)."""
    lines = [line for line in running.tail(50).splitlines() if marker in line]
    return lines[-1][lines[-1].index(marker) :] if lines else ""


def _peak_memory(graph: Graph | None) -> dict[str, float]:
    """Peak resident memory per process of the run, MB, and their sum (an upper bound of the peak total)."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # kB on Linux
    peaks = {"quadsim": own / 1024} | ({} if graph is None else {k: v / 1024 for k, v in graph.peak_kb.items()})
    return peaks | {"total": sum(peaks.values())}


def _sim_ended(code: int, monitor: Monitor, outcome: Outcome, plan: FlightPlan) -> None:
    """Raise the CliError that says how the simulator ended its run (nothing for a clean end)."""
    if code == EXIT_LOCKSTEP_TIMEOUT:
        stall = outcome.stall or _find_stall(monitor, None, unseen=True, mission=plan.tracking is not None)
        what = stall.describe() if stall else "the simulator timed out waiting"
        raise CliError(f"{what}; the simulator stopped the run (on_timeout=stop)", code, status="controller_timeout")
    if code == EXIT_VEHICLE_EVENT:
        last = monitor.events[-1] if monitor.events else None
        status = last.name if last else "vehicle_event"
        raise CliError(f"the run ended on {last.message if last else 'a vehicle event'}", code, status=status)


def _fly_composed(
    specs: list[NodeSpec],
    monitor: Monitor,
    executor: Executor,
    duration: float,
    plan: FlightPlan,
    received: Callable[[], int],
    outcome: Outcome,
    ctrl_c: CtrlC,
    steps: ShutdownLog,
) -> None:
    """The simulator's loop drives the one executor; progress comes from a wall-clock timer on it.

    ``steps`` gets the graph's way out (flush, destroy), each step timed."""

    flying = [True]  # the timer may fire while the last messages drain: the progress line ends once

    def report() -> None:
        if not flying[0]:
            return
        _report_events(monitor, plan, outcome)
        _falling_behind(monitor, plan, outcome)
        _progress(monitor, duration, plan)

    timer = monitor.create_timer(0.5, report, clock=RosClock(clock_type=ClockType.STEADY_TIME))
    try:
        with ComposedGraph(specs, executor, steps) as graph, collections_deferred():
            result = graph.run(ctrl_c.event)
            flying[0] = False
            outcome.node_codes = {spec.key: 0 for spec in specs}
            outcome.node_codes["sim_node"] = result.code
            outcome.step_split = step_split(graph.nodes[0].cost, IntraProcess.of(monitor.context))  # type: ignore[attr-defined]
            outcome.published = ledger.absolute(graph.nodes[0].published)  # type: ignore[attr-defined]
            # While the nodes exist (the executor may hold their events), and after a Ctrl-C too.
            _drain(executor, received)
            ctrl_c.check()  # a Ctrl-C ended the simulator's loop early
    finally:
        monitor.destroy_timer(timer)
    _progress(monitor, duration, plan, end="\n")
    _report_events(monitor, plan, outcome)
    if result.code == EXIT_STARTUP:
        raise CliError(result.message, EXIT_STARTUP, status=STARTUP)
    _sim_ended(result.code, monitor, outcome, plan)
    if result.code != EXIT_OK:
        raise CliError(f"sim_node ended with code {result.code}: {result.message}", 1, status="node_died")


def _report_events(monitor: Monitor, plan: FlightPlan, outcome: Outcome) -> None:
    """Print each new event once; a controller_timeout also names who stopped answering."""
    for event in monitor.events[outcome.reported :]:
        _say(f"\nevent at {event.stamp_ns / 1e9:.3f} s: {event.name}: {event.message}", plan, force=True)
        if event.name == contract.EVENT_CONTROLLER_TIMEOUT and outcome.stall is None:
            # The simulator did time out: a stall is reported even when the listener saw every answer.
            outcome.stall = _find_stall(
                monitor, event.stamp_ns, event.values.get("vehicle", ""), unseen=True, mission=plan.tracking is not None
            )
            if outcome.stall is not None:
                _say(f"  {outcome.stall.describe()}", plan, force=True)
    outcome.reported = len(monitor.events)


def _find_stall(
    monitor: Monitor, sim_ns: int | None, namespace: str = "", *, unseen: bool = False, mission: bool = False
) -> Stall | None:
    """Who stalled at sim_ns (default: the newest /clock); with ``unseen``, never None once a clock was seen.

    ``mission``: the chain is a mission's (trajectory_node and position_node before the PID)."""
    records = monitor.records
    record = records.get(namespace, monitor.record)
    if sim_ns is None:
        if not record.clock.stamps:
            return None
        sim_ns = record.clock.stamps[-1]
    newest = {
        contract.SETPOINT.name: record.setpoint.stamps,
        contract.IMU.name: record.estimate.stamps,
        contract.MOTOR_COMMAND.name: record.command.stamps,
        contract.TRAJECTORY.name: record.reference.stamps,
    }
    newest_stamps = {topic: (stamps[-1] if stamps else None) for topic, stamps in newest.items()}
    ns = namespace if namespace in records else ""
    chain = MISSION_CHAIN if mission else CHAIN
    stall = find_stall(newest_stamps, sim_ns, chain, namespace=ns)
    return unseen_answer(newest_stamps, sim_ns, chain, namespace=ns) if stall is None and unseen else stall


def _drain(executor: Executor, received: Callable[[], int], quiet_for: float = 1.0) -> None:
    """Take the messages still in flight after the simulator has ended.

    ``received`` counts what every observer (monitor and recorder) has taken so
    far: on one executor one of them can lag behind the other.
    """
    seen, last = received(), time.monotonic()
    while time.monotonic() - last < quiet_for:
        executor.spin_once(timeout_sec=0.05)
        if received() != seen:
            seen, last = received(), time.monotonic()


def _falling_behind(monitor: Monitor, plan: FlightPlan, outcome: Outcome) -> None:
    """Free-running: the warning when the graph falls behind (cli/pace.py), said while flying."""
    line = falling_behind(outcome.pace, monitor, plan.realtime, time.monotonic())
    if line:
        _say(line, plan, force=True)


def _progress(monitor: Monitor, duration: float, plan: FlightPlan, end: str = "") -> None:
    t = monitor.sim_time
    first, last = monitor.first_wall, monitor.last_wall
    # The flight's own pace: up to the newest step, not the wall time spent after it.
    rtf = t / (last - first) if first is not None and last is not None and last > first and t > 0 else 0.0
    # A terminal gets one line rewritten in place; a log file gets one line per report.
    tty = sys.stderr.isatty()
    line = f"  sim time {t:6.2f} / {duration:g} s   real-time factor {rtf:5.2f}x"
    _say(("\r" if tty else "") + line, plan, end=end if tty else "\n")


def _say(text: str, plan: FlightPlan, *, end: str = "\n", force: bool = False) -> None:
    if force or not plan.quiet:
        print(text, end=end, file=sys.stderr, flush=True)


def _print_summary(s: Summary, namespace: str = "") -> None:
    print("\n".join(summary_lines(s, namespace)), flush=True)
