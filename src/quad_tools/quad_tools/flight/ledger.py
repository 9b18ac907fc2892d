"""What the simulator says it published, against what the run's bag holds: a run that lost a message is not ``ok``.

The simulator keeps a ledger of every message it sent, per topic (sim_node's ``published``),
and logs it as its last line (``published {...}``); in lockstep a recorder misses none of them,
start-up re-sends included. A mismatch is a status of its own, so that a campaign row of 173 of
3001 steps can never read ``ok`` again (issue 21).
"""

from __future__ import annotations

import ast
import re
from collections.abc import Mapping
from pathlib import Path

_PUBLISHED = re.compile(r"published (\{[^}]*\})")

INCOMPLETE = "incomplete"  # summary.json's status when the bag lacks messages the simulator sent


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
