"""Physics sign and frame checks on the PyBullet world, repeated on the reference backend.

Each test starts the body at rest high above the ground ("free space") and applies loads
for one or a few steps; from zero body rate the gyroscopic term vanishes, so the rate after
one step is exactly alpha * dt with alpha = I^-1 (r x F + reaction torque).
"""

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.errors import SimConfigError
from quad_sim.physics.backend import PhysicsBackend
from quad_sim.physics.factory import BackendKind, make_backend
from quad_sim.physics.motors import rotor_loads
from quad_sim.physics.pybullet_backend import PyBulletBackend
from quad_sim.physics.scenery import EMPTY, Box, load_scenery
from quad_sim.state import RigidBodyState, quat_from_euler, rotation_matrix

DT = 1e-3
HIGH = (0.0, 0.0, 10.0)


@pytest.fixture(params=[BackendKind.PYBULLET, BackendKind.REFERENCE], ids=lambda k: k.value)
def backend(request: pytest.FixtureRequest, params: VehicleParams) -> Iterator[PhysicsBackend]:
    b = make_backend(request.param, params, dt=DT)
    yield b
    b.close()


def _body_alpha(backend: PhysicsBackend, speeds: np.ndarray, params: VehicleParams) -> np.ndarray:
    backend.reset([RigidBodyState.at_rest(HIGH)])
    backend.step([rotor_loads(params, speeds)])
    s = backend.states()[0]
    return s.body_angular_velocity / DT


# (rotors sped up, expected sign of body (p, q, r) angular acceleration; 0 = must stay zero)
LONE_ROTOR_CASES = {
    "rotor1_left_rolls_positive": ([1], (+1, 0, -1)),
    "rotor3_right_rolls_negative": ([3], (-1, 0, -1)),
    "rotor2_rear_pitches_positive": ([2], (0, +1, +1)),
    "rotor0_front_pitches_negative": ([0], (0, -1, +1)),
    "cw_pair_0_2_yaws_positive": ([0, 2], (0, 0, +1)),
    "ccw_pair_1_3_yaws_negative": ([1, 3], (0, 0, -1)),
}


@pytest.mark.parametrize("case", list(LONE_ROTOR_CASES))
def test_lone_rotor_signs_and_magnitudes(backend: PhysicsBackend, params: VehicleParams, case: str) -> None:
    rotors, signs = LONE_ROTOR_CASES[case]
    speeds = np.full(4, params.hover_speed)
    speeds[rotors] = 500.0
    alpha = _body_alpha(backend, speeds, params)
    # Expected, from first principles rather than the simulator's own mixer.
    d_thrust = params.thrust_coefficient * (500.0**2 - params.hover_speed**2)
    d_reaction = params.torque_coefficient * (500.0**2 - params.hover_speed**2)
    torque = np.zeros(3)
    for i in rotors:
        torque += np.cross(params.rotor_positions[i], [0.0, 0.0, d_thrust])
        torque[2] += params.reaction_signs[i] * d_reaction
    expected = torque / np.array(params.inertia)
    for axis in range(3):
        if signs[axis] == 0:
            assert abs(alpha[axis]) < 1e-6 * np.abs(expected).max()
        else:
            assert np.sign(alpha[axis]) == signs[axis], f"axis {'pqr'[axis]}: {alpha}"
            assert alpha[axis] == pytest.approx(expected[axis], rel=0.02)


def test_all_rotors_up_accelerates_up(backend: PhysicsBackend, params: VehicleParams) -> None:
    backend.reset([RigidBodyState.at_rest(HIGH)])
    backend.step([rotor_loads(params, np.full(4, 500.0))])
    s = backend.states()[0]
    a = s.linear_velocity / DT
    expected_az = 4 * params.thrust_coefficient * 500.0**2 / params.mass - params.gravity
    assert a[2] > 0
    assert a[2] == pytest.approx(expected_az, rel=1e-6)
    assert np.allclose(a[:2], 0.0, atol=1e-9)
    assert np.allclose(s.body_angular_velocity, 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("rpy", "torque_body"),
    [
        ((0.0, 0.0, np.pi / 2), (0.01, 0.0, 0.0)),  # yawed 90 deg: body x is world +y
        ((np.pi / 2, 0.0, 0.0), (0.0, 0.0, 0.01)),  # rolled 90 deg: body z is world -y
        ((0.3, -0.5, 0.8), (0.004, -0.007, 0.01)),
    ],
)
def test_torque_is_applied_in_the_body_frame(
    backend: PhysicsBackend, params: VehicleParams, rpy: tuple[float, float, float], torque_body: tuple[float, ...]
) -> None:
    """Pitfall 3 (docs/design.md): an old PyBullet swapped LINK_FRAME and WORLD_FRAME for base torques."""
    q = quat_from_euler(*rpy)
    backend.reset([RigidBodyState.at_rest(HIGH, q)])
    no_force = np.zeros((1, 3))
    backend.step([(no_force, no_force, np.array(torque_body))])
    s = backend.states()[0]
    alpha_body_expected = np.array(torque_body) / np.array(params.inertia)
    r = rotation_matrix(q)
    assert s.angular_velocity / DT == pytest.approx(r @ alpha_body_expected, rel=1e-3, abs=1e-9)
    # And clearly not the world-frame interpretation.
    assert not np.allclose(s.angular_velocity / DT, alpha_body_expected, rtol=0.1, atol=1e-3)


@pytest.mark.parametrize("kind", [BackendKind.PYBULLET, BackendKind.REFERENCE], ids=lambda k: k.value)
@pytest.mark.parametrize("dt", [1 / 240, 1e-3])
def test_free_fall(params: VehicleParams, kind: BackendKind, dt: float) -> None:
    """Pitfall 4 (docs/design.md): z_k = z0 - g dt^2 k (k + 1) / 2, below the exact z0 - g t^2 / 2 by g t dt / 2."""
    g, z0, steps = params.gravity, 10.0, round(1.0 / dt)
    b = make_backend(kind, params, dt=dt)
    b.reset([RigidBodyState.at_rest((0.0, 0.0, z0))])
    zero = np.zeros((1, 3))
    for _ in range(steps):
        b.step([(zero, zero, np.zeros(3))])
    z = b.states()[0].position[2]
    b.close()
    t = steps * dt
    exact = z0 - 0.5 * g * t**2
    discrete = z0 - 0.5 * g * dt**2 * steps * (steps + 1)
    assert z == pytest.approx(discrete, abs=1e-9)
    error = exact - z
    assert error == pytest.approx(0.5 * g * t * dt, rel=1e-6)  # falls further than exact, by that bound
    assert abs(error) <= 0.5 * g * t * dt + 1e-9


def test_no_engine_damping(params: VehicleParams) -> None:
    """Pitfall 1 (docs/design.md): PyBullet's default 0.04 damping would bleed 4%/s of velocity and spin."""
    b = PyBulletBackend(params, dt=DT)
    b.reset([RigidBodyState((0, 0, 100.0), (0, 0, 0, 1), (1.0, 0.0, 0.0), (0.0, 0.0, 5.0))])
    zero = np.zeros((1, 3))
    for _ in range(1000):
        b.step([(zero, zero, np.zeros(3))])
    s = b.states()[0]
    b.close()
    assert s.linear_velocity[0] == pytest.approx(1.0, abs=1e-9)
    assert s.angular_velocity == pytest.approx([0.0, 0.0, 5.0], abs=1e-9)


def test_gyroscopic_precession_is_modelled(backend: PhysicsBackend, params: VehicleParams) -> None:
    """Torque-free spin off a principal axis: the gyroscopic term couples p and r into q."""
    backend.reset([RigidBodyState((0, 0, 100.0), (0, 0, 0, 1), (0, 0, 0), (1.0, 0.0, 10.0))])
    zero = np.zeros((1, 3))
    backend.step([(zero, zero, np.zeros(3))])
    w = backend.states()[0].body_angular_velocity
    ixx, _, izz = params.inertia
    # Euler's equation about y: Iyy dq/dt = (Izz - Ixx) r p, with p = 1, r = 10 rad/s.
    q_dot = (izz - ixx) / params.inertia[1] * 10.0 * 1.0
    assert w[1] / DT == pytest.approx(q_dot, rel=0.02)


def test_own_client_and_inertia_from_file(params: VehicleParams) -> None:
    a = PyBulletBackend(params, dt=DT)
    b = PyBulletBackend(params, dt=DT)
    assert a.client_id != b.client_id
    info = p.getDynamicsInfo(a.body_ids[0], -1, physicsClientId=a.client_id)
    assert info[0] == pytest.approx(params.mass)
    assert info[2] == pytest.approx(params.inertia, rel=1e-9)
    a.reset([RigidBodyState.at_rest((0, 0, 5.0))])
    b.reset([RigidBodyState.at_rest((0, 0, 5.0))])
    zero = np.zeros((1, 3))
    a.step([(zero, zero, np.zeros(3))])
    assert b.states()[0].position[2] == 5.0  # stepping one world leaves the other alone
    a.close()
    b.close()


def test_make_backend_rejects_unknown_kind(params: VehicleParams) -> None:
    with pytest.raises(SimConfigError, match="unknown kind 'ode'"):
        make_backend("ode", params, dt=DT)
    with pytest.raises(SimConfigError, match="dt must be"):
        make_backend("reference", params, dt=0.0)


def test_a_vehicle_dropped_over_a_box_of_the_world_lands_on_it(params: VehicleParams) -> None:
    scenery = load_scenery("checkerboard")
    box = next(o for o in scenery.objects if isinstance(o, Box))
    x, y, _ = box.position
    start = RigidBodyState([x, y, box.size[2] + 1.0], [0.0, 0.0, 0.0, 1.0], [0.0] * 3, [0.0] * 3)
    backend = PyBulletBackend(params, dt=0.001, positions=[start.position.tolist()], scenery=scenery)
    try:
        assert len(backend.scenery_ids) == 1 + len(scenery.objects)  # the ground, then each object
        assert backend.body_ids[0] > max(backend.scenery_ids)  # the vehicles come after the world
        backend.reset([start])
        none = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3))
        for _ in range(1500):
            backend.step([none])
        # Resting on the box's top face (its collision shape), not on the ground 1 m below.
        z = backend.states()[0].position[2]
        assert z == pytest.approx(box.size[2] + 0.5 * params.body_size[2], abs=0.01)
    finally:
        backend.close()


def test_the_empty_world_adds_no_body(params: VehicleParams) -> None:
    backend = PyBulletBackend(params, dt=0.001, scenery=EMPTY)
    try:
        assert backend.scenery_ids == () and backend.body_ids == (1,)  # the plane is 0, as it always was
    finally:
        backend.close()


def test_the_reference_backend_refuses_scenery(params: VehicleParams) -> None:
    with pytest.raises(SimConfigError, match=r"world: only the pybullet backend has scenery \(got 'checkerboard'"):
        make_backend(BackendKind.REFERENCE, params, dt=0.001, scenery=load_scenery("checkerboard"))


def test_prepare_runs_on_the_client_before_any_body_but_the_ground(params: VehicleParams) -> None:
    seen: list[int] = []
    board = load_scenery(Path(__file__).parents[3] / "config" / "worlds" / "checkerboard.yaml")
    backend = PyBulletBackend(
        params, dt=0.001, scenery=board, prepare=lambda cid: seen.append(p.getNumBodies(physicsClientId=cid))
    )
    try:
        assert seen == [1]  # the plane alone: what a renderer loaded there draws is everything after it
        assert p.getNumBodies(physicsClientId=backend.client_id) == 1 + len(backend.scenery_ids) + 1
    finally:
        backend.close()


def test_a_failing_prepare_closes_the_client(params: VehicleParams) -> None:
    clients: list[int] = []

    def fail(cid: int) -> None:
        clients.append(cid)
        raise SimConfigError("no renderer")

    with pytest.raises(SimConfigError, match="no renderer"):
        PyBulletBackend(params, dt=0.001, prepare=fail)
    assert not p.getConnectionInfo(physicsClientId=clients[0])["isConnected"]


def test_prepare_is_refused_on_the_reference_backend(params: VehicleParams) -> None:
    with pytest.raises(SimConfigError, match="prepare: only the pybullet backend has a client to prepare"):
        make_backend(BackendKind.REFERENCE, params, dt=0.001, prepare=lambda cid: None)
