"""IntraProcessExecutor: an rclpy executor that also delivers what the intra-process path handed over.

It wraps an ordinary executor (the EventsExecutor by default), which keeps doing
everything DDS: timers, services, messages from outside the process. Each
spin_once first delivers the intra-process FIFO, in publish order, on the
calling thread; only when it is empty does it wait in the inner executor. A
message handed over from another thread wakes that wait.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.timer import Timer

from .manager import IntraProcess

# While intra-process work is pending at every call, the inner executor (DDS: timers,
# services, outside publishers) is still given a turn this often, wall seconds. An idle
# EventsExecutor.spin_once(0) costs about 60 us here, too much for every 2 ms step.
INNER_POLL_PERIOD = 0.01


_get_ident = threading.get_ident


def events_executor(context: Context | None = None) -> Executor:
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


class IntraProcessExecutor(Executor):
    """Spins nodes like ``inner`` does, plus the intra-process deliveries of their contexts."""

    def __init__(self, inner: Executor | None = None, *, context: Context | None = None) -> None:
        super().__init__(context=context)
        self._inner = inner if inner is not None else events_executor(context)
        self._managers: list[IntraProcess] = []
        self._last_inner = 0.0
        self._wake_node: Node | None = None
        self._wake_timer: Timer | None = None

    def add_node(self, node: Node) -> bool:
        added: bool = self._inner.add_node(node)
        manager = IntraProcess.of(node.context)
        if manager is not None and manager not in self._managers:
            manager.bind(self, self._waker(node.context))
            self._managers.append(manager)
        return added

    def _waker(self, context: Context) -> Callable[[], None]:
        """What wakes the inner executor when a message is handed over from another thread.

        Executor.wake() does not end a spin_once that waits (measured, both rclpy
        executors), a timer that is due does. A hidden node holds a cancelled
        one-nanosecond timer; reset() makes it due, its callback cancels it again.
        """
        if self._wake_node is None:
            self._wake_node = Node(
                "_intra_process_waker",
                context=context,
                start_parameter_services=False,
                enable_rosout=False,
                # Not use_sim_time from the command line: its time source would be a /clock
                # reader that every publish of /clock then has to serve over DDS.
                use_global_arguments=False,
            )
            timer = self._wake_node.create_timer(
                1e-9, lambda: timer.cancel(), clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
            timer.cancel()
            self._wake_timer = timer
            self._inner.add_node(self._wake_node)
        assert self._wake_timer is not None
        return self._wake_timer.reset

    def remove_node(self, node: Node) -> None:
        self._inner.remove_node(node)

    def get_nodes(self) -> list[Node]:
        nodes: list[Node] = self._inner.get_nodes()
        return nodes

    def spin_once(self, timeout_sec: float | None = None) -> None:
        ident = _get_ident()
        pending = False
        for manager in self._managers:
            manager.spinning_on(ident)
            if manager.ready:
                pending = True
        if pending:
            self._deliver()
            now = time.monotonic()
            if now - self._last_inner < INNER_POLL_PERIOD:
                return
            # A lockstep chain keeps the FIFO busy at every call: without this, a service
            # request or a message from outside the process would wait for the run to end.
            timeout_sec = 0.0
        self._inner.spin_once(timeout_sec=timeout_sec)
        self._last_inner = time.monotonic()
        # What the inner executor's callbacks (a timer, a message from outside) handed over.
        self._deliver()

    def spin_once_until_future_complete(self, future: Any, timeout_sec: Any = None) -> None:
        # Executor.spin_until_future_complete passes a float, or a TimeoutObject that holds one.
        self.spin_once(getattr(timeout_sec, "timeout", timeout_sec))

    def _deliver(self) -> None:
        for manager in self._managers:
            if manager.ready:
                manager.drain()

    def wake(self) -> None:
        self._inner.wake()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        for manager in self._managers:
            manager.unbind(self)
        self._managers.clear()
        if self._wake_node is not None:
            self._inner.remove_node(self._wake_node)
            self._wake_node.destroy_node()
            self._wake_node = self._wake_timer = None
        self._inner.shutdown(timeout_sec)
        done: bool = super().shutdown(timeout_sec)
        return done
