"""The simulator's ledger against the bag: what makes a run ``incomplete`` rather than ``ok``."""

from __future__ import annotations

from pathlib import Path

from quad_tools.flight import ledger
from quad_tools.flight.flight import Outcome


def test_the_ledger_line_of_a_simulators_log_is_read(tmp_path: Path) -> None:
    log = tmp_path / "sim_node.log"
    log.write_text(
        "[INFO] [1] [sim_node]: published {'imu/data_raw': 3, '/clock': 3}\n"
        "[INFO] [2] [sim_node]: published {'imu/data_raw': 5, '/clock': 5, 'quad0/odom': 5}\n"
        "[INFO] [3] [sim_node]: per step: physics 80 us\n"
    )
    assert ledger.from_log(log) == {"/imu/data_raw": 5, "/clock": 5, "/quad0/odom": 5}  # the last one
    (tmp_path / "none.log").write_text("nothing here\n")
    assert ledger.from_log(tmp_path / "none.log") is None
    assert ledger.from_log(tmp_path / "absent.log") is None


def test_a_topic_the_bag_holds_fewer_of_is_named() -> None:
    published = {"/odom": 3001, "/clock": 3001, "/tf_static": 1}
    assert ledger.missing(published, {"/odom": 3001, "/clock": 3001, "/tf_static": 1}) == {}
    assert ledger.missing(published, {"/odom": 173, "/clock": 3001}) == {
        "/odom": {"published": 3001, "recorded": 173},
        "/tf_static": {"published": 1, "recorded": 0},
    }


def test_an_incomplete_bag_is_a_status_of_its_own() -> None:
    outcome = Outcome()
    assert outcome.status == "ok"
    outcome.missing = {"/odom": {"published": 3001, "recorded": 173}}
    assert outcome.status == ledger.INCOMPLETE == "incomplete"
    outcome.interrupted = True
    assert outcome.status == "interrupted"  # an interrupted run lacks the rest anyway


# --- fly's listener against the ledger ------------------------------------------------------------


def test_the_listener_is_compared_on_the_topics_it_subscribes_only() -> None:
    published = {"/clock": 3002, "/odom": 3002, "/imu/data_raw": 3002, "/tf_static": 1}
    received = {"/clock": 3002, "/odom": 3002, "/setpoint": 3001}  # /setpoint: another node's, not in the ledger
    assert ledger.seen(published, received) == {
        "/clock": {"published": 3002, "received": 3002},
        "/odom": {"published": 3002, "received": 3002},
    }
    assert ledger.unseen(published, received) == {}


def test_a_topic_the_listener_received_fewer_of_is_named() -> None:
    published = {"/clock": 3002, "/quad0/odom": 3002, "/quad1/odom": 3002, "/sim/events": 0}
    received = {"/clock": 3002, "/quad0/odom": 597, "/quad1/odom": 3002, "/sim/events": 0}
    assert ledger.unseen(published, received) == {"/quad0/odom": {"published": 3002, "received": 597}}
    assert ledger.describe(ledger.unseen(published, received), "received") == "/quad0/odom 597 of 3002"


def test_re_sends_count_so_one_first_of_stamp_short_is_still_short() -> None:
    # 3001 steps and one start-up re-send: a listener that kept the 3001 stamps but missed the
    # re-send received fewer messages than were sent, and says so.
    assert ledger.unseen({"/clock": 3002}, {"/clock": 3001}) == {"/clock": {"published": 3002, "received": 3001}}
    assert ledger.unseen({"/clock": 3002}, {"/clock": 3003}) == {}  # more (another publisher): not a loss


def test_a_listener_short_of_messages_makes_the_run_incomplete() -> None:
    outcome = Outcome()
    outcome.unseen = {"/odom": {"published": 3001, "received": 443}}
    assert outcome.status == ledger.INCOMPLETE
    outcome.stall = object()  # type: ignore[assignment]
    assert outcome.status == "controller_timeout"  # a stalled run lacks the rest anyway
