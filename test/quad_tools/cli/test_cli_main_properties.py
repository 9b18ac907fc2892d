"""Property tests of ``quadsim``'s argument parser: any argv either parses into a runnable verb or ends in
argparse's usage error (exit 2) or help (exit 0); never a traceback, and nothing is started. Only parsing:
no verb is run."""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from unittest import mock

import rclpy
from hypothesis import event, given, settings
from hypothesis import strategies as st

from quad_tools.cli.main import build_parser

# Deterministic (same examples on every run) and without a .hypothesis/ database in the tree.
FAST = settings(max_examples=250, deadline=None, derandomize=True, database=None)


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction | None:
    found = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return found[0] if found else None


def _leaves(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], Any]]:
    sub = _subparsers(parser)
    if sub is None:
        yield path, parser
        return
    for name, child in sub.choices.items():
        yield from _leaves(child, (*path, name))


LEAVES: dict[tuple[str, ...], argparse.ArgumentParser] = dict(_leaves(build_parser()))
VERB_WORDS = sorted({word for path in LEAVES for word in path})


def _options(parser: argparse.ArgumentParser) -> list[str]:
    return sorted({s for a in parser._actions for s in a.option_strings})


def _choices(parser: argparse.ArgumentParser) -> list[str]:
    return sorted({str(c) for a in parser._actions if a.choices and not isinstance(a.choices, dict) for c in a.choices})


ALL_OPTIONS = sorted({o for leaf in LEAVES.values() for o in _options(leaf)})

# Words an option's value could be: numbers of every shape, the special floats, dashes, empty.
VALUE = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e400", "-1", "0", "1.5", "-0.5", "3", "abc", "", " ", "-", "--", "-x"]),
    st.sampled_from(["---", "=", "--=", "-=1", "paper", "/tmp/x", "std_msgs/msg/String", "{data: 1}", "x:=1"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.text(max_size=6),
)


@st.composite
def argv_for(draw: st.DrawFn, path: tuple[str, ...], leaf: argparse.ArgumentParser) -> list[str]:
    options = [*_options(leaf), "-h", "--help", "--bogus"]
    long_options = [o for o in _options(leaf) if o.startswith("--")]
    token = st.one_of(
        st.sampled_from(options),
        st.sampled_from(options).flatmap(lambda o: VALUE.map(lambda v: f"{o}={v}")),
        st.sampled_from(long_options or ["--x"]).flatmap(  # abbreviations, some of them ambiguous
            lambda o: st.integers(3, max(3, len(o) - 1)).map(lambda n: o[:n])
        ),
        st.sampled_from(_choices(leaf) or ["x"]),
        st.sampled_from(VERB_WORDS),
        VALUE,
    )
    head = draw(st.sampled_from([list(path), list(path), list(path[:-1]), [], [*path, *path]]))
    return head + draw(st.lists(token, max_size=8))


ARGV = st.one_of(
    st.sampled_from(sorted(LEAVES.items())).flatmap(lambda item: argv_for(*item)),
    st.lists(st.one_of(st.sampled_from(VERB_WORDS + ALL_OPTIONS), VALUE), max_size=8),
    st.lists(st.text(max_size=10), max_size=6),
)


def _forbidden(*args: object, **kwargs: object) -> None:
    raise AssertionError("parsing must not start rclpy, a process or a verb")


def parse(argv: list[str]) -> tuple[argparse.Namespace | int, str, str]:
    """Parse only, with rclpy and processes forbidden; (namespace or exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with (
        mock.patch.object(rclpy, "init", _forbidden),
        mock.patch.object(subprocess, "Popen", _forbidden),
        mock.patch.object(os, "execvp", _forbidden),
        mock.patch.object(os, "execv", _forbidden),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
    ):
        try:
            result: argparse.Namespace | int = build_parser().parse_args(argv)
        except SystemExit as exc:
            result = exc.code if isinstance(exc.code, int) else -1
    return result, out.getvalue(), err.getvalue()


def leaf_of(ns: argparse.Namespace) -> tuple[tuple[str, ...], argparse.ArgumentParser]:
    """Follow the verb and sub-verb the namespace names down to its leaf parser."""
    parser: argparse.ArgumentParser = build_parser()
    path: tuple[str, ...] = ()
    while (sub := _subparsers(parser)) is not None:
        word = getattr(ns, sub.dest)
        assert word in sub.choices, (sub.dest, word)
        path, parser = (*path, word), sub.choices[word]
    return path, parser


def check_values(ns: argparse.Namespace, leaf: argparse.ArgumentParser) -> None:
    """Every option holds its default or a value of its declared type, within its choices."""
    for action in leaf._actions:
        if action.dest in (argparse.SUPPRESS, "help"):
            continue
        value = getattr(ns, action.dest)
        if value == action.default and type(value) is type(action.default):
            continue
        if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
            assert isinstance(value, bool)
            continue
        values = value if isinstance(value, list) else [value]
        if action.nargs == argparse.REMAINDER:
            assert all(isinstance(v, str) for v in values)
            continue
        for v in values:
            if action.const is not None and v == action.const:
                continue
            ours = getattr(action.type, "__name__", "").startswith("_") or getattr(
                action.type, "__module__", ""
            ).startswith("quad_tools")
            if ours:  # our checks (netports.port_number, the verbs' own): what they say they return
                returns = typing.get_type_hints(action.type)["return"]
                assert isinstance(v, returns) and not isinstance(v, bool), (action.dest, v)
            elif action.type is float:
                assert isinstance(v, float), (action.dest, v)
            elif action.type is int:
                assert isinstance(v, int) and not isinstance(v, bool), (action.dest, v)
            elif action.type is Path:
                assert isinstance(v, Path), (action.dest, v)
            else:
                assert isinstance(v, str), (action.dest, v)
            if action.choices is not None:
                assert v in action.choices, (action.dest, v)


def accepts(check: Any, word: str) -> bool:
    try:
        check(word)
    except argparse.ArgumentTypeError:
        return False
    return True


def asks_for_help(argv: list[str]) -> bool:
    """Only a word like -h, -th or --he(lp) can print help (argparse stops at ``--``)."""
    words = argv[: argv.index("--")] if "--" in argv else argv
    return any(w.startswith("--h") or (w.startswith("-") and not w.startswith("--") and "h" in w) for w in words)


WORD = st.sampled_from(["paper", "/tmp/x", "quad_sim", "sim_node", "/chatter", "std_msgs/msg/String", "a.b", "x"])


@st.composite
def valid_argv(draw: st.DrawFn, path: tuple[str, ...], leaf: argparse.ArgumentParser) -> tuple[list[str], dict]:
    """A command line the verb accepts, and what the namespace must then hold."""
    positionals: list[str] = []
    options: list[str] = []
    remainder: list[str] | None = None  # run PACKAGE EXECUTABLE ...: the rest goes to the node
    expected: dict[str, Any] = {}
    exclusive = [list(group._group_actions) for group in leaf._mutually_exclusive_groups]
    skip = {id(a) for group in exclusive for a in group}
    for group in exclusive:  # at most one of each group
        chosen = draw(st.sampled_from([None, *group]))
        skip.discard(id(chosen))
    for action in leaf._actions:
        if isinstance(action, argparse._HelpAction) or id(action) in skip:
            continue
        if not action.option_strings:  # a positional
            if action.nargs == argparse.REMAINDER:
                remainder = draw(st.lists(st.one_of(WORD, VALUE), max_size=4))
                expected[action.dest] = remainder
            elif action.nargs in ("?", "*") and draw(st.booleans()):
                continue
            elif action.nargs in ("*", "+"):
                words = draw(st.lists(WORD, min_size=1, max_size=3))
                positionals += words
                expected[action.dest] = [action.type(w) if action.type else w for w in words]
            else:
                word = draw(WORD)
                positionals.append(word)
                expected[action.dest] = action.type(word) if action.type else word
            continue
        if not action.required and not draw(st.booleans()):  # a required option (tune --trials) always
            continue
        flag = draw(st.sampled_from(action.option_strings))
        if action.nargs == 0:  # store_true
            options.append(flag)
            expected[action.dest] = True
            continue
        if action.nargs == "?" and draw(st.booleans()):
            options.append(flag)
            expected[action.dest] = action.const
            continue
        count = action.nargs if isinstance(action.nargs, int) else 1  # render --depth-range NEAR FAR: 2
        if action.choices is not None:
            words = [draw(st.sampled_from(sorted(action.choices))) for _ in range(count)]
        elif action.type is int:
            words = [str(draw(st.integers(0, 10**6))) for _ in range(count)]
        elif action.type is float or action.type not in (None, Path):  # float or a number check
            words = []
            for _ in range(count):
                word = repr(draw(st.floats(1e-3, 1e6)))
                try:
                    action.type(word)
                except argparse.ArgumentTypeError:  # a check that takes whole numbers only (--vehicles, ports)
                    # ... in a range of its own: ports up to 65535, a window of steps up to 500.
                    candidates = (str(draw(st.integers(1, hi))) for hi in (65535, 500, 1))
                    word = next(w for w in candidates if accepts(action.type, w))
                words.append(word)
        else:
            words = draw(st.lists(WORD, min_size=1, max_size=3)) if action.nargs in ("+", "*") else [draw(WORD)]
        converted = [action.type(w) if action.type else w for w in words]
        if isinstance(action, argparse._AppendAction):  # a repeatable option: a list of its values
            expected[action.dest] = converted
        else:
            many = action.nargs in ("+", "*") or isinstance(action.nargs, int)
            expected[action.dest] = converted if many else converted[0]
        options += [flag, *words] if draw(st.booleans()) or len(words) > 1 else [f"{flag}={words[0]}"]
    if remainder is not None:  # options first: everything after the positionals is the node's
        return [*path, *options, *positionals, *remainder], expected
    return [*path, *positionals, *options], expected


VALID = st.sampled_from(sorted(LEAVES.items())).flatmap(lambda item: valid_argv(*item))


@st.composite
def near_valid_argv(draw: st.DrawFn) -> list[str]:
    """A well-formed command line with up to two words inserted, dropped or replaced."""
    argv, _ = draw(VALID)
    noise = st.one_of(st.sampled_from(VERB_WORDS + ALL_OPTIONS), VALUE)
    for _ in range(draw(st.integers(0, 2))):
        i = draw(st.integers(0, len(argv)))
        edit = draw(st.sampled_from(["insert", "drop", "replace"]))
        if edit == "insert" or i == len(argv):
            argv.insert(i, draw(noise))
        elif edit == "drop":
            del argv[i]
        else:
            argv[i] = draw(noise)
    return argv


@FAST
@given(case=VALID)
def test_a_well_formed_command_line_parses_to_what_it_says(case: tuple[list[str], dict]) -> None:
    argv, expected = case
    result, out, err = parse(argv)
    assert isinstance(result, argparse.Namespace), (argv, result, err)
    assert out == "" and err == ""
    path, leaf = leaf_of(result)
    assert list(path) == argv[: len(path)]
    assert result.func is leaf.get_default("func")
    for dest, value in expected.items():
        assert getattr(result, dest) == value, (argv, dest)
    check_values(result, leaf)


@FAST
@given(argv=st.one_of(ARGV, near_valid_argv()))
def test_any_argv_parses_or_is_a_usage_error_and_starts_nothing(argv: list[str]) -> None:
    result, out, err = parse(argv)
    assert "Traceback" not in out + err
    if isinstance(result, argparse.Namespace):
        event("parsed")
        assert out == "" and err == ""
        path, leaf = leaf_of(result)
        assert path in LEAVES and result.verb == path[0]
        assert callable(result.func) and result.func is leaf.get_default("func")
        check_values(result, leaf)
    elif result == 2:
        event("usage error")
        assert out == ""
        assert err.count("usage: quadsim") == 1, err
        last = err.rstrip("\n").splitlines()[-1]
        assert last.startswith("quadsim") and ": error: " in last, last
    else:
        event("help")
        assert result == 0, (result, out, err)
        assert asks_for_help(argv), argv
        assert out.startswith("usage: quadsim") and err == ""


@settings(max_examples=len(LEAVES) * 3, deadline=None, derandomize=True, database=None)
@given(path=st.sampled_from(sorted(LEAVES)), flag=st.sampled_from(["-h", "--help", "--he"]))
def test_every_verb_prints_its_help(path: tuple[str, ...], flag: str) -> None:
    result, out, err = parse([*path, flag])
    assert result == 0 and err == ""
    assert out.startswith(f"usage: quadsim {' '.join(path)}")


def test_the_leaves_are_the_documented_verbs() -> None:
    """The generators above are built from the parser itself; make sure they see every verb."""
    assert {("fly",), ("run",), ("bag", "record"), ("bag", "play"), ("topic", "pub"), ("param", "set")} <= set(LEAVES)
    assert all(callable(leaf.get_default("func")) for leaf in LEAVES.values())
