"""The ROS-free simulator: n >= 1 vehicles, motors -> rotor loads -> one physics backend -> IMU and odometry.

One call to `step` is one sensor period for every vehicle at once: each vehicle's command is
held over the physics sub-steps (a zero-order hold, like a motor controller between two
commands), its own MotorModel lags it, all bodies advance together in each physics step, and
each vehicle's IMU averages its readings over the period. All frames of a step carry the same
integer-ns stamp. One vehicle is n = 1 of this same code (Simulator is that view of it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.errors import SimConfigError, SimError
from quad_sim.physics.aero import Effect
from quad_sim.physics.backend import BodyLoads, ListLoads, PhysicsBackend, RawState
from quad_sim.physics.motors import MotorModel, RotorLoads, rotor_loads
from quad_sim.sensors.imu import Imu, NoiseModel, odometry
from quad_sim.state import IDENTITY_QUATERNION, RigidBodyState, SensorFrame

from .period import NS_PER_S, PeriodReadings, initial_speed, loads_with_effects, step_timing

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

# (state at the start of the step, rotor speeds rad/s, time s) -> (forces, points, torque), body frame.
LoadsFn = Callable[[RigidBodyState, np.ndarray, float], BodyLoads]


def resting_positions(params: VehicleParams, initial_positions: Sequence[Sequence[float]], n: int) -> np.ndarray:
    """(n, 3) start positions, checked; a z below the body's half height rests it on the ground."""
    positions = np.array(initial_positions, dtype=float)
    if positions.shape != (n, 3) or not np.all(np.isfinite(positions)):
        raise SimConfigError(
            f"initial_positions must be {n} positions of three finite numbers (m), one per vehicle, "
            f"got {initial_positions!r}"
        )
    if np.any(positions[:, 2] < 0.0):
        raise SimConfigError(f"initial_positions z must be >= 0 m (0 = on the ground), got {positions[:, 2]}")
    positions[:, 2] = np.maximum(positions[:, 2], 0.5 * params.body_size[2])
    return positions


def _check_effects(n: int, effects: Sequence[Sequence[Effect]] | None) -> tuple[tuple[Effect, ...], ...]:
    if effects is None:
        return ((),) * n
    if len(effects) != n:
        raise SimConfigError(f"effects: expected one sequence of effects per vehicle ({n}) or None, got {len(effects)}")
    out = []
    owner: dict[int, int] = {}
    for i, vehicle in enumerate(effects):
        if not isinstance(vehicle, Sequence):
            raise SimConfigError(f"effects[{i}]: expected a sequence of effects for vehicle {i}, got {vehicle!r}")
        for effect in vehicle:
            # Effects keep state (rotor inertia its last speeds, wind its gusts): one owner each.
            j = owner.setdefault(id(effect), i)
            if j != i:
                raise SimConfigError(
                    f"effects: vehicles {j} and {i} share one {type(effect).__name__} object; "
                    "give each vehicle its own (e.g. aero_config.make_effects once per vehicle)"
                )
        out.append(tuple(vehicle))
    return tuple(out)


class World:
    """n vehicles on one PhysicsBackend (of n bodies), stepped one sensor period at a time.

    initial_positions: one per vehicle, centre of mass (m, world). The body is a box resting on
    its bottom face, so any z below half the body height (in particular z = 0) means "standing
    on the ground": the centre is placed at body_size.z / 2. A negative z is an error.
    initial_velocities: one per vehicle (m/s, world), or None for all at rest. noise_models:
    one per vehicle (give each its own generator, or their noise is correlated), or None for
    ideal IMUs throughout. The IMU sample of a frame is the average of the per-physics-step
    readings over the sensor period (a real IMU integrates over its output period); its noise
    is drawn once per frame. reset() does not rewind the noise generators.

    effects: one sequence of aero effects per vehicle (() for none), or None for none at all.
    They add loads in every physics step, evaluated from the state at the start of the step:
    their summed force is one more force at the centre of mass (body point 0, 0, 0) beside the
    rotor thrusts, their summed torque adds to the rotors'. With no effects the loads are the
    rotors' alone, computed exactly as without this option. An effect object keeps state (wind
    gusts, the rotor inertia's last speeds), so it belongs to one vehicle.

    A backend with step_lists (ListStepBackend) is stepped through it, which saves most of a
    physics step's Python cost; any other through the PhysicsBackend protocol, with a
    RigidBodyState per physics step. Both give the same numbers (test_fast_paths.py).
    """

    def __init__(
        self,
        params: VehicleParams,
        *,
        backend: PhysicsBackend,
        physics_rate: float = 1000.0,
        sensor_rate: float = 500.0,
        initial_positions: Sequence[Sequence[float]],
        initial_velocities: Sequence[Sequence[float]] | None = None,
        initial_rotor_speed: float | None = None,
        noise_models: Sequence[NoiseModel | None] | None = None,
        effects: Sequence[Sequence[Effect]] | None = None,
    ) -> None:
        self._physics_period_ns, self._substeps = step_timing(physics_rate, sensor_rate)
        self._dt = self._physics_period_ns / NS_PER_S
        if not math.isclose(backend.dt, self._dt, rel_tol=1e-12):
            raise SimConfigError(f"backend.dt = {backend.dt!r} s must equal 1 / physics_rate = {self._dt!r} s")
        n = backend.n
        positions = resting_positions(params, initial_positions, n)
        velocities = np.zeros((n, 3)) if initial_velocities is None else np.array(initial_velocities, dtype=float)
        if velocities.shape != (n, 3) or not np.all(np.isfinite(velocities)):
            raise SimConfigError(
                f"initial_velocities must be {n} velocities of three finite numbers (m/s) or None, "
                f"got {initial_velocities!r}"
            )
        noises: Sequence[NoiseModel | None] = [None] * n if noise_models is None else noise_models
        if len(noises) != n:
            raise SimConfigError(f"noise_models: expected one per vehicle ({n}) or None, got {len(noises)}")
        speed = initial_speed(params, initial_rotor_speed)

        self._params = params
        self._n = n
        self._backend = backend
        self._initial_states = [
            RigidBodyState(pos, np.array(IDENTITY_QUATERNION), vel, np.zeros(3))
            for pos, vel in zip(positions, velocities, strict=True)
        ]
        self._initial_speed = speed
        self._motors = [MotorModel(params, dt=self._dt, initial_speed=speed) for _ in range(n)]
        # The noise models are bound here once; step() never branches on options.
        self._imus = [Imu(params.gravity, noise) for noise in noises]
        self._gravity = self._imus[0].gravity
        self._effects = _check_effects(n, effects)
        # Likewise each vehicle's loads function: the rotors alone, or the rotors plus its effects.
        self._loads: list[LoadsFn] = [self._rotor_loads if not e else self._effect_loads(e) for e in self._effects]
        self._step_lists: Callable[[Sequence[ListLoads]], list[RawState]] | None = getattr(backend, "step_lists", None)
        self._list_loads = RotorLoads(params)
        self._points = self._list_loads.points
        # How errors name a vehicle: one vehicle is the vehicle.
        self._command_what = ["motor command"] if n == 1 else [f"motor command of vehicle {i}" for i in range(n)]
        self._whose = ["state"] if n == 1 else [f"vehicle {i}'s state" for i in range(n)]
        self.reset()

    @property
    def params(self) -> VehicleParams:
        return self._params

    @property
    def n(self) -> int:
        return self._n

    @property
    def backend(self) -> PhysicsBackend:
        return self._backend

    @property
    def physics_dt(self) -> float:
        """Physics step, s."""
        return self._dt

    @property
    def substeps(self) -> int:
        """Physics steps per sensor period (per call to step)."""
        return self._substeps

    @property
    def time_ns(self) -> int:
        """Current sim time, ns (0 after construction or reset)."""
        return self._time_ns

    @property
    def frames(self) -> list[SensorFrame]:
        """One SensorFrame per vehicle, all describing the current time."""
        return list(self._frames)

    @property
    def states(self) -> list[RigidBodyState]:
        """Ground truth of every vehicle at the current time."""
        return list(self._states)

    @property
    def effects(self) -> tuple[tuple[Effect, ...], ...]:
        """Each vehicle's aero effects, in vehicle order."""
        return self._effects

    def contacts(self) -> list[tuple[int, int]]:
        """Pairs (i, j), i < j, of vehicles whose bodies touch now (the backend's contacts)."""
        return self._backend.contacts()

    def scenery_contacts(self) -> list[tuple[int, int]]:
        """Pairs (vehicle i, world-file object k) that touch now (the backend's scenery contacts)."""
        return self._backend.scenery_contacts()

    def reset(self) -> list[SensorFrame]:
        """Every vehicle back to its initial state and rotor speed; time 0."""
        self._backend.reset(self._initial_states)
        for motors in self._motors:
            motors.reset(self._initial_speed)
        self._states = self._backend.states()
        self._velocities: list[Sequence[float]] = [s.linear_velocity.tolist() for s in self._states]
        self._time_ns = 0
        self._frames = [
            SensorFrame(0, imu.measure_static(s), odometry(s), m.speeds)
            for imu, s, m in zip(self._imus, self._states, self._motors, strict=True)
        ]
        return list(self._frames)

    def _rotor_loads(self, state: RigidBodyState, speeds: np.ndarray, time_s: float) -> BodyLoads:
        return rotor_loads(self._params, speeds)

    def _effect_loads(self, effects: tuple[Effect, ...]) -> LoadsFn:
        params = self._params

        def loads(state: RigidBodyState, speeds: np.ndarray, time_s: float) -> BodyLoads:
            return loads_with_effects(params, effects, state, speeds, time_s)

        return loads

    def _commands(self, commands: Sequence[np.ndarray | Sequence[float]]) -> list[list[float]]:
        # All commands are checked before any motor moves: checking vehicle by vehicle would leave
        # the vehicles before a bad one advanced, the world half stepped. Clamped, as floats.
        if len(commands) != self._n:
            raise SimError(f"commands: expected one per vehicle ({self._n}), got {len(commands)}")
        return [
            m.check_command(c, what=what) for m, c, what in zip(self._motors, commands, self._command_what, strict=True)
        ]

    def step(self, commands: Sequence[np.ndarray | Sequence[float]]) -> list[SensorFrame]:
        """Hold each vehicle's command ((rotors,) rad/s) for one sensor period; return the new frames.

        SimError for a bad command (before any physics) or a state that is no longer finite.
        """
        cmds = self._commands(commands)
        if self._step_lists is None:
            return self._step_states(cmds)
        step_lists, loads, points = self._step_lists, self._list_loads, self._points
        advances = [m.advance_loads for m in self._motors]
        histories: list[list[RawState]] = [[] for _ in range(self._n)]
        speeds: list[list[float]] = []
        effects = self._effects
        for j in range(self._substeps):
            speeds = []
            step_loads: list[ListLoads] = []
            for i, (advance, c) in enumerate(zip(advances, cmds, strict=True)):
                w, forces, torque = advance(c, loads)
                speeds.append(w)
                if not effects[i]:
                    step_loads.append((forces, points, torque))
                    continue
                # The effects need the state at the start of the step: through the public
                # constructor (as PyBulletBackend.states builds it), and the loads as arrays.
                state = self._states[i] if j == 0 else RigidBodyState(*map(np.array, histories[i][-1]))
                time_s = (self._time_ns + j * self._physics_period_ns) / NS_PER_S
                f, pts, t = self._loads[i](state, np.array(w), time_s)
                step_loads.append((f.tolist(), pts.tolist(), t.tolist()))
            for history, raw in zip(histories, step_lists(step_loads), strict=True):
                history.append(raw)
        # Every vehicle is checked before any draws IMU noise.
        g, dt = self._gravity, self._dt
        periods = [PeriodReadings(v, h, dt, g) for v, h in zip(self._velocities, histories, strict=True)]
        for period, whose in zip(periods, self._whose, strict=True):
            if not period.finite:
                raise SimError(f"physics diverged at t = {self._time_ns} ns: {whose} is not finite")
        self._time_ns += self._substeps * self._physics_period_ns
        done = [period.frame(imu, self._time_ns, w) for period, imu, w in zip(periods, self._imus, speeds, strict=True)]
        self._states = [state for state, _ in done]
        self._frames = [frame for _, frame in done]
        self._velocities = [h[-1][2] for h in histories]
        return list(self._frames)

    def _step_states(self, cmds: list[list[float]]) -> list[SensorFrame]:
        """step() through the PhysicsBackend protocol alone, with a RigidBodyState per physics step."""
        backend, motors = self._backend, self._motors
        histories = [[state] for state in self._states]
        for j in range(self._substeps):
            time_s = (self._time_ns + j * self._physics_period_ns) / NS_PER_S
            step_loads = []
            for loads, m, c, history in zip(self._loads, motors, cmds, histories, strict=True):
                step_loads.append(loads(history[-1], np.array(m.advance(c)), time_s))
            backend.step(step_loads)
            for history, state in zip(histories, backend.states(), strict=True):
                history.append(state)
        for history, whose in zip(histories, self._whose, strict=True):
            state = history[-1]
            if not (np.all(np.isfinite(state.position)) and np.all(np.isfinite(state.linear_velocity))):
                raise SimError(f"physics diverged at t = {self._time_ns} ns: {whose} is not finite")
        self._time_ns += self._substeps * self._physics_period_ns
        self._states = [history[-1] for history in histories]
        self._frames = [
            SensorFrame(self._time_ns, imu.measure_steps(history, self._dt), odometry(history[-1]), m.speeds)
            for imu, history, m in zip(self._imus, histories, motors, strict=True)
        ]
        self._velocities = [state.linear_velocity.tolist() for state in self._states]
        return list(self._frames)

    def close(self) -> None:
        self._backend.close()
