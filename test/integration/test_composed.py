"""The layouts of ``fly`` run the same nodes: every layout must give the same messages."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from bagsupport import topic_digests
from clockwatch import ClockWatcher
from rosharness import RosHarness, fresh_domain, wait_for

pytestmark = pytest.mark.integration


QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def fly(out: Path, *extra: str) -> dict[str, object]:
    args = [QUADSIM, "fly", "--duration", "2", "--out", str(out), "--quiet", "--no-plot"]
    args += ["--gyro-noise", "0.01", "--accel-noise", "0.05", "--seed", "3", *extra]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    summary: dict[str, object] = json.loads((out / "summary.json").read_text())
    return summary


def test_every_layout_gives_the_same_messages_byte_for_byte(tmp_path: Path) -> None:
    """One process per node over DDS, every node in fly's process over DDS, and the default:
    every node in fly's process on the intra-process path."""
    isolated = fly(tmp_path / "isolated", "--isolated")
    fresh_domain()  # a run must not see the previous one's endpoints while their leases last
    over_dds = fly(tmp_path / "over_dds", "--no-intra-process")
    fresh_domain()
    intra = fly(tmp_path / "intra")
    assert (isolated["layout"], over_dds["layout"], intra["layout"]) == ("isolated", "composed", "composed")
    assert (isolated["intra_process"], over_dds["intra_process"], intra["intra_process"]) == (False, False, True)
    assert intra["node_exit_codes"] == {"sim_node": 0, "filter_node": 0, "pid_node": 0, "setpoint_node": 0}
    assert (tmp_path / "intra" / "params.yaml").is_file()
    assert not (tmp_path / "intra" / "logs").exists()  # one process: its output is fly's
    a = topic_digests(tmp_path / "isolated" / "bag")
    assert len(a) == 10  # the chain's 7 topics, /tf, /tf_static and /robot_description
    assert topic_digests(tmp_path / "over_dds" / "bag") == a
    assert topic_digests(tmp_path / "intra" / "bag") == a
    assert intra["steps"] == over_dds["steps"] == isolated["steps"] == 2 * 500 + 1


def test_ctrl_c_stops_a_composed_run_and_keeps_every_message(tmp_path: Path, ros: RosHarness) -> None:
    import ast
    import signal

    from bagsupport import read_mcap
    from flyprocs import FlyRun, tagged

    # Interrupted once it is flying, however long the start took (clockwatch.py says why).
    watcher = ros.add(ClockWatcher)
    run = FlyRun(tmp_path, ("--composed", "--duration", "30", "--no-plot")).start()
    try:

        def flying() -> bool:
            assert run.proc.poll() is None, run.proc.communicate()
            return watcher.latest_ns >= 2_000_000_000  # type: ignore[attr-defined]

        wait_for(flying, timeout=300, what="the composed flight to reach 2 s of sim time")
        run.proc.send_signal(signal.SIGINT)
        assert run.wait(120) == 130, run.stderr
    finally:
        run.kill_all()
    assert "Traceback" not in run.stderr
    lines = [line for line in run.stderr.splitlines() if "published {" in line]
    assert lines, run.stderr
    published = ast.literal_eval(lines[-1].split("published ", 1)[1])
    counts = read_mcap(next((tmp_path / "bag").glob("*.mcap"))).counts
    for topic, n in published.items():
        assert counts.get("/" + topic.lstrip("/"), 0) == n, (topic, counts, published)
    assert counts["/clock"] > 500
    assert not tagged(run.tag)


# Three flights one after the other in one process, as a campaign's Ray worker flies them.
MANY_IN_ONE = """
import argparse, json, sys
from pathlib import Path
from quad_tools.flight.options import add_arguments, plan_from_args, run_plan

from quad_msgs_bridge.intra import IntraProcessExecutor

shut = []
real = IntraProcessExecutor.shutdown
def shutdown(self, *args, **kwargs):
    shut.append(1)
    return real(self, *args, **kwargs)
IntraProcessExecutor.shutdown = shutdown
out = []
for i in range(3):
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    here = Path(sys.argv[1]) / str(i)
    args = parser.parse_args(["--quiet", "--no-plot", "--no-record", "--duration", "2", "--sensors", "adis16448",
                              "--out", str(here)])
    code = run_plan(plan_from_args(args))
    summary = json.loads((here / "summary.json").read_text())
    out.append({"code": code, "steps": summary["steps"], "roll": summary["roll_segments"],
                "altitude": summary["altitude_overshoot_percent"], "executors_shut_down": len(shut)})
print(json.dumps(out))
"""


def test_flights_one_after_the_other_in_one_process_are_the_same_flight(tmp_path: Path) -> None:
    """A campaign worker flies many: each flight must leave nothing running that the next one meets."""
    done = subprocess.run(
        [sys.executable, "-c", MANY_IN_ONE, str(tmp_path)], capture_output=True, text=True, timeout=600,
        env=dict(os.environ),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    runs = json.loads(done.stdout.strip().splitlines()[-1])
    assert [r["executors_shut_down"] for r in runs] == [1, 2, 3]  # each flight shut its executor down
    first = {k: v for k, v in runs[0].items() if k != "executors_shut_down"}
    for later in runs[1:]:
        assert {k: v for k, v in later.items() if k != "executors_shut_down"} == first
