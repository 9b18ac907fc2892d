"""Python's full garbage collections held off while a composed graph runs.

On the intra-process path every transient-local publisher keeps its last depth
messages as objects (what a late local subscription is given, as DDS would):
with the contract's depth of 1000 and 16 vehicles, about a million tracked
objects. CPython walks all of them in each full collection, which it starts
whenever a quarter as many objects again have survived into the oldest
generation: measured, eight collections took 0.76 s of a 5.2 s run of 16
vehicles. Those messages are freed by their reference counts when the history
drops them; they hold no cycles. So during the run only the young generations
are collected, and the full collection waits until the end.

The youngest generation is collected after 10000 new objects rather than CPython's 700: a
step allocates a few hundred (a mission's reference message alone is 19 nested objects), and
the messages freed by their reference counts leave the list before any collection sees them.
Measured on the circle: trajectory_node, the largest allocator, 37-42 us per step with 700,
29-30 us with 10000; the other nodes the same.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

# A third threshold no run reaches: full collections only when asked for.
NEVER = 1_000_000_000
# New objects between two collections of the youngest generation during a run.
YOUNG = 10_000


@contextmanager
def full_collections_deferred() -> Iterator[None]:
    """Within the block, rarer young collections and no automatic full one; after it, the thresholds as
    they were and one full collection."""
    before = gc.get_threshold()
    gc.set_threshold(max(before[0], YOUNG), before[1], NEVER)
    try:
        yield
    finally:
        gc.set_threshold(*before)
        gc.collect()
