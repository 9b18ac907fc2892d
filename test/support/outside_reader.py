"""A reader in a process of its own, as a user's logger would be: it writes every stamp it got, in order.

    python outside_reader.py --out FILE --qos keep_all|transient_local [--sleep S] [--die-after N] TOPIC...

It creates ``FILE.ready`` once its subscriptions exist, and writes ``FILE`` (JSON: topic ->
stamps in ns, in the order received) when nothing has come for ``--quiet`` s after the
first message, or on SIGTERM. ``--sleep`` makes each callback that slow (slower than the
flight); ``--die-after N`` ends the process with SIGKILL at its N-th message, as a crash
would, leaving its DDS readers to their lease.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import time
from pathlib import Path
from typing import Any

import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from tf2_msgs.msg import TFMessage

from quad_msgs_bridge.runtime import localhost_default

TYPES: dict[str, Any] = {
    "/odom": Odometry,
    "/clock": Clock,
    "/imu/data_raw": Imu,
    "/imu/data": Imu,
    "/command/motor_speed": JointState,
    "/motor_speeds": JointState,
    "/tf": TFMessage,
}

QOS = {
    "keep_all": QoSProfile(
        history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
    ),
    "transient_local": QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    ),
}


def stamp_of(msg: Any) -> int:
    if isinstance(msg, Clock):
        t = msg.clock
    elif isinstance(msg, TFMessage):
        t = msg.transforms[0].header.stamp
    else:
        t = msg.header.stamp
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--qos", choices=sorted(QOS), required=True)
    parser.add_argument("--sleep", type=float, default=0.0)
    parser.add_argument("--die-after", type=int, default=0)
    parser.add_argument("--quiet", type=float, default=3.0)
    parser.add_argument("--name", default="outside_reader")
    parser.add_argument("topics", nargs="+", choices=sorted(TYPES))
    args = parser.parse_args()
    localhost_default()
    rclpy.init()
    node = rclpy.create_node(args.name)
    got: dict[str, list[int]] = {t: [] for t in args.topics}
    total = [0]
    last = [0.0]

    def subscribe(topic: str) -> None:
        stamps = got[topic]

        def callback(msg: Any) -> None:
            stamps.append(stamp_of(msg))
            total[0] += 1
            last[0] = time.monotonic()
            if args.die_after and total[0] >= args.die_after:
                os.kill(os.getpid(), signal.SIGKILL)
            if args.sleep:
                time.sleep(args.sleep)

        node.create_subscription(TYPES[topic], topic, callback, QOS[args.qos])

    for topic in args.topics:
        subscribe(topic)
    stop = [False]
    signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__(0, True))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    Path(f"{args.out}.ready").write_text(str(os.getpid()))
    while not stop[0] and not (total[0] and time.monotonic() - last[0] > args.quiet):
        executor.spin_once(timeout_sec=0.05)
    args.out.write_text(json.dumps(got))
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
