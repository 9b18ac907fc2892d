"""Every integration test runs in a DDS domain of its own (fixtures: test/support/rosfixtures.py).

Every process a test starts is stopped by pid when the test ends, pass or fail.
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterator

import pytest
from clisim import stop


@pytest.fixture(autouse=True)
def _own_domain(own_domain: int) -> int:
    return own_domain


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[bytes]]]:
    """The processes a test starts (append them): each stopped by its pid when the test ends, pass or fail."""
    started: list[subprocess.Popen[bytes]] = []
    try:
        yield started
    finally:
        for proc in started:
            stop(proc)
