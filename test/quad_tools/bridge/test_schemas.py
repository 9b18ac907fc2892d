"""Every type the simulator publishes (and /tf's and a plain String) has the ros2msg schema a client decodes with."""

from __future__ import annotations

import foxglove
import pytest

from quad_msgs_bridge import contract
from quad_tools.bag.recorder import schema_for
from quad_tools.cli.nodehelper import message_type, type_name

TYPES = sorted({type_name(t.msg_type) for t in contract.ALL_TOPICS} | {"tf2_msgs/msg/TFMessage", "std_msgs/msg/String"})


@pytest.mark.parametrize("msgtype", TYPES)
def test_schema_names_every_field(msgtype: str) -> None:
    known = schema_for(msgtype)
    assert known is not None, msgtype
    msgdef, rihs01 = known
    assert rihs01.startswith("RIHS01_")
    top = msgdef.split("=" * 80)[0]  # the type's own fields; the nested types follow, each after a rule
    fields = message_type(msgtype).get_fields_and_field_types()
    for field in fields:
        assert any(line.split()[1:2] == [field] for line in top.splitlines() if line.strip()), (msgtype, field)


def test_the_nested_definitions_follow() -> None:
    known = schema_for("tf2_msgs/msg/TFMessage")
    assert known is not None
    assert "MSG: geometry_msgs/TransformStamped" in known[0]
    assert "MSG: builtin_interfaces/Time" in known[0]


def test_a_channel_carries_the_schema_as_the_bridge_makes_it() -> None:
    known = schema_for("nav_msgs/msg/Odometry")
    assert known is not None
    schema = foxglove.Schema(name="nav_msgs/msg/Odometry", encoding="ros2msg", data=known[0].encode())
    channel = foxglove.Channel("/odom", schema=schema, message_encoding="cdr", context=foxglove.Context())
    try:
        got = channel.schema()
        assert got is not None
        assert (got.name, got.encoding, bytes(got.data)) == ("nav_msgs/msg/Odometry", "ros2msg", known[0].encode())
        assert channel.message_encoding == "cdr"
    finally:
        channel.close()


def test_an_unknown_type_has_none() -> None:
    assert schema_for("quad_msgs/msg/NoSuchThing") is None
