"""The tests that send SIGINT test something: neither this process nor the ones it starts ignore it."""

from __future__ import annotations

import signal
import subprocess
import sys


def test_sigint_is_not_ignored_here_or_in_a_child() -> None:
    assert signal.getsignal(signal.SIGINT) != signal.SIG_IGN  # inherited, it reads as a plain 1
    child = subprocess.run(
        [sys.executable, "-c", "import signal; print(signal.getsignal(signal.SIGINT) == signal.SIG_IGN)"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert child.stdout.strip() == "False", "a child of the test process ignores SIGINT"
