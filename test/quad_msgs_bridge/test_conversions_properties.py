"""Property tests of the message decoders: any message content is either accepted as finite arrays of the
contract's shape or refused with MessageError, and encode-then-decode gives the input back."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from hypothesis import event, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from quad_msgs_bridge import conversions as cv
from quad_msgs_bridge.errors import MessageError

# Deterministic (same examples on every run) and without a .hypothesis/ database in the tree.
FAST = settings(max_examples=150, deadline=None, derandomize=True, database=None)

NAMES = ("rotor_0", "rotor_1", "rotor_2", "rotor_3")

# Every double a message field can hold: NaN, +-Inf, huge, subnormal, -0.0.
ANY_FLOAT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, -math.nan, math.inf, -math.inf, 1.7976931348623157e308, -1e308, 5e-324, -0.0]),
)
FINITE = st.floats(allow_nan=False, allow_infinity=False)
# A builtin_interfaces/Time: int32 sec, uint32 nanosec (not necessarily normalised).
SEC = st.integers(-(2**31), 2**31 - 1)
NANOSEC = st.integers(0, 2**32 - 1)
# Stamps the encoders are given: sim time, up to the largest int32 second.
STAMP_NS = st.integers(0, (2**31 - 1) * cv.NS + cv.NS - 1)


def vector(n: int, elements: st.SearchStrategy[float] = ANY_FLOAT) -> st.SearchStrategy[list[float]]:
    return st.lists(elements, min_size=n, max_size=n)


def finite_array(value: np.ndarray | None, shape: tuple[int, ...]) -> None:
    assert isinstance(value, np.ndarray)
    assert value.shape == shape
    assert value.dtype == np.float64
    assert np.isfinite(value).all()


def set_stamp(msg: object, sec: int, nanosec: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec  # type: ignore[attr-defined]


def all_finite(*values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for vec in values for v in vec)


# --- read_speeds: the simulator's command parser -------------------------------------------------

ROTOR_NAMES = st.lists(st.text(min_size=1, max_size=8), min_size=1, max_size=6, unique=True)


@st.composite
def speeds_case(draw: st.DrawFn) -> tuple[tuple[str, ...], JointState]:
    names = tuple(draw(st.one_of(st.just(list(NAMES)), ROTOR_NAMES)))
    n = len(names)
    msg = JointState()
    set_stamp(msg, draw(SEC), draw(NANOSEC))
    # Often the right count and sign, so that acceptance is exercised as much as refusal.
    msg.velocity = draw(
        st.one_of(
            vector(n, st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)),
            vector(n),
            st.lists(ANY_FLOAT, max_size=8),
        )
    )
    msg.name = draw(
        st.one_of(
            st.just([]),
            st.just(list(names)),
            st.permutations(list(names)),
            st.lists(st.sampled_from([*names, "rotor_x", ""]), max_size=8),
            st.lists(st.text(max_size=8), max_size=8),
        )
    )
    # Fields the contract does not use: anything.
    msg.position = draw(st.lists(ANY_FLOAT, max_size=5))
    msg.effort = draw(st.lists(ANY_FLOAT, max_size=5))
    msg.header.frame_id = draw(st.text(max_size=10))
    return names, msg


# The refusal message rounds the speeds with numpy, which overflows near the float range.
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@FAST
@given(case=speeds_case())
def test_read_speeds_accepts_exactly_the_contract(case: tuple[tuple[str, ...], JointState]) -> None:
    names, msg = case
    velocity = list(msg.velocity)
    valid = (
        len(velocity) == len(names)
        and (len(msg.name) == 0 or list(msg.name) == list(names))
        and all_finite(velocity)
        and all(v >= 0.0 for v in velocity)
    )
    try:
        stamp, speeds = cv.read_speeds(msg, names)
    except MessageError as exc:
        event("refused")
        assert not valid, f"a valid command was refused: {exc}"
        assert str(exc) and "\n" not in str(exc)  # one clear line
        return
    event("accepted")
    assert valid, f"an invalid command was accepted: names={list(msg.name)} velocity={velocity}"
    finite_array(speeds, (len(names),))
    assert (speeds >= 0.0).all()
    assert speeds.tolist() == velocity
    assert stamp == msg.header.stamp.sec * cv.NS + msg.header.stamp.nanosec and isinstance(stamp, int)


@FAST
@given(
    stamp_ns=STAMP_NS,
    names=st.one_of(st.just(NAMES), ROTOR_NAMES.map(tuple)),
    data=st.data(),
    with_names=st.booleans(),
)
def test_speeds_round_trip(stamp_ns: int, names: tuple[str, ...], data: st.DataObject, with_names: bool) -> None:
    speeds = data.draw(vector(len(names), st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)))
    msg = cv.speeds_msg(stamp_ns=stamp_ns, names=names if with_names else [], speeds=np.array(speeds))
    stamp, back = cv.read_speeds(msg, names)
    assert stamp == stamp_ns
    finite_array(back, (len(names),))
    assert back.tolist() == speeds


# --- read_imu ------------------------------------------------------------------------------------


@st.composite
def imu_case(draw: st.DrawFn) -> Imu:
    msg = Imu()
    set_stamp(msg, draw(SEC), draw(NANOSEC))
    for field, n in (("angular_velocity", 3), ("linear_acceleration", 3), ("orientation", 4)):
        values = draw(st.one_of(vector(n, FINITE), vector(n)))
        target = getattr(msg, field)
        for axis, value in zip("xyzw", values, strict=False):
            setattr(target, axis, value)
    # REP-145: -1 in the first element means "no orientation"; anything else means there is one.
    msg.orientation_covariance[0] = draw(st.one_of(st.just(-1.0), st.just(0.0), ANY_FLOAT))
    msg.angular_velocity_covariance[0] = draw(ANY_FLOAT)
    return msg


@FAST
@given(msg=imu_case())
def test_read_imu_accepts_exactly_finite_readings(msg: Imu) -> None:
    gyro = [msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z]
    acc = [msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z]
    quat = [msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w]
    has_orientation = msg.orientation_covariance[0] != -1.0
    valid = all_finite(gyro, acc, quat if has_orientation else [])
    try:
        reading = cv.read_imu(msg)
    except MessageError as exc:
        event("refused")
        assert not valid, f"a finite Imu message was refused: {exc}"
        assert str(exc) == "Imu message holds NaN or Inf"
        return
    event("accepted")
    assert valid, f"a non-finite Imu message was accepted: {gyro} {acc} {quat}"
    finite_array(reading.angular_velocity, (3,))
    finite_array(reading.linear_acceleration, (3,))
    assert reading.angular_velocity.tolist() == gyro
    assert reading.linear_acceleration.tolist() == acc
    if has_orientation:
        finite_array(reading.orientation, (4,))
        assert reading.orientation is not None and reading.orientation.tolist() == quat
    else:
        assert reading.orientation is None
    assert reading.stamp_ns == msg.header.stamp.sec * cv.NS + msg.header.stamp.nanosec


@FAST
@given(
    stamp_ns=STAMP_NS,
    gyro=vector(3, FINITE),
    acc=vector(3, FINITE),
    orientation=st.one_of(st.none(), vector(4, FINITE)),
    frame_id=st.text(max_size=10),
)
def test_imu_round_trip(
    stamp_ns: int, gyro: list[float], acc: list[float], orientation: list[float] | None, frame_id: str
) -> None:
    msg = cv.imu_msg(
        stamp_ns=stamp_ns, angular_velocity=gyro, linear_acceleration=acc, orientation=orientation, frame_id=frame_id
    )
    reading = cv.read_imu(msg)
    assert reading.stamp_ns == stamp_ns
    assert reading.angular_velocity.tolist() == gyro
    assert reading.linear_acceleration.tolist() == acc
    if orientation is None:
        assert reading.orientation is None
    else:
        finite_array(reading.orientation, (4,))
        assert reading.orientation is not None and reading.orientation.tolist() == orientation


# --- read_odometry -------------------------------------------------------------------------------

ODOM_FIELDS = (
    ("position", 3, lambda m: m.pose.pose.position),
    ("orientation", 4, lambda m: m.pose.pose.orientation),
    ("linear_velocity", 3, lambda m: m.twist.twist.linear),
    ("angular_velocity", 3, lambda m: m.twist.twist.angular),
)


@st.composite
def odometry_case(draw: st.DrawFn) -> Odometry:
    msg = Odometry()
    set_stamp(msg, draw(SEC), draw(NANOSEC))
    for _, n, target in ODOM_FIELDS:
        values = draw(st.one_of(vector(n, FINITE), vector(n)))
        for axis, value in zip("xyzw", values, strict=False):
            setattr(target(msg), axis, value)
    msg.pose.covariance[0] = draw(ANY_FLOAT)
    msg.child_frame_id = draw(st.text(max_size=10))
    return msg


def _fields(msg: Odometry) -> dict[str, list[float]]:
    return {name: [getattr(target(msg), a) for a in "xyzw"[:n]] for name, n, target in ODOM_FIELDS}


@FAST
@given(msg=odometry_case())
def test_read_odometry_accepts_exactly_finite_readings(msg: Odometry) -> None:
    given_values = _fields(msg)
    valid = all_finite(*given_values.values())
    try:
        reading = cv.read_odometry(msg)
    except MessageError as exc:
        event("refused")
        assert not valid, f"a finite Odometry message was refused: {exc}"
        assert str(exc) == "Odometry message holds NaN or Inf"
        return
    event("accepted")
    assert valid, f"a non-finite Odometry message was accepted: {given_values}"
    for name, n, _ in ODOM_FIELDS:
        value = getattr(reading, name)
        finite_array(value, (n,))
        assert value.tolist() == given_values[name]
    assert reading.stamp_ns == msg.header.stamp.sec * cv.NS + msg.header.stamp.nanosec


@FAST
@given(
    stamp_ns=STAMP_NS,
    position=vector(3, FINITE),
    orientation=vector(4, FINITE),
    linear=vector(3, FINITE),
    angular=vector(3, FINITE),
)
def test_odometry_round_trip(
    stamp_ns: int, position: list[float], orientation: list[float], linear: list[float], angular: list[float]
) -> None:
    msg = cv.odometry_msg(
        stamp_ns=stamp_ns,
        position=np.array(position),
        orientation=orientation,
        linear_velocity=tuple(linear),
        angular_velocity=angular,
    )
    r = cv.read_odometry(msg)
    assert r.stamp_ns == stamp_ns
    assert r.position.tolist() == position
    assert r.orientation.tolist() == orientation
    assert r.linear_velocity.tolist() == linear
    assert r.angular_velocity.tolist() == angular


# --- read_setpoint -------------------------------------------------------------------------------


@st.composite
def unit_quaternion(draw: st.DrawFn) -> list[float]:
    q = np.array(draw(vector(4, st.floats(-1.0, 1.0, allow_nan=False))))
    norm = float(np.linalg.norm(q))
    if norm < 1e-3:
        q, norm = np.array([0.0, 0.0, 0.0, 1.0]), 1.0
    return (q / norm).tolist()


@st.composite
def setpoint_case(draw: st.DrawFn) -> PoseStamped:
    msg = PoseStamped()
    set_stamp(msg, draw(SEC), draw(NANOSEC))
    q = draw(
        st.one_of(
            unit_quaternion(),
            unit_quaternion().map(lambda q: [c * 1.0009 for c in q]),  # just inside the tolerance
            unit_quaternion().map(lambda q: [c * 1.0011 for c in q]),  # just outside it
            vector(4, FINITE),
            vector(4),
        )
    )
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    msg.pose.position.z = draw(st.one_of(FINITE, ANY_FLOAT))
    msg.pose.position.x = draw(ANY_FLOAT)  # unused by the contract
    return msg


# A huge but finite quaternion overflows np.linalg.norm in the decoder (it is refused all the same).
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@FAST
@given(msg=setpoint_case())
def test_read_setpoint_gives_a_finite_altitude_and_a_unit_quaternion(msg: PoseStamped) -> None:
    o = msg.pose.orientation
    q = [o.x, o.y, o.z, o.w]
    z = msg.pose.position.z
    finite = all_finite(q, [z])
    try:
        reading = cv.read_setpoint(msg)
    except MessageError as exc:
        event("refused")
        if finite:
            assert str(exc).startswith("setpoint orientation must be a unit quaternion, norm is ")
            # Refused for its norm only when it is off by more than the tolerance.
            assert not abs(math.hypot(*q) - 1.0) < 1e-3 - 1e-12
        else:
            assert str(exc) == "setpoint holds NaN or Inf"
        return
    event("accepted")
    assert finite, f"a non-finite setpoint was accepted: z={z} q={q}"
    assert abs(math.hypot(*q) - 1.0) <= 1e-3 + 1e-12, f"a non-unit orientation was accepted: {q}"
    assert isinstance(reading.altitude, float) and reading.altitude == z
    finite_array(reading.orientation, (4,))
    assert abs(float(np.linalg.norm(reading.orientation)) - 1.0) < 1e-12
    assert np.allclose(reading.orientation, q, rtol=0.0, atol=2e-3)  # only normalised, never changed
    assert reading.stamp_ns == msg.header.stamp.sec * cv.NS + msg.header.stamp.nanosec


@FAST
@given(stamp_ns=STAMP_NS, altitude=FINITE, q=unit_quaternion())
def test_setpoint_round_trip(stamp_ns: int, altitude: float, q: list[float]) -> None:
    r = cv.read_setpoint(cv.setpoint_msg(stamp_ns=stamp_ns, altitude=altitude, orientation=q))
    assert r.stamp_ns == stamp_ns
    assert r.altitude == altitude
    finite_array(r.orientation, (4,))
    assert np.allclose(r.orientation, q, rtol=0.0, atol=1e-12)


@FAST
@given(ns=STAMP_NS)
def test_stamp_round_trip(ns: int) -> None:
    stamp = cv.ns_to_stamp(ns)
    assert 0 <= stamp.nanosec < cv.NS
    assert cv.stamp_to_ns(stamp) == ns
