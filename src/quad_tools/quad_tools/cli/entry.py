"""The ``quadsim`` console script: main.py imported under the Ctrl-C handler.

Importing the verbs (rclpy, matplotlib) takes most of a second; a Ctrl-C in that
time ends quadsim with exit code 130, like one at any later moment, not with a
traceback from the middle of an import.
"""

from __future__ import annotations


def interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is, or was caused by, a Ctrl-C.

    rclpy loads its C extension through rpyutils, which turns whatever stops the load into an
    ImportError raised from it: a Ctrl-C that lands in that load arrives as an ImportError whose
    cause is the KeyboardInterrupt (seen in test_faults.py's Ctrl-C during start-up).
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False


def main() -> int:
    try:
        from .main import main as run

        return run()
    except KeyboardInterrupt:
        return 130
    except ImportError as exc:
        if interrupted(exc):
            return 130
        raise
