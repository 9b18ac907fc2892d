"""Every verb of ``quadsim``, in one table: what it is called, its help line, and the module that is it.

A verb is a module with ``add_arguments(parser)`` and ``main(args) -> int``, as ros2cli's verbs
are classes with those two methods; a group (``bag``, ``topic``, ``node``, ``param``) is a name
over verbs of its own. main.py builds the parser from this table and nothing else, so adding a
verb is one module and one line here.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from types import ModuleType

from . import bench, bridge, export, fly, plot, render, run, sweep, tune, validate
from . import eval as eval_verb
from . import view as view_verb
from .bag import info as bag_info
from .bag import play as bag_play
from .bag import record as bag_record
from .bag import reindex as bag_reindex
from .node import list as node_list
from .param import dump as param_dump
from .param import get as param_get
from .param import list as param_list
from .param import set as param_set
from .topic import echo as topic_echo
from .topic import hz as topic_hz
from .topic import info as topic_info
from .topic import list as topic_list
from .topic import pub as topic_pub


@dataclass(frozen=True)
class Verb:
    name: str
    help: str
    module: ModuleType | None = None  # a leaf: add_arguments and main
    verbs: tuple[Verb, ...] = ()  # a group: its verbs


def _leaf(name: str, help_text: str, module: ModuleType) -> Verb:
    return Verb(name, help_text, module)


VERBS: tuple[Verb, ...] = (
    _leaf("fly", "fly a scenario over the node graph and write summary.json", fly),
    _leaf("run", "run a package's executable, like ros2 run", run),
    _leaf("validate", "compare the PyBullet world with the RK4 reference model", validate),
    _leaf("bench", "measure the simulator and the graph; write docs/benchmarks.md", bench),
    _leaf("sweep", sweep.HELP, sweep),
    _leaf("tune", tune.HELP, tune),
    Verb(
        "bag",
        "record, inspect, play and repair rosbag2 bags, like ros2 bag",
        verbs=(
            _leaf("record", "record topics into a new bag (MCAP), until Ctrl-C", bag_record),
            _leaf("info", "print a bag's files, duration, topics and counts", bag_info),
            _leaf("play", "republish a bag's messages at the recorded pace", bag_play),
            _leaf("reindex", "rebuild metadata.yaml and the MCAP summary of a bag cut off by a crash", bag_reindex),
        ),
    ),
    Verb(
        "topic",
        "inspect and talk to topics, like ros2 topic",
        verbs=(
            _leaf("list", "output a list of available topics", topic_list),
            _leaf("info", "print information about a topic", topic_info),
            _leaf("echo", "output messages from a topic", topic_echo),
            _leaf("hz", "print the average publishing rate to screen", topic_hz),
            _leaf("pub", "publish a message to a topic", topic_pub),
        ),
    ),
    Verb("node", "inspect nodes, like ros2 node", verbs=(_leaf("list", node_list.HELP, node_list),)),
    Verb(
        "param",
        "inspect and change node parameters, like ros2 param",
        verbs=(
            _leaf("list", param_list.HELP, param_list),
            _leaf("get", param_get.HELP, param_get),
            _leaf("set", param_set.HELP, param_set),
            _leaf("dump", param_dump.HELP, param_dump),
        ),
    ),
    _leaf("plot", plot.HELP, plot),
    _leaf("render", render.HELP, render),
    _leaf("view", view_verb.HELP, view_verb),
    _leaf("bridge", bridge.HELP, bridge),
    _leaf("export", export.HELP, export),
    _leaf("eval", eval_verb.HELP, eval_verb),
)


def add_verbs(subparsers: argparse._SubParsersAction[argparse.ArgumentParser], verbs: tuple[Verb, ...]) -> None:
    """One parser per verb, its arguments from its module and ``func`` set to its main; groups recurse."""
    for verb in verbs:
        parser = subparsers.add_parser(verb.name, help=verb.help, description=verb.help)
        if verb.module is not None:
            verb.module.add_arguments(parser)
            parser.set_defaults(func=verb.module.main)
        else:
            # dest names as before (bag_verb, topic_verb, ...): scripts and tests read them.
            sub = parser.add_subparsers(dest=f"{verb.name}_verb", metavar="VERB", required=True)
            add_verbs(sub, verb.verbs)
