"""What the simulator says it published, against what the run's bag and fly's listener hold:
a run that lost a message is not ``ok``.

The simulator keeps a ledger of every message it sent, per topic (sim_node's ``published``),
and logs it as its last line (``published {...}``); in lockstep a recorder misses none of them,
start-up re-sends included, and neither does fly's listener (flight/monitor.py) on the topics it
subscribes. A mismatch is a status of its own, so that a campaign row of 173 of 3001 steps can
never read ``ok`` again (issue 21).
"""

from __future__ import annotations

import ast
import re
from collections.abc import Mapping
from pathlib import Path

_PUBLISHED = re.compile(r"published (\{[^}]*\})")

INCOMPLETE = "incomplete"  # summary.json's status when the bag or the listener lacks messages the simulator sent


def absolute(counts: Mapping[str, int]) -> dict[str, int]:
    """The ledger's relative names (``imu/data_raw``, ``quad0/odom``) as the graph names them (``/...``)."""
    return {("/" + name.lstrip("/")): int(n) for name, n in counts.items()}


def from_log(log: Path) -> dict[str, int] | None:
    """The ledger of a simulator that ran in its own process: its log's last ``published {...}`` line."""
    try:
        found = _PUBLISHED.findall(log.read_text(errors="replace"))
    except OSError:
        return None
    if not found:
        return None
    counts = ast.literal_eval(found[-1])  # a dict literal the simulator wrote; never eval
    return absolute(counts) if isinstance(counts, dict) else None


def missing(published: Mapping[str, int], recorded: Mapping[str, int]) -> dict[str, dict[str, int]]:
    """Topic -> {published, recorded} of every topic whose bag holds fewer messages than were sent."""
    return {
        topic: {"published": n, "recorded": int(recorded.get(topic, 0))}
        for topic, n in sorted(published.items())
        if int(recorded.get(topic, 0)) < n
    }


def seen(published: Mapping[str, int], received: Mapping[str, int]) -> dict[str, dict[str, int]]:
    """Topic -> {published, received} of every topic the simulator published and the listener subscribes."""
    return {
        topic: {"published": int(n), "received": int(received[topic])}
        for topic, n in sorted(published.items())
        if topic in received
    }


def unseen(published: Mapping[str, int], received: Mapping[str, int]) -> dict[str, dict[str, int]]:
    """The entries of :func:`seen` where the listener received fewer messages than were sent."""
    return {topic: e for topic, e in seen(published, received).items() if e["received"] < e["published"]}


def describe(missing: Mapping[str, Mapping[str, int]], have: str) -> str:
    """``/odom 173 of 3001, /clock 3000 of 3001``: what ``have`` ("recorded", "received") holds of each."""
    return ", ".join(f"{topic} {m[have]} of {m['published']}" for topic, m in missing.items())
