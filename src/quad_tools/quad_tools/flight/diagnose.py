"""Which node stopped answering, from the newest stamp each one published.

Pure, so it is tested without a graph. In lockstep every node of the chain
answers each sim step; when the run stalls, the culprit is the node that is
behind the simulator while everything it reads is current: a stalled setpoint
source also holds the PID back, and naming the PID would send the user to the
wrong log.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from quad_msgs_bridge import contract


@dataclass(frozen=True)
class Stage:
    topic: str  # what this stage publishes once per step
    node: str  # who publishes it in a quadsim fly graph
    inputs: tuple[str, ...] = ()  # topics (of other stages) it waits for


CHAIN: tuple[Stage, ...] = (
    Stage(contract.SETPOINT.name, "setpoint_node"),
    Stage(contract.IMU.name, "filter_node"),
    Stage(contract.MOTOR_COMMAND.name, "pid_node", (contract.SETPOINT.name, contract.IMU.name)),
)
# A mission's chain: the reference, then the position loop that turns it into the setpoint.
MISSION_CHAIN: tuple[Stage, ...] = (
    Stage(contract.TRAJECTORY.name, "trajectory_node"),
    Stage(contract.SETPOINT.name, "position_node", (contract.TRAJECTORY.name,)),
    *CHAIN[1:],
)


@dataclass(frozen=True)
class Stall:
    stage: Stage
    last_ns: int | None  # newest stamp it published; None: nothing at all
    sim_ns: int
    namespace: str = ""  # the vehicle's, with several vehicles in the world
    note: str = ""  # what else the user should know

    def describe(self, node: str | None = None) -> str:
        prefix = f"{self.namespace}/" if self.namespace else ""
        who = node or prefix + self.stage.node
        last = "nothing" if self.last_ns is None else f"up to {self.last_ns / 1e9:.3f} s"
        note = f" ({self.note})" if self.note else ""
        return (
            f"{who} stopped answering: it published {prefix}{self.stage.topic} {last}, "
            f"the simulator waited at {self.sim_ns / 1e9:.3f} s{note}"
        )


def find_stall(
    newest: Mapping[str, int | None], sim_ns: int, chain: Sequence[Stage] = CHAIN, *, namespace: str = ""
) -> Stall | None:
    """The first stage behind sim time whose inputs are all current; None if none is behind.

    ``newest`` maps each stage's topic to the newest stamp seen on it (None: none yet), for
    the vehicle under ``namespace`` (the Stall names its nodes and topics under it).
    """

    def is_behind(topic: str) -> bool:
        stamp = newest.get(topic)
        return stamp is None or stamp < sim_ns

    behind = {s.topic for s in chain if is_behind(s.topic)}
    for stage in chain:
        if stage.topic in behind and not (set(stage.inputs) & behind):
            return Stall(stage, newest.get(stage.topic), sim_ns, namespace)
    return None


def unseen_answer(
    newest: Mapping[str, int | None], sim_ns: int, chain: Sequence[Stage] = CHAIN, *, namespace: str = ""
) -> Stall:
    """The stall when the simulator timed out although every stage is current as a listener saw it.

    A reliable publish writes to its readers one after the other, so a node stopped in the
    middle of one (measured: a SIGSTOP) has delivered its answer to some readers and not
    to the simulator. The last stage, whose answer the simulator waits for, is the one.
    """
    last = chain[-1]
    note = "a listener received that answer but the simulator did not: the node stopped while sending it"
    return Stall(last, newest.get(last.topic), sim_ns, namespace, note)
