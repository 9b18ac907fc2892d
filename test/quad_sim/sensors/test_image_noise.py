"""Image noise: its deviations as configured, +inf kept, the range law, seeded streams of their own."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.camera_sensor import CameraFrame
from quad_sim.sensors.image_noise import ImageNoise, image_noises

H, W = 240, 320
CAMERA = CameraParams(enabled=True, width=W, height=H)


def frame(grey: int = 128, depth: float = 2.0) -> CameraFrame:
    return CameraFrame(7, np.full((H, W, 3), grey, np.uint8), np.full((H, W), depth, np.float32))


def noise(seed: int = 0, **changes: float) -> ImageNoise:
    return ImageNoise(dataclasses.replace(CAMERA, **changes), np.random.default_rng(seed))


def test_without_noise_a_frame_is_returned_as_rendered_and_nothing_is_drawn() -> None:
    rng = np.random.default_rng(3)
    quiet = ImageNoise(CAMERA, rng)
    before = rng.bit_generator.state
    f = frame()
    assert not quiet.active and quiet.apply(f) is f
    assert rng.bit_generator.state == before


def test_colour_noise_has_the_configured_deviation_per_channel_and_keeps_the_stamp() -> None:
    noisy = noise(colour_noise=4.0).apply(frame(128))
    assert noisy.stamp_ns == 7 and noisy.rgb.dtype == np.uint8 and noisy.rgb.shape == (H, W, 3)
    diff = noisy.rgb.astype(np.float64) - 128.0
    assert abs(diff.mean()) < 0.05
    for channel in range(3):
        assert diff[..., channel].std() == pytest.approx(4.0, rel=0.02)  # 76 800 samples: 0.3 % sigma
    assert np.array_equal(noisy.depth, frame().depth)  # no depth noise asked: depth untouched


def test_colour_noise_saturates_at_the_ends_of_the_range() -> None:
    assert noise(colour_noise=20.0).apply(frame(255)).rgb.max() == 255
    dark = noise(colour_noise=20.0).apply(frame(0)).rgb
    assert dark.min() == 0 and (dark == 0).mean() == pytest.approx(0.5, abs=0.02)  # half the draws are < 0


@pytest.mark.parametrize("z", [0.5, 2.0, 4.0])
def test_depth_noise_grows_with_the_range_squared(z: float) -> None:
    noisy = noise(depth_noise=0.002).apply(frame(depth=z))
    assert noisy.depth.dtype == np.float32
    err = noisy.depth.astype(np.float64) - z
    assert abs(err.mean()) < 0.002 * z * z * 0.05
    assert err.std() == pytest.approx(0.002 * z * z, rel=0.02)
    assert np.array_equal(noisy.rgb, frame().rgb)


def test_a_pixel_that_sees_nothing_stays_inf_and_depths_stay_within_near_and_far() -> None:
    f = frame(depth=0.06)
    f.depth[:10] = np.inf
    f.depth[10:20] = 49.0
    noisy = noise(depth_noise=5.0).apply(f).depth  # sigma 1.8 cm at 0.06 m, 12 km at 49 m
    assert np.isinf(noisy[:10]).all() and np.isfinite(noisy[10:]).all()
    assert noisy[10:].min() >= np.float32(CAMERA.near) and noisy[10:].max() <= np.float32(CAMERA.far)
    assert (noisy[20:] == np.float32(CAMERA.near)).mean() == pytest.approx(0.29, abs=0.02)  # P(N < -0.56)
    assert (noisy[10:20] == np.float32(CAMERA.far)).mean() == pytest.approx(0.5, abs=0.03)


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise() -> None:
    suite = dataclasses.replace(CAMERA, colour_noise=3.0, depth_noise=0.01)
    a, b, c = (image_noises([suite], seed)[0] for seed in (5, 5, 6))
    assert a is not None and b is not None and c is not None
    fa, fb, fc = a.apply(frame()), b.apply(frame()), c.apply(frame())
    assert np.array_equal(fa.rgb, fb.rgb) and np.array_equal(fa.depth, fb.depth)
    assert not np.array_equal(fa.rgb, fc.rgb)
    assert not np.array_equal(fa.rgb, a.apply(frame()).rgb)  # the next frame draws new noise


def test_each_vehicle_has_a_stream_and_none_is_one_of_the_other_sensors() -> None:
    suite = dataclasses.replace(CAMERA, colour_noise=3.0)
    first, none, third = image_noises([suite, None, suite], 0)
    assert none is None and first is not None and third is not None
    assert not np.array_equal(first.apply(frame()).rgb, third.apply(frame()).rgb)
    # The factory's IMU, GPS, barometer and wind streams are the seed's first children.
    camera_draw = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(1 << 20, 0))).standard_normal(8)
    for child in np.random.SeedSequence(0).spawn(64):
        assert not np.array_equal(np.random.default_rng(child).standard_normal(8), camera_draw)
    assert not np.array_equal(np.random.default_rng(0).standard_normal(8), camera_draw)
