"""The ROS-free simulator for several vehicles sharing one PyBullet world (formations: formation.py).

One call to `step` is one sensor period for every vehicle at once, exactly as Simulator.step
is for one: each vehicle's command is held over the physics sub-steps (zero-order hold), its
own MotorModel lags it, all bodies advance in one stepSimulation per sub-step, and each
vehicle's IMU averages its readings over the period. All frames of a step carry the same
integer-ns stamp. With n = 1 the frames equal Simulator's on PyBulletBackend bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .errors import SimConfigError, SimError
from .motors import MotorModel, rotor_loads
from .multi_world import BodyLoads, MultiBodyWorld
from .sensors import Imu, NoiseModel, odometry
from .simulator import NS_PER_S, initial_speed, step_timing  # the same rules and messages as Simulator
from .state import IDENTITY_QUATERNION, RigidBodyState, SensorFrame

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


class MultiSimulator:
    """n vehicles in one MultiBodyWorld, stepped one sensor period at a time.

    initial_positions: one per vehicle, centre of mass (m, world); any z below half the body
    height means "on the ground", as in Simulator. noise_models: one per vehicle (give each its
    own generator, or their noise is correlated), or None for ideal IMUs throughout.
    """

    def __init__(
        self,
        params: VehicleParams,
        n: int,
        *,
        physics_rate: float = 1000.0,
        sensor_rate: float = 500.0,
        initial_positions: Sequence[Sequence[float]],
        initial_rotor_speed: float | None = None,
        noise_models: Sequence[NoiseModel | None] | None = None,
        gui: bool = False,
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SimConfigError(f"n: the number of vehicles must be an integer >= 1, got {n!r}")
        self._physics_period_ns, self._substeps = step_timing(physics_rate, sensor_rate)
        self._dt = self._physics_period_ns / NS_PER_S
        positions = np.array(initial_positions, dtype=float)
        if positions.shape != (n, 3) or not np.all(np.isfinite(positions)):
            raise SimConfigError(
                f"initial_positions must be {n} positions of three finite numbers (m), got {initial_positions!r}"
            )
        if np.any(positions[:, 2] < 0.0):
            raise SimConfigError(f"initial_positions z must be >= 0 m (0 = on the ground), got {positions[:, 2]}")
        positions[:, 2] = np.maximum(positions[:, 2], 0.5 * params.body_size[2])
        speed = initial_speed(params, initial_rotor_speed)
        noises: Sequence[NoiseModel | None] = [None] * n if noise_models is None else noise_models
        if len(noises) != n:
            raise SimConfigError(f"noise_models: expected one per vehicle ({n}) or None, got {len(noises)}")

        self._params = params
        self._n = n
        self._world = MultiBodyWorld(params, n, dt=self._dt, positions=positions.tolist(), gui=gui)
        self._initial_states = [
            RigidBodyState(pos, np.array(IDENTITY_QUATERNION), np.zeros(3), np.zeros(3)) for pos in positions
        ]
        self._initial_speed = speed
        self._motors = [MotorModel(params, dt=self._dt, initial_speed=speed) for _ in range(n)]
        self._imus = [Imu(params.gravity, noise) for noise in noises]
        self._rotors = len(params.rotors)
        self.reset()

    @property
    def params(self) -> VehicleParams:
        return self._params

    @property
    def n(self) -> int:
        return self._n

    @property
    def world(self) -> MultiBodyWorld:
        return self._world

    @property
    def physics_dt(self) -> float:
        return self._dt

    @property
    def substeps(self) -> int:
        return self._substeps

    @property
    def time_ns(self) -> int:
        return self._time_ns

    @property
    def frames(self) -> list[SensorFrame]:
        """One SensorFrame per vehicle, all describing the current time."""
        return list(self._frames)

    @property
    def states(self) -> list[RigidBodyState]:
        """Ground truth of every vehicle at the current time."""
        return list(self._states)

    def reset(self) -> list[SensorFrame]:
        """Every vehicle back to its initial state and rotor speed; time 0."""
        self._world.reset(self._initial_states)
        for motors in self._motors:
            motors.reset(self._initial_speed)
        self._states = self._world.states()
        self._time_ns = 0
        self._frames = [
            SensorFrame(0, imu.measure_static(s), odometry(s), m.speeds)
            for imu, s, m in zip(self._imus, self._states, self._motors, strict=True)
        ]
        return list(self._frames)

    def _commands(self, commands: Sequence[np.ndarray | Sequence[float]]) -> list[np.ndarray]:
        # All commands are checked before any motor moves: MotorModel.step would catch a bad one
        # too, but only after the vehicles before it had advanced, leaving the world half stepped.
        if len(commands) != self._n:
            raise SimError(f"commands: expected one per vehicle ({self._n}), got {len(commands)}")
        cmds = [np.asarray(c, dtype=float) for c in commands]
        for i, cmd in enumerate(cmds):
            if cmd.shape != (self._rotors,):
                raise SimError(
                    f"motor command of vehicle {i}: expected {self._rotors} rotor speeds (rad/s), got shape {cmd.shape}"
                )
            if not np.all(np.isfinite(cmd)):
                raise SimError(f"motor command of vehicle {i}: rotor speeds must be finite, got {cmd.tolist()}")
        return cmds

    def step(self, commands: Sequence[np.ndarray | Sequence[float]]) -> list[SensorFrame]:
        """Hold each vehicle's command ((rotors,) rad/s) for one sensor period; return the new frames."""
        cmds = self._commands(commands)
        world, motors, params = self._world, self._motors, self._params
        histories = [[s] for s in self._states]
        for _ in range(self._substeps):
            loads: list[BodyLoads] = [rotor_loads(params, m.step(c)) for m, c in zip(motors, cmds, strict=True)]
            world.step(loads)
            for history, s in zip(histories, world.states(), strict=True):
                history.append(s)
        states = [h[-1] for h in histories]
        for i, s in enumerate(states):
            if not (np.all(np.isfinite(s.position)) and np.all(np.isfinite(s.linear_velocity))):
                raise SimError(f"physics diverged at t = {self._time_ns} ns: vehicle {i}'s state is not finite")
        self._states = states
        self._time_ns += self._substeps * self._physics_period_ns
        self._frames = [
            SensorFrame(self._time_ns, imu.measure_steps(h, self._dt), odometry(h[-1]), m.speeds)
            for imu, h, m in zip(self._imus, histories, motors, strict=True)
        ]
        return list(self._frames)

    def close(self) -> None:
        self._world.close()
