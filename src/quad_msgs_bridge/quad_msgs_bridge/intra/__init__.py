"""An intra-process path for rclpy nodes that share a context, as rclcpp's intra-process manager is for C++.

Usage, for nodes composed into one process::

    rclpy.init(context=context)
    IntraProcess.enable(context)             # before the nodes are made
    nodes = [SimNode(context=context), ...]  # ComposableNode subclasses
    executor = IntraProcessExecutor(context=context)
    for node in nodes:
        executor.add_node(node)

See docs/intra-process.md.
"""

from .collection import collections_deferred
from .endpoints import IntraPublisher, LocalSubscription
from .executor import IntraProcessExecutor, events_executor
from .manager import IntraProcess, IntraProcessError, NodeCost
from .node import ComposableNode

__all__ = [
    "ComposableNode",
    "IntraProcess",
    "IntraProcessError",
    "IntraProcessExecutor",
    "IntraPublisher",
    "LocalSubscription",
    "NodeCost",
    "collections_deferred",
    "events_executor",
]
