"""Every integration test runs in a DDS domain of its own (fixtures: test/support/rosfixtures.py).

Every process a test starts is stopped by pid when the test ends, pass or fail.
"""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _own_domain(own_domain: int) -> int:
    return own_domain
