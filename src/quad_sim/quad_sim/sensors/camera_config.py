"""The onboard camera's parameters: one frozen, validated record, the ``camera:`` section of a sensor file.

The section is optional (sensor_config.py): a suite without it has the camera off, which is
what every suite written before the camera existed means. Every field is SI afterwards (angles
in rad, rates in Hz) except the image size, a whole number of pixels.

The record validates itself (SimConfigError, one line naming the parameter) so that a camera
can be built without a file; the sensor loader turns those errors into ConfigError naming the
file and the key. Whether the rate fits the simulator's sensor rate is known only when the
simulator is built, so that check is a function of its own (check_camera_rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quad_sim.errors import SimConfigError

Vec3 = tuple[float, float, float]

# A typo (32000 for 320) would not fail but stall: TinyRenderer takes about 0.4 us per pixel
# here, so minutes per frame. Refused instead; 8192 is beyond any camera this bench needs.
MAX_PIXELS_PER_SIDE = 8192
# Default mount (config/sensors/camera.yaml has the same): just ahead of and below the body
# centre, looking forward and 20 deg down. In FLU a positive pitch turns the nose, and so the
# camera, down (docs/design.md sec. 3).
DEFAULT_MOUNT_POSITION: Vec3 = (0.1, 0.0, -0.02)
DEFAULT_MOUNT_RPY: Vec3 = (0.0, math.radians(20.0), 0.0)
# An 8-bit channel spans 255 levels: noise beyond that is no image any more.
MAX_COLOUR_NOISE = 255.0
DEFAULT_SENSOR_RATE = 500.0  # Hz, the simulator's default (quad_sim.world.simulator)


def _shown(value: float) -> str:
    # 12 digits: 320 rather than 320.0, and -30 deg rather than the -29.999999999999996 that
    # converting from rad leaves; still every digit a file would give.
    return f"{value:.12g}"


def _check(key: str, value: object, ok: bool, allowed: str, unit: str) -> None:
    if not ok:
        shown = _shown(value) if isinstance(value, float) else repr(value)
        raise SimConfigError(f"{key} = {shown} {unit} is out of range (allowed: {allowed})")


def _finite_vec(key: str, value: Vec3, unit: str) -> None:
    ok = len(value) == 3 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    _check(key, list(value), ok, "three finite numbers", unit)


@dataclass(frozen=True)
class CameraParams:
    """A pinhole camera with square pixels, rigidly mounted on base_link (camera.py has the model).

    horizontal_fov spans the image width; the vertical one follows from the aspect ratio.
    near and far bound what is rendered (m along the optical axis). mount_position is the
    optical centre in base_link (m, FLU); mount_rpy (rad, ZYX like every attitude here) turns
    base_link into a camera body frame whose x axis is the viewing direction, so (0, 0, 0)
    looks straight ahead.

    The defaults are config/sensors/camera.yaml's with the camera off: what a suite without a
    ``camera:`` section gets.
    """

    enabled: bool = False
    rate: float = 30.0  # Hz
    width: int = 320  # pixels
    height: int = 240  # pixels
    horizontal_fov: float = math.radians(60.0)  # rad
    near: float = 0.05  # m
    far: float = 50.0  # m
    mount_position: Vec3 = DEFAULT_MOUNT_POSITION  # m, in base_link
    mount_rpy: Vec3 = DEFAULT_MOUNT_RPY  # rad
    # Image noise (sensors/image_noise.py), white, per pixel and frame: 0 leaves the rendered pixels as they are.
    colour_noise: float = 0.0  # std dev of each colour channel, 8-bit levels
    depth_noise: float = 0.0  # m: std dev of a depth at 1 m range; it grows with the range squared

    def __post_init__(self) -> None:
        _check("rate", self.rate, math.isfinite(self.rate) and self.rate > 0.0, "> 0 Hz, finite", "Hz")
        for key in ("width", "height"):
            value = getattr(self, key)
            whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
            ok = whole and 1 <= value <= MAX_PIXELS_PER_SIDE
            _check(key, value, ok, f"an integer in [1, {MAX_PIXELS_PER_SIDE}]", "pixels")
            # A file gives 320.0 (units.read_section makes every quantity a float); keep the int.
            object.__setattr__(self, key, int(value))
        fov = self.horizontal_fov
        ok = math.isfinite(fov) and 0.0 < fov < math.pi
        _check("horizontal_fov", math.degrees(fov), ok, "(0, 180) deg", "deg")
        _check("near", self.near, math.isfinite(self.near) and self.near > 0.0, "finite, > 0 m", "m")
        ok = math.isfinite(self.far) and self.far > self.near
        _check("far", self.far, ok, f"finite, > near = {_shown(float(self.near))} m", "m")
        ok = math.isfinite(self.colour_noise) and 0.0 <= self.colour_noise <= MAX_COLOUR_NOISE
        _check("colour_noise", self.colour_noise, ok, f"finite, in [0, {MAX_COLOUR_NOISE:g}] levels", "levels")
        ok = math.isfinite(self.depth_noise) and self.depth_noise >= 0.0
        _check("depth_noise", self.depth_noise, ok, "finite, >= 0 m", "m")
        _finite_vec("mount_position", self.mount_position, "m")
        _finite_vec("mount_rpy", self.mount_rpy, "rad")
        object.__setattr__(self, "mount_position", tuple(float(v) for v in self.mount_position))
        object.__setattr__(self, "mount_rpy", tuple(float(v) for v in self.mount_rpy))

    @property
    def vertical_fov(self) -> float:
        """rad: square pixels make tan(vfov / 2) / tan(hfov / 2) = height / width."""
        return 2.0 * math.atan(math.tan(0.5 * self.horizontal_fov) * self.height / self.width)


# What a suite without a camera section gets.
CAMERA_OFF = CameraParams()


def check_camera_rate(rate: float, sensor_rate: float = DEFAULT_SENSOR_RATE) -> None:
    """Refuse a camera faster than the simulator's sensor steps (SimConfigError naming camera.rate).

    A frame is rendered on a sensor step, so a faster camera would have to skip frames it
    promises. A rate that does not divide the sensor rate is fine: each frame goes out on the
    sensor step nearest its time, so the frame period jitters by up to one sensor period.
    """
    if not (math.isfinite(sensor_rate) and sensor_rate > 0.0):
        raise SimConfigError(f"sensor_rate = {sensor_rate!r} Hz is out of range (allowed: > 0 Hz, finite)")
    ok = math.isfinite(rate) and 0.0 < rate <= sensor_rate
    _check("camera.rate", float(rate), ok, f"> 0 Hz and <= the sensor rate {sensor_rate:g} Hz", "Hz")
