"""``quadsim render`` and ``plot`` argument parsing: --topic and --depth-range; nothing is read or drawn here."""

from __future__ import annotations

import re

import pytest

from quad_tools.cli import plot as plot_module
from quad_tools.cli import render as render_module
from quad_tools.cli.main import build_parser


def test_render_defaults_draw_the_flight() -> None:
    args = build_parser().parse_args(["render", "runs/x/bag"])
    assert args.func is render_module.main
    assert (args.bag, args.topic, args.depth_range, args.namespace) == ("runs/x/bag", None, None, "")
    assert (args.fps, args.speed, args.out) == (20.0, 1.0, None)


def test_render_topic_and_depth_range() -> None:
    argv = ["render", "bag", "--topic", "camera/depth/image_raw", "--depth-range", "0.5", "12", "--namespace", "quad0"]
    args = build_parser().parse_args(argv)
    assert args.topic == "camera/depth/image_raw" and args.namespace == "quad0"
    assert args.depth_range == [0.5, 12.0] and all(isinstance(v, float) for v in args.depth_range)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--depth-range", "1"], r"argument --depth-range: expected 2 arguments"),
        (["--depth-range", "a", "b"], r"argument --depth-range: invalid float value: 'a'"),
        (["--topic"], r"argument --topic: expected one argument"),
    ],
)
def test_render_bad_arguments_are_usage_errors(
    extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit, match=r"^2$"):
        build_parser().parse_args(["render", "bag", *extra])
    err = capsys.readouterr().err
    assert "usage: quadsim render" in err
    assert re.search(message, err), err


def test_plot_has_no_camera_option() -> None:
    args = build_parser().parse_args(["plot", "bag"])
    assert args.func is plot_module.main
    assert not hasattr(args, "topic")  # the contact sheet follows the bag, not an option


def test_render_help_names_the_new_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit, match=r"^0$"):
        build_parser().parse_args(["render", "--help"])
    help_text = capsys.readouterr().out
    assert "--topic TOPIC" in help_text and "--depth-range NEAR FAR" in help_text
