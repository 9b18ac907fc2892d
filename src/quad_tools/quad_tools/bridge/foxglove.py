"""Serve a node's graph to Foxglove or Lichtblick over the Foxglove WebSocket protocol, as foxglove_bridge does.

``FoxgloveBridge`` is the ROS side of ``quadsim bridge`` and is meant to be embedded like the
Recorder (bag/recorder.py): it only creates raw subscriptions and a discovery timer on the node it
is given, and whoever spins that node drives it. Each message goes out as the CDR bytes the
middleware delivered, never deserialized, on a channel with the type's ``ros2msg`` schema, so
the client decodes it as it would from foxglove_bridge or a bag.

The server is foxglove-sdk's (Rust). A callback only hands the bytes to ``log``, which copies
them into each subscribed client's bounded queue and returns: a slow client loses its oldest
messages, a client that stops reading is disconnected, and neither ever makes the caller wait.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import foxglove
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.subscription import Subscription
from rclpy.timer import Timer

from quad_msgs_bridge import contract
from quad_msgs_bridge.cdr import clock_ns
from quad_tools.bag.recorder import DEFAULT_EXCLUDE, DISCOVERY_PERIOD, adapted_qos, schema_for
from quad_tools.cli.nodehelper import message_type
from quad_tools.errors import CliError
from quad_tools.netports import LOOPBACK, check_free

from . import DEFAULT_PORT, WHAT

# How long close() waits for the server's tasks. foxglove-sdk's stop() waits for every client
# connection to finish, and one whose peer no longer reads never does (measured: stop() returned
# only when that client went away, 38 s later). The listening socket is closed at once, so the
# port is free again; the rest finishes in the background.
STOP_GRACE = 1.0


@dataclass
class _Served:
    name: str
    msgtype: str
    channel: foxglove.Channel | None  # None: /clock subscribed for the time alone
    subscription: Subscription


# Latched by ROS convention (tf2's static broadcaster, robot_state_publisher). Named, because DDS
# does not tell a reader the history depth of a writer in another process: a transient-local
# depth-1 publisher looks there like any other transient-local one.
LATCHED_NAMES = ("/tf_static", "robot_description")


def latched(name: str, offered: Sequence[Any]) -> bool:
    """A topic whose publishers keep just their last message for later readers (/tf_static,
    robot_description): what a client that subscribes late must be given too, as foxglove_bridge
    does with transient-local topics."""
    if name == LATCHED_NAMES[0] or name.rsplit("/", 1)[-1] == LATCHED_NAMES[1]:
        return True
    return bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL and q.depth == 1 for q in offered)


class _Replay(foxglove.ServerListener):
    """Calls back on each subscription, from the server's thread: the latched topics' last message."""

    def __init__(self, replay: Callable[[str], None]) -> None:
        self._replay = replay

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self._replay(channel.topic)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def url_for(host: str, port: int) -> str:
    """``ws://host:port``, an IPv6 address in brackets."""
    return f"ws://[{host}]:{port}" if ":" in host else f"ws://{host}:{port}"


class FoxgloveBridge:
    """A Foxglove WebSocket server on ``host:port`` serving the topics of ``node``'s graph.

    ``topics``: names to serve (resolved against the node's namespace), or None for every topic
    seen, minus ``exclude``. New topics are picked up by ``poll_topics()``; with
    ``discovery_period`` (seconds, the default 0.1) a steady-clock timer on the node calls it,
    with None the owner does.

    Log times are sim time: the newest /clock the bridge received (0 before the first), read
    from the /clock bytes themselves, so the bridge needs no use_sim_time. Each /clock is also
    broadcast as the server's time (the protocol's Time capability), so the client's clock
    follows the simulator. /clock is subscribed for that even when it is not served.

    A port out of range or taken, or a host that cannot be listened on, is a CliError before
    anything starts. Callbacks and ``close()`` may run in different threads; ``close()`` is
    idempotent and returns within about STOP_GRACE s whatever the clients do.
    """

    def __init__(
        self,
        node: Node,
        *,
        port: int = DEFAULT_PORT,
        host: str = LOOPBACK,
        topics: Sequence[str] | None = None,
        exclude: Sequence[str] = DEFAULT_EXCLUDE,
        discovery_period: float | None = DISCOVERY_PERIOD,
        log: Callable[[str], None] | None = _stderr,
    ) -> None:
        check_free(port, WHAT, host=host)
        self.node = node
        self.wanted = None if topics is None else {node.resolve_topic_name(t) for t in topics}
        self.exclude = {node.resolve_topic_name(t) for t in exclude}
        self.counts: dict[str, int] = {}  # messages forwarded per served topic
        self._log = log
        self._served: dict[str, _Served] = {}
        self._warned: set[str] = set()
        self._lock = threading.Lock()  # subscriptions: poll_topics vs. close
        self._closed = False
        self._sim_ns = 0  # the newest /clock received, ns
        # Latched topics: their channel's log and the last message, given again to a late subscriber.
        self._last: dict[str, tuple[Callable[..., None], bytes]] = {}
        self._clock_name = node.resolve_topic_name(contract.CLOCK.name)
        # A context of our own: channels made here reach this server only, and a process can
        # hold a bridge beside anything else that logs to foxglove's global context.
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name="quadsim",
                host=host,
                port=port,
                capabilities=[foxglove.Capability.Time],
                server_listener=_Replay(self._replay),
                context=self._context,
            )
        except RuntimeError as exc:  # taken since check_free, or a host name that does not resolve
            raise CliError(f"{WHAT}: cannot listen on {host} port {port}: {exc}") from None
        self.url = url_for(host, self._server.port)

        self._timer: Timer | None = None
        self.poll_topics()
        if discovery_period is not None:
            # Steady clock: a ROS-time timer would never fire under use_sim_time before the
            # first /clock, and the simulator may be waiting for the graph to appear.
            self._timer = node.create_timer(
                discovery_period, self.poll_topics, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )

    # -- discovery ------------------------------------------------------------------------

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> type of every topic served so far."""
        return {s.name: s.msgtype for s in self._served.values() if s.channel is not None}

    @property
    def sim_time_ns(self) -> int:
        """The newest /clock received (ns): the log time of the next message."""
        return self._sim_ns

    def poll_topics(self) -> list[str]:
        """Serve the wanted topics that appeared since the last call; returns their names."""
        added: list[str] = []
        with self._lock:
            if self._closed:
                return added
            for name, types in self.node.get_topic_names_and_types():
                if name in self._served or not types:
                    continue
                serve = name not in self.exclude and (self.wanted is None or name in self.wanted)
                if not serve and name != self._clock_name:
                    continue
                infos = self.node.get_publishers_info_by_topic(name)
                if not infos:
                    continue  # readers only: nothing to forward, no offered QoS to adapt to
                if len(types) > 1 and name not in self._warned:
                    self._warned.add(name)
                    self._say(f"Topic '{name}' has several types {types}; serving {types[0]}")
                if self._subscribe(name, types[0], infos, serve=serve):
                    added.append(name)
        return added

    def _subscribe(self, name: str, msgtype: str, infos: Sequence[Any], *, serve: bool) -> bool:
        try:
            cls = message_type(msgtype)
        except Exception as exc:  # noqa: BLE001 - a type we cannot load must not stop the others
            self._warn_once(name, f"Cannot serve topic '{name}': {exc}")
            return False
        channel = self._channel(name, msgtype) if serve else None
        if channel is None and name != self._clock_name:
            return False
        offered = [info.qos_profile for info in infos if info.topic_type == msgtype]
        if name == self._clock_name:
            on_message = self._on_clock(channel)
        else:
            on_message = self._forward(name, channel, keep_last=latched(name, offered))
        subscription = self.node.create_subscription(cls, name, on_message, adapted_qos(offered), raw=True)
        self._served[name] = _Served(name, msgtype, channel, subscription)
        if channel is not None:
            self._say(f"Serving topic '{name}' ({msgtype})")
        return channel is not None

    def _channel(self, name: str, msgtype: str) -> foxglove.Channel | None:
        known = schema_for(msgtype)
        if known is None:
            # Without its definition no client can decode the CDR: not advertised at all.
            self._warn_once(name, f"No message definition for {msgtype}: topic '{name}' is not served")
            return None
        self.counts[name] = 0
        schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=known[0].encode())
        return foxglove.Channel(name, schema=schema, message_encoding="cdr", context=self._context)

    # -- the per-message path: one log call, nothing that can wait ---------------------------

    def _forward(self, name: str, channel: foxglove.Channel | None, *, keep_last: bool) -> Callable[[bytes], None]:
        assert channel is not None
        # The channel's own log, not the Channel wrapper's: the wrapper's JSON and str checks
        # cost 0.35 us a message here, three times the call itself.
        log = channel.base.log
        counts = self.counts
        last = self._last

        def on_message(data: bytes) -> None:
            if self._closed:
                return
            log(data, self._sim_ns, None)
            counts[name] += 1

        def on_latched(data: bytes) -> None:
            if self._closed:
                return
            last[name] = (log, data)
            log(data, self._sim_ns, None)
            counts[name] += 1

        return on_latched if keep_last else on_message

    def _replay(self, topic: str) -> None:
        """A client subscribed to ``topic``: a latched one's last message again (to every subscriber
        of it: a repeated /tf_static or robot_description changes nothing for the others)."""
        kept = self._last.get(topic)
        if kept is not None and not self._closed:
            log, data = kept
            log(data, self._sim_ns, None)

    def _on_clock(self, channel: foxglove.Channel | None) -> Callable[[bytes], None]:
        log = None if channel is None else channel.base.log
        counts = self.counts
        name = self._clock_name
        broadcast_time = self._server.broadcast_time

        def on_clock(data: bytes) -> None:
            if self._closed:
                return
            try:
                now = clock_ns(data)
            except ValueError as exc:
                self._warn_once("clock bytes", f"{name}: {exc}; the bridge's time is not advanced")
                now = self._sim_ns
            # A re-sent step (the simulator's start-up) repeats an older time: never go back,
            # so the client's clock and the log times only move forward.
            if now > self._sim_ns:
                self._sim_ns = now
            broadcast_time(self._sim_ns)
            if log is not None:
                log(data, self._sim_ns, None)
                counts[name] += 1

        return on_clock

    # -- the end ----------------------------------------------------------------------------

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def close(self) -> None:
        """Stop serving: subscriptions gone, channels closed, the server stopped. Safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            served = list(self._served.values())
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        for s in served:
            self.node.destroy_subscription(s.subscription)
            if s.channel is not None:
                s.channel.close()
        stopper = threading.Thread(target=self._server.stop, name="foxglove-stop", daemon=True)
        stopper.start()
        stopper.join(STOP_GRACE)
        if stopper.is_alive():
            self._say(f"{WHAT}: a client that does not read holds the server's shutdown; left to end in the background")

    def __enter__(self) -> FoxgloveBridge:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _warn_once(self, key: str, line: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self._say(line)

    def _say(self, line: str) -> None:
        if self._log is not None:
            self._log(line)
