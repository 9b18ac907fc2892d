"""Python's cyclic garbage collector held off while a composed graph runs, and run once at the end.

On the intra-process path every transient-local publisher keeps its last depth messages as
objects (what a late local subscription is given, as DDS would): with the contract's depth of
1000, tens of thousands of tracked objects for one vehicle and about a million for 16. They
hold no cycles and are freed by their reference counts when the history drops them, but until
then every collection walks them: first the full collections (measured: eight took 0.76 s of a
5.2 s run of 16 vehicles), then, once those were deferred, the young ones (measured on the
circle: 40 young collections of about 0.6 ms each, 10 us a step, most of it charged to
trajectory_node, whose reference message is 19 nested objects). A step makes no cyclic
garbage: a 6 s and a 20 s flight of the circle leave the same 542 unreachable objects for the
final collection. So during the run the collector is off, and it runs once when the block ends.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def collections_deferred() -> Iterator[None]:
    """Within the block, no automatic collection; after it, the collector as it was and one full collection."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
        gc.collect()
