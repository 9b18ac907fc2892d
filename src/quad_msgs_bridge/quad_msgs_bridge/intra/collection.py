"""Python's full garbage collections held off while a composed graph runs.

On the intra-process path every transient-local publisher keeps its last depth
messages as objects (what a late local subscription is given, as DDS would):
with the contract's depth of 1000 and 16 vehicles, about a million tracked
objects. CPython walks all of them in each full collection, which it starts
whenever a quarter as many objects again have survived into the oldest
generation: measured, eight collections took 0.76 s of a 5.2 s run of 16
vehicles. Those messages are freed by their reference counts when the history
drops them; they hold no cycles. So during the run only the young generations
are collected, as usual, and the full collection waits until the end.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

# A third threshold no run reaches: full collections only when asked for.
NEVER = 1_000_000_000


@contextmanager
def full_collections_deferred() -> Iterator[None]:
    """Within the block, no automatic full collection; after it, the thresholds as they were and one."""
    before = gc.get_threshold()
    gc.set_threshold(before[0], before[1], NEVER)
    try:
        yield
    finally:
        gc.set_threshold(*before)
        gc.collect()
