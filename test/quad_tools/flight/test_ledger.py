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
