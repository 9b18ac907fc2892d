"""Who stopped answering: the first stage behind sim time whose inputs are current."""

from __future__ import annotations

from quad_tools.flight.diagnose import find_stall, unseen_answer

SIM = 2_000_000_000


def stamps(setpoint: int | None, imu: int | None, command: int | None) -> dict[str, int | None]:
    return {"setpoint": setpoint, "imu/data": imu, "command/motor_speed": command}


def test_nobody_behind() -> None:
    assert find_stall(stamps(SIM, SIM, SIM), SIM) is None


def test_the_pid_behind_its_current_inputs() -> None:
    stall = find_stall(stamps(SIM, SIM, SIM - 2_000_000), SIM)
    assert stall is not None and stall.stage.node == "pid_node"
    assert stall.describe() == (
        "pid_node stopped answering: it published command/motor_speed up to 1.998 s, the simulator waited at 2.000 s"
    )


def test_a_stalled_input_is_named_not_the_stage_waiting_for_it() -> None:
    stall = find_stall(stamps(SIM - 2_000_000, SIM, SIM - 2_000_000), SIM)
    assert stall is not None and stall.stage.node == "setpoint_node"
    stall = find_stall(stamps(SIM, SIM - 4_000_000, SIM - 2_000_000), SIM)
    assert stall is not None and stall.stage.node == "filter_node"


def test_a_node_that_never_published() -> None:
    stall = find_stall(stamps(SIM, SIM, None), SIM)
    assert stall is not None and stall.stage.node == "pid_node"
    assert "published command/motor_speed nothing" in stall.describe()
    assert stall.describe("my_controller").startswith("my_controller stopped answering")


def test_a_vehicle_of_a_swarm_is_named_with_its_namespace() -> None:
    stall = find_stall(stamps(SIM, SIM, SIM - 2_000_000), SIM, namespace="quad1")
    assert stall is not None and stall.namespace == "quad1"
    assert stall.describe() == (
        "quad1/pid_node stopped answering: it published quad1/command/motor_speed up to 1.998 s, "
        "the simulator waited at 2.000 s"
    )


def test_an_answer_the_listener_saw_but_the_simulator_did_not_names_the_last_stage() -> None:
    newest = stamps(SIM, SIM, SIM)
    assert find_stall(newest, SIM) is None  # as the listener saw it, nobody is behind
    stall = unseen_answer(newest, SIM)
    assert stall.stage.node == "pid_node"
    assert stall.describe() == (
        "pid_node stopped answering: it published command/motor_speed up to 2.000 s, the simulator waited at "
        "2.000 s (a listener received that answer but the simulator did not: the node stopped while sending it)"
    )


def test_a_missions_chain_names_the_reference_or_the_position_loop() -> None:
    from quad_tools.flight.diagnose import MISSION_CHAIN

    behind = SIM - 2_000_000
    # The reference stopped: the position loop, waiting for it, is not blamed, nor is the PID.
    newest = {**stamps(behind, SIM, behind), "command/trajectory": behind}
    stall = find_stall(newest, SIM, MISSION_CHAIN)
    assert stall is not None and stall.stage.node == "trajectory_node"
    assert stall.describe().startswith("trajectory_node stopped answering: it published command/trajectory up to")
    # The reference is current and the setpoint is not: the position loop stopped.
    stall = find_stall({**stamps(behind, SIM, behind), "command/trajectory": SIM}, SIM, MISSION_CHAIN)
    assert stall is not None and stall.stage.node == "position_node"
    assert find_stall({**stamps(SIM, SIM, SIM), "command/trajectory": SIM}, SIM, MISSION_CHAIN) is None
