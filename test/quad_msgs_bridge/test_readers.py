"""The rules for readers outside the process (quad_msgs_bridge.readers), with fake publishers and a fake clock."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

from quad_msgs_bridge.readers import (
    AckGate,
    Reader,
    Settle,
    born,
    describe_readers,
    guid_pid16,
    note_birth,
    participant_of,
    pid_is_16_bits,
    process_state,
)


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@dataclass
class FakePub:
    topic_name: str
    readers: int = 0
    clock: Clock | None = None
    acks_after: float = 0.0  # wall s each wait takes until acknowledged; inf: never
    waits: list[float] = field(default_factory=list)

    def outside_readers(self) -> int:
        return self.readers

    def wait_acked(self, seconds: float) -> bool:
        self.waits.append(seconds)
        assert self.clock is not None
        if self.acks_after <= seconds:
            self.clock.t += self.acks_after
            return True
        self.clock.t += seconds
        self.acks_after -= seconds
        return False


def gate_of(pubs: list[FakePub], clock: Clock, *, window: int = 10, timeout: float = 2.0) -> tuple[AckGate, list[str]]:
    warnings: list[str] = []
    for pub in pubs:
        pub.clock = clock
    gate = AckGate(
        lambda: pubs,
        window=window,
        timeout=timeout,
        warn=warnings.append,
        name_readers=lambda t: f"reader of {t}",
        now=clock,
    )
    return gate, warnings


def test_the_gate_waits_at_every_window_and_only_for_publishers_with_readers_outside() -> None:
    clock = Clock()
    odom, clock_topic = FakePub("/odom", readers=1, acks_after=0.004), FakePub("/clock", readers=0)
    gate, warnings = gate_of([odom, clock_topic], clock, window=10)
    for step in range(1, 31):
        gate.after_step(step)
    assert len(odom.waits) == 3  # steps 10, 20, 30; one slice each: acknowledged within it
    assert clock_topic.waits == []  # nobody outside: never asked
    assert gate.waits == 3 and gate.seconds == pytest.approx(0.012)
    assert warnings == []


def test_with_no_reader_outside_the_gate_costs_nothing_but_counting() -> None:
    clock = Clock()
    pubs = [FakePub(f"/t{i}") for i in range(5)]
    gate, _ = gate_of(pubs, clock, window=1)
    for step in range(1, 101):
        gate.after_step(step)
    assert gate.waits == 0 and gate.seconds == 0.0
    assert all(p.waits == [] for p in pubs)


def test_window_0_turns_the_gate_off() -> None:
    clock = Clock()
    pub = FakePub("/odom", readers=1)
    gate, _ = gate_of([pub], clock, window=0)
    for step in range(1, 1001):
        gate.after_step(step)
    assert pub.waits == []


def test_a_reader_that_never_acknowledges_is_named_once_and_no_longer_waited_for() -> None:
    clock = Clock()
    odom = FakePub("/odom", readers=2, acks_after=float("inf"))
    tf = FakePub("/tf", readers=1, acks_after=0.001)
    gate, warnings = gate_of([odom, tf], clock, timeout=2.0)
    gate.after_step(10)
    assert clock.t == pytest.approx(2.0 + 0.005 + 0.001, abs=0.006)  # the timeout, then /tf as usual
    assert warnings == [
        "/odom: reader of /odom did not acknowledge within 2 s (reader_timeout); no longer waited for on /odom"
    ]
    assert gate.is_stalled("/odom") and not gate.is_stalled("/tf")
    asked = len(odom.waits)
    gate.after_step(20)
    gate.after_step(30)
    assert len(odom.waits) == asked  # stalled: not asked again while its readers are still matched
    assert len(tf.waits) == 3  # the other topic is still waited for
    assert len(warnings) == 1


def test_once_the_stalled_reader_has_gone_the_others_are_waited_for_again() -> None:
    clock = Clock()
    odom = FakePub("/odom", readers=2, acks_after=float("inf"))
    gate, warnings = gate_of([odom], clock)
    gate.after_step(10)
    assert gate.is_stalled("/odom")
    odom.readers, odom.acks_after = 1, 0.002  # its lease ran out: one reader left, which acknowledges
    asked = len(odom.waits)
    gate.after_step(20)
    assert len(odom.waits) == asked + 1 and not gate.is_stalled("/odom")
    assert len(warnings) == 1


@pytest.mark.parametrize(
    ("window", "timeout", "match"), [(-1, 1.0, "window must be >= 0"), (5, 0.0, "timeout must be > 0")]
)
def test_a_bad_gate_is_refused(window: int, timeout: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        AckGate(lambda: [], window=window, timeout=timeout, warn=print)


# -- before step 0 -------------------------------------------------------------------------


def test_settle_waits_for_the_participants_age_then_for_quiet() -> None:
    settle = Settle(born=0.0, start=0.2, bound=3.0, min_age=1.0, quiet=0.3)
    assert not settle.update("a", [], 0.2)
    assert not settle.update("a", [], 0.9)  # quiet long enough, but too young
    assert not settle.update("b", [], 1.0)  # a change: quiet starts again
    assert not settle.update("b", [], 1.2)
    assert settle.update("b", [], 1.31)
    assert not settle.timed_out(1.31)


def test_settle_waits_while_anything_is_pending_and_gives_up_at_its_bound() -> None:
    settle = Settle(born=0.0, start=0.0, bound=3.0, min_age=0.5, quiet=0.1)
    assert not settle.update("a", ["readers of /odom"], 1.0)
    assert not settle.update("a", ["readers of /odom"], 2.9)
    assert settle.update("a", ["readers of /odom"], 3.0)
    assert settle.timed_out(3.0)


def test_settle_bound_0_starts_at_once() -> None:
    assert Settle(born=5.0, start=5.0, bound=0.0).update("a", ["x"], 5.0)


def test_a_context_keeps_the_time_of_its_first_node() -> None:
    class Ctx:
        pass

    ctx, other = Ctx(), Ctx()
    note_birth(ctx, now=10.0)
    note_birth(ctx, now=12.0)
    assert born(ctx, default=99.0) == 10.0
    assert born(other, default=99.0) == 99.0


# -- who a reader is ----------------------------------------------------------------------------


def test_guid_carries_the_low_16_bits_of_the_pid_and_the_participant() -> None:
    # A reader's GUID as rmw_fastrtps gave it here, for a process of pid 16713 (0x4149).
    gid = bytes.fromhex("010f78fd4941bc650000000000001304")
    assert guid_pid16(gid) == 16713
    assert participant_of(gid) == gid[:12]
    with pytest.raises(ValueError, match="at least 12 bytes"):
        guid_pid16(b"\x01\x0f")


def fake_proc(tmp_path: Path, processes: dict[int, str], pid_max: int = 32768) -> Path:
    for pid, state in processes.items():
        (tmp_path / str(pid)).mkdir()
        (tmp_path / str(pid) / "stat").write_text(f"{pid} (python3 x) y) {state} 1 2 3\n")
    (tmp_path / "sys" / "kernel").mkdir(parents=True)
    (tmp_path / "sys" / "kernel" / "pid_max").write_text(f"{pid_max}\n")
    return tmp_path


def test_process_state_reads_proc(tmp_path: Path) -> None:
    proc = fake_proc(tmp_path, {100: "S", 200: "T", 300: "Z", 65636: "R"})
    assert process_state(100, proc) == "running"
    assert process_state(200, proc) == "stopped"
    assert process_state(300, proc) == "gone"  # a zombie holds no reader
    assert process_state(400, proc) == "gone"
    assert process_state(65636 & 0xFFFF, proc) == "running"  # 65636 ends in 100: either may be it
    assert pid_is_16_bits(proc)


def test_with_larger_pids_the_guid_holds_part_of_the_pid(tmp_path: Path) -> None:
    (tmp_path / "big").mkdir()
    assert not pid_is_16_bits(fake_proc(tmp_path / "big", {}, pid_max=4194304))


def test_a_missing_proc_says_unknown(tmp_path: Path) -> None:
    assert process_state(1, tmp_path / "nothing") == "unknown"
    assert not pid_is_16_bits(tmp_path / "nothing")


def test_the_warning_names_the_reader_whose_process_has_gone() -> None:
    alive = Reader(node="/deep_reader", pid16=100, state="running")
    dead = Reader(node="/doomed_reader", pid16=200, state="gone")
    assert describe_readers([alive, dead]) == "outside reader /doomed_reader (pid 200, gone)"
    assert describe_readers([alive]) == "outside reader /deep_reader (pid 100, running)"
    both = describe_readers([alive, Reader(node="/r2", pid16=7, state="running", whole_pid=False)])
    assert both == "outside readers /deep_reader (pid 100, running), /r2 (pid = 7 mod 65536, running)"
    assert describe_readers([]) == "a reader outside the process"


def test_a_reader_whose_process_has_gone_is_given_up_at_once_not_after_the_timeout() -> None:
    clock = Clock()
    odom = FakePub("/odom", readers=1, acks_after=float("inf"), clock=clock)
    warnings: list[str] = []
    gate = AckGate(
        lambda: [odom], window=10, timeout=2.0, warn=warnings.append, now=clock, gone=lambda topic: topic == "/odom"
    )
    gate.after_step(10)
    assert gate.is_stalled("/odom")
    assert clock.t < 0.2  # the first check, a tenth of a second in: not the 2 s timeout
    assert len(warnings) == 1 and "its process has gone" in warnings[0]
    assert warnings[0].endswith("no longer waited for on /odom")
