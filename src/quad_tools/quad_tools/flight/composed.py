"""``fly --composed``: every node of the graph in this process, on one executor.

The same node classes, the same parameters (given to rclpy as a ``--params-file``
with one section per node, as ros2 launch would) and the same topics over DDS as
the multi-process graph; only the processes are gone. The simulator's own loop
drives the one executor, so the filter, the PID, the setpoint source and the
observers run inside its waits.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml
from rclpy.executors import Executor
from rclpy.node import Node

from quad_msgs_bridge.errors import BridgeError
from quad_msgs_bridge.runtime import EXIT_OK, RunFailed, ShutdownLog, flush_publishers
from quad_tools.errors import CliError

from .graph import NodeSpec


def write_params_file(specs: Sequence[NodeSpec], path: Path) -> Path:
    """One ``/<namespace>/<node>: ros__parameters:`` section per node: what --params-file takes."""
    data = {f"/{spec.key}": {"ros__parameters": dict(spec.parameters)} for spec in specs}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def build_node(spec: NodeSpec) -> Node:
    if not spec.node_class:
        raise CliError(f"{spec.name}: no node class to run in-process (NodeSpec.node_class)")
    cls = getattr(importlib.import_module(spec.module), spec.node_class)
    # The same remapping rules as the node's own process gets: its name and namespace.
    node: Node = cls(cli_args=["--ros-args", *spec.remaps()])
    return node


@dataclass
class ComposedResult:
    code: int  # the simulator's exit code, as its process would have returned it
    message: str  # its reason when not 0


class ComposedGraph:
    """The nodes of one run on ``executor``; a context manager that flushes and destroys them.

    Leave it only when nothing will spin the executor again for them: an EventsExecutor
    may still hold events of a node it no longer has.
    """

    def __init__(self, specs: Sequence[NodeSpec], executor: Executor, shutdown: ShutdownLog | None = None) -> None:
        self.specs = list(specs)
        self.executor = executor
        self.nodes: list[Node] = []
        self.shutdown = shutdown if shutdown is not None else ShutdownLog()  # each step of __exit__, timed

    def __enter__(self) -> ComposedGraph:
        try:
            for spec in self.specs:
                self.nodes.append(build_node(spec))
        except BridgeError as exc:
            # The nodes refuse a bad config in their constructors, as they do alone.
            self.__exit__()
            raise CliError(str(exc)) from None
        except BaseException:
            self.__exit__()
            raise
        for node in self.nodes:
            self.executor.add_node(node)
        return self

    def __exit__(self, *exc: object) -> None:
        steps = self.shutdown
        with steps.step("flush"):
            for node in self.nodes:
                steps.notes += flush_publishers(node).notes  # as each node's process would on its way out
        with steps.step("destroy"):
            for node in self.nodes:
                if node in self.executor.get_nodes():
                    self.executor.remove_node(node)
                node.destroy_node()
        self.nodes.clear()

    def run(self, stop: threading.Event) -> ComposedResult:
        """The simulator's loop (the first node), driving the executor until its run ends."""
        sim = self.nodes[0]
        try:
            sim.run(self.executor, stop)  # type: ignore[attr-defined]
        except RunFailed as exc:
            sim.get_logger().error(str(exc))
            return ComposedResult(exc.code, str(exc))
        return ComposedResult(EXIT_OK, "")
