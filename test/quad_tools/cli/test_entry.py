"""The console script's Ctrl-C rule: an interrupt during the imports is exit code 130, whatever wraps it."""

from __future__ import annotations

import builtins
from typing import Any

import pytest

from quad_tools.cli import entry


def _import_error_from(cause: BaseException) -> ImportError:
    try:
        try:
            raise cause
        except BaseException as exc:
            raise ImportError("initialization failed") from exc
    except ImportError as wrapped:
        return wrapped


def test_a_ctrl_c_wrapped_by_an_import_is_still_a_ctrl_c() -> None:
    assert entry.interrupted(KeyboardInterrupt())
    assert entry.interrupted(_import_error_from(KeyboardInterrupt()))
    assert not entry.interrupted(_import_error_from(OSError("no such library")))
    assert not entry.interrupted(ImportError("plain"))


def test_a_loop_of_causes_ends() -> None:
    a, b = ImportError("a"), ImportError("b")
    a.__cause__, b.__cause__ = b, a
    assert not entry.interrupted(a)


def _failing_import(monkeypatch: pytest.MonkeyPatch, error: BaseException) -> None:
    """``from .main import main`` in entry.main raises ``error``; every other import is real."""
    real_import = builtins.__import__

    def fake_import(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "main" and args and args[2] == ("main",):
            raise error
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)


@pytest.mark.parametrize(
    "error", [KeyboardInterrupt(), _import_error_from(KeyboardInterrupt())], ids=["plain", "wrapped"]
)
def test_main_exits_130_when_the_imports_are_interrupted(monkeypatch: pytest.MonkeyPatch, error: BaseException) -> None:
    _failing_import(monkeypatch, error)
    assert entry.main() == 130


def test_main_lets_a_real_import_error_through(monkeypatch: pytest.MonkeyPatch) -> None:
    _failing_import(monkeypatch, _import_error_from(OSError("no such library")))
    with pytest.raises(ImportError, match="initialization failed"):
        entry.main()
