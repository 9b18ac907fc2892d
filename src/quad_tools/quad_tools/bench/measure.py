"""Benchmarks of the simulator and the graph, measured in one run and repeated (``quadsim bench``).

Each measurement is a rate taken within one run (steps per wall second, sim seconds per wall
second); repeats give median, min and max. Nothing here asserts a speed: the targets are
compared in the report, never in a test (timings on shared machines are noisy).
"""

from __future__ import annotations

import json
import os
import platform
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.motors import rotor_loads
from quad_sim.physics.pybullet_backend import PyBulletBackend
from quad_sim.sensors.imu import IdealNoise, Imu, NoiseModel
from quad_sim.sensors.imu_noise import ImuNoise
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.world.period import PeriodReadings
from quad_sim.world.simulator import Simulator

if TYPE_CHECKING:
    from quad_sim.world.multi_simulator import MultiSimulator

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


@dataclass(frozen=True)
class Stat:
    median: float
    min: float
    max: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Stat:
        if not values:
            raise ValueError("no values to summarise")
        return cls(float(statistics.median(values)), float(min(values)), float(max(values)), len(values))

    def text(self, digits: int = 2) -> str:
        return f"{self.median:.{digits}f} ({self.min:.{digits}f} - {self.max:.{digits}f}, n={self.n})"


# -- physics alone ----------------------------------------------------------------------


def _rate(step: Callable[[], object], *, seconds: float, per_call: int) -> float:
    """Calls of ``step`` for about ``seconds`` wall seconds; physics steps per second."""
    step()  # warm up (first-call allocations)
    n, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        for _ in range(50):
            step()
        n += 50
    return n * per_call / elapsed


def _noise_model(noise: str) -> NoiseModel:
    return IdealNoise() if noise == "ideal" else ImuNoise(load_sensors(noise).imu, np.random.default_rng(0))


def _hovering(noise: str) -> tuple[Simulator, PyBulletBackend]:
    params = load_vehicle(default_vehicle())
    backend = PyBulletBackend(params, dt=1e-3)
    sim = Simulator(
        params,
        backend=backend,
        initial_position=(0.0, 0.0, 1.0),
        initial_rotor_speed=params.hover_speed,
        noise=_noise_model(noise),
    )
    return sim, backend


def simulator_steps_per_second(*, noise: str = "ideal", seconds: float = 1.0) -> float:
    """Physics steps per second of the world with the motor model and the IMU, no ROS (1 kHz / 500 Hz)."""
    sim, _ = _hovering(noise)
    hover = np.full(4, sim.params.hover_speed)
    try:
        return _rate(lambda: sim.step(hover), seconds=seconds, per_call=sim.substeps)
    finally:
        sim.close()


def period_split_us(*, noise: str = "adis16448", periods: int = 3000) -> dict[str, float]:
    """Where one Simulator.step (a sensor period: two physics steps) spends its time, us.

    step: the whole call. engine: the same Bullet calls alone (loads in, state out) with
    hover loads. sensors: the IMU average and noise and the state and frame records, made
    from the engine's readings as Simulator makes them. The rest of step is the motor
    model, the loads and the loop.
    """
    sim, backend = _hovering(noise)
    params = sim.params
    clock = time.perf_counter
    try:
        hover = [params.hover_speed] * len(params.rotors)
        sim.step(hover)
        start = clock()
        for _ in range(periods):
            sim.step(hover)
        step = (clock() - start) / periods
        forces, points, torque = (a.tolist() for a in rotor_loads(params, np.array(hover)))
        start = clock()
        for _ in range(periods):
            readings = [backend.step_lists([(forces, points, torque)])[0] for _ in range(sim.substeps)]
        engine = (clock() - start) / periods
        imu = Imu(params.gravity, _noise_model(noise))
        velocity = readings[0][2]
        start = clock()
        for k in range(periods):
            PeriodReadings(velocity, readings, sim.physics_dt, params.gravity).frame(imu, k, hover)
        sensors = (clock() - start) / periods
    finally:
        sim.close()
    return {"step": step * 1e6, "engine": engine * 1e6, "sensors": sensors * 1e6}


def _hovering_swarm(n: int) -> MultiSimulator:
    """n Hummingbirds hovering in one world, in a grid 1 m apart, ideal IMUs."""
    from quad_sim.world.formation import Formation, formation_positions
    from quad_sim.world.multi_simulator import MultiSimulator

    params = load_vehicle(default_vehicle())
    return MultiSimulator(
        params,
        n,
        initial_positions=formation_positions(n, Formation.GRID, 1.0, z=1.0),
        initial_rotor_speed=params.hover_speed,
    )


def vehicles_steps_per_second(n: int, *, seconds: float = 1.0) -> float:
    """Physics steps per second of n hovering vehicles in one world (MultiSimulator), no ROS."""
    sim = _hovering_swarm(n)
    hover = [np.full(4, sim.params.hover_speed)] * n
    try:
        return _rate(lambda: sim.step(hover), seconds=seconds, per_call=sim.substeps)
    finally:
        sim.close()


def bare_pybullet_steps_per_second(*, seconds: float = 1.0) -> float:
    """stepSimulation alone on the same body and plane: the floor the simulator cannot go below."""
    import pybullet as p

    from quad_sim.physics.pybullet_backend import PyBulletBackend

    backend = PyBulletBackend(load_vehicle(default_vehicle()), dt=1e-3)
    client = backend.client_id
    try:
        return _rate(lambda: p.stepSimulation(physicsClientId=client), seconds=seconds, per_call=1)
    finally:
        backend.close()


def rotorpy_steps_per_second(*, seconds: float = 1.0) -> float | None:
    """RotorPy's Hummingbird at the same 1 ms step, when RotorPy is installed; None otherwise."""
    try:
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    vehicle = Multirotor(quad_params)
    state = dict(vehicle.initial_state)
    command = {"cmd_motor_speeds": [quad_params["rotor_speed_max"] * 0.6] * 4}

    def step() -> None:
        nonlocal state
        state = vehicle.step(state, command, 1e-3)

    return _rate(step, seconds=seconds, per_call=1)


def physics_step_us(*, vehicles: int = 1, periods: int = 2000) -> float:
    """One control period of the physics alone (Simulator.step, or MultiSimulator.step for several),
    ideal IMU as the paper's test flies it, hovering: the unit of the graph's targets, us."""
    sim: Simulator | MultiSimulator
    if vehicles == 1:
        sim, _ = _hovering("ideal")
        command: Any = [sim.params.hover_speed] * len(sim.params.rotors)
    else:
        sim = _hovering_swarm(vehicles)
        command = [[sim.params.hover_speed] * len(sim.params.rotors)] * vehicles
    try:
        sim.step(command)
        start = time.perf_counter()
        for _ in range(periods):
            sim.step(command)
        return (time.perf_counter() - start) / periods * 1e6
    finally:
        sim.close()


# -- the graph -------------------------------------------------------------------------


@dataclass(frozen=True)
class FlyRun:
    us_per_step: float  # wall time of the run (first to last /clock) per control step
    real_time_factor: float
    startup_time: float | None
    peak_memory_mb: float | None
    split: dict[str, Any] | None  # summary.json's step_split_us
    recorded: dict[str, int] | None = None  # messages in the run's bag by type; None without a bag


def recorded_by_type(bag: Path) -> dict[str, int] | None:
    """Messages in a rosbag2 bag by message type, from its metadata.yaml; None when there is no bag."""
    import yaml

    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return None
    counts: dict[str, int] = {}
    for topic in info.get("topics_with_message_count") or []:
        kind = str(topic["topic_metadata"]["type"])
        counts[kind] = counts.get(kind, 0) + int(topic["message_count"])
    return counts


def fly_once(extra: Sequence[str], *, duration: float, env: dict[str, str] | None = None) -> FlyRun:
    """One ``quadsim fly`` of the paper's test (lockstep); its summary's pace and per-step split."""
    with tempfile.TemporaryDirectory(prefix="quadsim-bench-") as tmp:
        out = Path(tmp) / "run"
        args = [QUADSIM, "fly", "--duration", f"{duration:g}", "--out", str(out), "--quiet", "--no-plot", *extra]
        proc = subprocess.run(args, capture_output=True, text=True, env=env or dict(os.environ), timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(args)} exited with {proc.returncode}:\n{proc.stderr[-2000:]}")
        summary = json.loads((out / "summary.json").read_text())
        recorded = recorded_by_type(out / "bag")
    steps = max(int(summary["steps"]) - 1, 1)
    return FlyRun(
        us_per_step=float(summary["wall_time"]) / steps * 1e6,
        real_time_factor=float(summary["real_time_factor"]),
        startup_time=summary.get("startup_time"),
        peak_memory_mb=(summary.get("peak_memory_mb") or {}).get("total"),
        split=summary.get("step_split_us"),
        recorded=recorded,
    )


REPLICA = re.compile(r"replica: (\d+) steps, ([0-9.]+) us per step")
REPLICA_MODULE = "quad_tools.bench.replica"


def replica_us(*, isolated: bool, recorder: bool, steps: int, intra: bool = True) -> float:
    """us per step of the message pattern with empty callbacks (quad_tools.bench.replica): one process per role
    (isolated), or every role in one process, on the intra-process path or over DDS."""
    base = [sys.executable, "-m", REPLICA_MODULE]
    flags = ["--steps", str(steps)] + ([] if recorder else ["--no-record"])
    env = {**os.environ, "QUADSIM_PARENT_PID": str(os.getpid())}
    if not isolated:
        proc = subprocess.run([*base, "all", *flags, *(["--intra"] if intra else [])], capture_output=True, text=True)
        return _replica_figure(proc.returncode, proc.stdout, proc.stderr)
    others = [
        subprocess.Popen([*base, role, *flags], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
        for role in ("observer", "setpoint", "filter", "pid")
    ]
    try:
        proc = subprocess.run([*base, "sim", *flags], capture_output=True, text=True, env=env, timeout=1800)
    finally:
        for other in others:  # our own processes, by their pid
            other.send_signal(signal.SIGINT)
        for other in others:
            try:
                other.wait(timeout=10)
            except subprocess.TimeoutExpired:
                other.kill()
                other.wait()
    return _replica_figure(proc.returncode, proc.stdout, proc.stderr)


def _replica_figure(code: int, stdout: str, stderr: str) -> float:
    found = REPLICA.search(stdout)
    if code != 0 or found is None:
        raise RuntimeError(f"bench_replica exited with {code}:\n{stderr[-2000:]}")
    return float(found.group(2))


@dataclass(frozen=True)
class Target:
    """A speed target: a ratio of two figures measured in the same repeat, at most ``limit``."""

    name: str
    ratio: Stat | None  # over the repeats; None when not measured
    limit: float
    of: str  # what the ratio compares, in words
    absolute: str  # the day's absolute figures beside it
    note: str = ""  # what it means when missed

    @property
    def met(self) -> bool | None:
        return None if self.ratio is None else self.ratio.median <= self.limit


def machine() -> dict[str, str]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        mem_kb = next(
            int(line.split()[1])
            for line in Path("/proc/meminfo").read_text().splitlines()
            if line.startswith("MemTotal")
        )
        memory = f"{mem_kb / 1024**2:.1f} GiB"
    except (OSError, StopIteration, ValueError):
        memory = "unknown"
    from importlib.metadata import version

    import pybullet  # noqa: F401 - its version is what we measured

    return {
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "memory": memory,
        "os": platform.platform(),
        "python": platform.python_version(),
        "pybullet": version("pybullet"),
        "rclpy": version("ros-jazzy-rclpy"),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }


def to_json(obj: object) -> str:
    def default(o: object) -> object:
        if hasattr(o, "__dataclass_fields__"):
            return asdict(o)  # type: ignore[call-overload]
        raise TypeError(type(o).__name__)

    return json.dumps(obj, indent=2, default=default)
