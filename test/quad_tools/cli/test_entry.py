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


@pytest.mark.parametrize(("raised", "code"), [(KeyboardInterrupt(), 130), ("wrapped", 130)])
def test_main_exits_130_when_the_imports_are_interrupted(
    monkeypatch: pytest.MonkeyPatch, raised: object, code: int
) -> None:
    real_import = builtins.__import__
    error = _import_error_from(KeyboardInterrupt()) if raised == "wrapped" else raised

    def fake_import(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "main" and args and args[2] == ("main",):  # from .main import main
            raise error  # type: ignore[misc]
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    assert entry.main() == code


def test_main_lets_a_real_import_error_through(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__
    error = _import_error_from(OSError("no such library"))

    def fake_import(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "main" and args and args[2] == ("main",):
            raise error
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(ImportError, match="initialization failed"):
        entry.main()
