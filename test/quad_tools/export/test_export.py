"""quadsim export and eval on synthetic bags: the files' contents, read back with independent readers
(csv/pandas for the tables, Pillow for the images), and one clear line for every bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from bagsupport import read_mcap
from PIL import Image
from synthetic_camera_bag import CameraSpec, camera_messages, colour_of, depth_of, write_bag
from synthetic_pose_bag import STEP_NS, PoseBagSpec, estimate_of, pose_messages, truth_at

from quad_tools.cli.main import main
from quad_tools.export.euroc import DEPTH_SCALE, depth_png
from quad_tools.trajectory.tum import read_tum

POSES = PoseBagSpec(duration=1.0)
CAMERA = CameraSpec(duration=1.0, rate=25.0)  # 40 ms: every frame on a 2 ms sensor step


def _run(path: Path, messages: list, suite: str = "camera") -> Path:  # type: ignore[type-arg]
    write_bag(path / "bag", sorted(messages, key=lambda m: m[2]))
    (path / "params.yaml").write_text(f"/sim_node:\n  ros__parameters:\n    sensors: {suite}\n    sensor_rate: 500.0\n")
    (path / "summary.json").write_text("{}\n")
    return path


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _run(tmp_path_factory.mktemp("export") / "run", pose_messages(POSES) + camera_messages(CAMERA))


@pytest.fixture(scope="module")
def plain_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _run(tmp_path_factory.mktemp("export") / "plain", pose_messages(POSES, camera_frames=False), "ideal")


def _fail(capsys: pytest.CaptureFixture[str], argv: list[str], match: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err  # one line
    assert match in err, err


# --- TUM --------------------------------------------------------------------------------------


def test_tum_body_camera_and_estimate(camera_run: Path) -> None:
    assert main(["export", str(camera_run), "--format", "tum", "--estimate", "/est"]) == 0
    out = camera_run / "export" / "tum"
    body = read_tum(out / "groundtruth.tum")
    assert len(body) == round(POSES.duration * 1e9 / STEP_NS) + 1
    p, q, _ = truth_at(0.5)
    k = int(np.flatnonzero(body.stamps_ns == 500_000_000)[0])
    assert body.positions[k] == pytest.approx(p)
    assert body.quaternions[k] == pytest.approx(q)
    camera = read_tum(out / "groundtruth_camera.tum")
    assert camera.stamps_ns.tolist() == CAMERA.stamps.tolist()
    # The optical frame is 0.1 m ahead of and 0.02 m below the body; its z axis looks forward and 20 deg down.
    j = int(np.flatnonzero(camera.stamps_ns == 0)[0])
    p0, _, _ = truth_at(0.0)
    r_body = body.rotations()[0]
    assert camera.positions[j] == pytest.approx(p0 + r_body @ [0.1, 0.0, -0.02])
    z_axis = camera.rotations()[j][:, 2]
    assert r_body.T @ z_axis == pytest.approx([np.cos(np.radians(20)), 0.0, -np.sin(np.radians(20))])
    est = read_tum(out / "est.tum")
    stamps, positions, _ = estimate_of(POSES)
    assert est.stamps_ns.tolist() == stamps.tolist()
    assert est.positions == pytest.approx(positions)


@pytest.mark.parametrize("topic", ["/est", "/est_cov", "/est_odom"])
def test_every_estimate_type_reads_the_same(camera_run: Path, topic: str) -> None:
    assert (
        main(["export", str(camera_run), "--format", "tum", "--estimate", topic, "-o", str(camera_run / topic[1:])])
        == 0
    )
    est = read_tum(camera_run / topic[1:] / f"{topic[1:]}.tum")
    assert est.positions == pytest.approx(estimate_of(POSES)[1])


def test_tum_without_a_camera_writes_the_body_only(plain_run: Path) -> None:
    assert main(["export", str(plain_run), "--format", "tum"]) == 0
    assert sorted(p.name for p in (plain_run / "export" / "tum").iterdir()) == ["groundtruth.tum"]


# --- EuRoC ------------------------------------------------------------------------------------


def test_euroc_layout_read_back_independently(camera_run: Path) -> None:
    assert main(["export", str(camera_run), "--format", "euroc"]) == 0
    mav = camera_run / "export" / "euroc" / "mav0"
    # The bag as the independent mcap reader sees it: the stamps and counts the export must match.
    back = read_mcap(next((camera_run / "bag").glob("*.mcap")), decode=("/camera/image_raw", "/imu/data_raw"))
    frame_stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in back.decoded["/camera/image_raw"]]
    assert frame_stamps == CAMERA.stamps.tolist()
    cam = pd.read_csv(mav / "cam0" / "data.csv")
    assert list(cam.columns) == ["#timestamp [ns]", "filename"]
    assert cam["#timestamp [ns]"].tolist() == frame_stamps
    assert len(list((mav / "cam0" / "data").iterdir())) == back.counts["/camera/image_raw"]
    for k, (stamp, name) in enumerate(zip(cam["#timestamp [ns]"], cam["filename"], strict=True)):
        assert name == f"{stamp}.png"
        with Image.open(mav / "cam0" / "data" / name) as img:
            assert img.mode == "RGB"
            assert np.array_equal(np.asarray(img), colour_of(k, CAMERA.width, CAMERA.height))
    depth = pd.read_csv(mav / "depth0" / "data.csv")
    assert depth["#timestamp [ns]"].tolist() == CAMERA.stamps.tolist()
    with Image.open(mav / "depth0" / "data" / depth["filename"][3]) as img:
        mm = np.asarray(img).astype(np.int64)
    expected = depth_of(3, CAMERA.width, CAMERA.height)
    assert mm[0].tolist() == [0] * CAMERA.width  # +inf: no return
    assert mm[1:] == pytest.approx(np.rint(expected[1:] * DEPTH_SCALE), abs=0)
    imu = pd.read_csv(mav / "imu0" / "data.csv")
    assert imu.shape == (back.counts["/imu/data_raw"], 7)
    assert imu["#timestamp [ns]"].tolist() == [
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in back.decoded["/imu/data_raw"]
    ]
    assert set(CAMERA.stamps.tolist()) <= set(imu["#timestamp [ns]"].tolist())  # an IMU sample at every frame
    assert imu.iloc[0, 3] == pytest.approx(0.5) and imu.iloc[0, 6] == pytest.approx(9.81)
    state = pd.read_csv(mav / "state_groundtruth_estimate0" / "data.csv")
    assert state.shape[1] == 17 and state.columns[4] == "q_RS_w []"
    row = state[state["#timestamp"] == 500_000_000].iloc[0]
    p, q, v = truth_at(0.5)
    assert row.iloc[1:4].to_numpy(float) == pytest.approx(p)
    assert row.iloc[4:8].to_numpy(float) == pytest.approx([q[3], q[0], q[1], q[2]])  # w first
    from quad_tools.trajectory.poses import quaternions_to_matrices

    assert row.iloc[8:11].to_numpy(float) == pytest.approx(quaternions_to_matrices(q[None])[0] @ v)


def test_euroc_sensor_files(camera_run: Path) -> None:
    import yaml

    main(["export", str(camera_run), "--format", "euroc"])
    mav = camera_run / "export" / "euroc" / "mav0"
    cam = yaml.safe_load((mav / "cam0" / "sensor.yaml").read_text())
    assert cam["resolution"] == [CAMERA.width, CAMERA.height]
    assert cam["intrinsics"] == [CAMERA.width / 2, CAMERA.width / 2, CAMERA.width / 2, CAMERA.height / 2]
    t_bs = np.array(cam["T_BS"]["data"]).reshape(4, 4)
    assert t_bs[:3, 3] == pytest.approx([0.1, 0.0, -0.02])
    assert t_bs[:3, 2] == pytest.approx([np.cos(np.radians(20)), 0.0, -np.sin(np.radians(20))])  # optical z
    imu = yaml.safe_load((mav / "imu0" / "sensor.yaml").read_text())
    assert imu["rate_hz"] == 500
    assert imu["gyroscope_noise_density"] == 0.0  # the camera suite's IMU is ideal


def test_noisy_suite_gives_its_densities_and_says_the_biases_are_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _run(tmp_path / "noisy", pose_messages(POSES) + camera_messages(CAMERA), "adis16448")
    assert main(["export", str(run), "--format", "euroc"]) == 0
    assert "IMU biases, which the bag does not record" in capsys.readouterr().out
    import yaml

    imu = yaml.safe_load((run / "export" / "euroc" / "mav0" / "imu0" / "sensor.yaml").read_text())
    assert imu["gyroscope_noise_density"] == pytest.approx(3.3937e-4)
    assert imu["accelerometer_random_walk"] == pytest.approx(6.0e-3)


def test_depth_png_rounds_to_millimetres() -> None:
    assert depth_png(np.array([[0.0004, 1.2344, np.inf, 70.0]], dtype=np.float32)).tolist() == [[0, 1234, 0, 65535]]


# --- bad input --------------------------------------------------------------------------------


def test_euroc_without_a_camera(plain_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fail(
        capsys, ["export", str(plain_run), "--format", "euroc"], "has no /camera/image_raw topic: --format euroc needs"
    )


def test_euroc_frames_off_the_imu_steps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = _run(tmp_path / "off", pose_messages(POSES) + camera_messages(CameraSpec(duration=1.0, rate=30.0)))
    _fail(capsys, ["export", str(run), "--format", "euroc"], "camera frames have no IMU sample at their stamp")


def test_euroc_without_params_names_the_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_bag(tmp_path / "bare", sorted(pose_messages(POSES) + camera_messages(CAMERA), key=lambda m: m[2]))
    _fail(capsys, ["export", str(tmp_path / "bare"), "--format", "euroc"], "name it with --sensors NAME|PATH")
    assert (
        main(["export", str(tmp_path / "bare"), "--format", "euroc", "--sensors", "camera", "-o", str(tmp_path / "o")])
        == 0
    )


def test_estimate_topic_missing(camera_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fail(
        capsys, ["eval", str(camera_run), "--estimate", "/nope"], "no /nope topic; topics it has of an estimate's types"
    )


def test_estimate_topic_of_another_type(camera_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fail(capsys, ["eval", str(camera_run), "--estimate", "/imu/data_raw"], "has type sensor_msgs/msg/Imu; an estimate")


def test_estimate_that_never_overlaps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = PoseBagSpec(duration=3.0, estimate_start=2.0)
    messages = [m for m in pose_messages(spec) if m[0] != "/odom" or m[2] < 1_000_000_000]
    run = _run(tmp_path / "apart", messages)
    _fail(
        capsys,
        ["eval", str(run), "--estimate", "/est"],
        "/est: the estimate (30 poses, 2.000-2.986 s) never overlaps the ground truth (500 poses",
    )


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--rpe-delta", "0"], "--rpe-delta must be > 0 m"),
        (["--max-diff", "-1"], "--max-diff must be >= 0 s"),
    ],
)
def test_bad_eval_numbers(camera_run: Path, capsys: pytest.CaptureFixture[str], argv: list[str], match: str) -> None:
    _fail(capsys, ["eval", str(camera_run), "--estimate", "/est", *argv], match)


def test_option_of_the_other_format(camera_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fail(
        capsys, ["export", str(camera_run), "--format", "euroc", "--estimate", "/est"], "--estimate is for --format tum"
    )


def test_eval_camera_frame_without_a_camera(plain_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fail(
        capsys,
        ["eval", str(plain_run), "--estimate", "/est", "--frame", "camera"],
        "--frame camera needs a run with a camera",
    )


def test_eval_writes_files_and_summary(camera_run: Path) -> None:
    assert main(["eval", str(camera_run), "--estimate", "/est_cov", "--rpe-delta", "0.5"]) == 0
    out = camera_run / "eval"
    assert {"est_cov.tum", "est_cov_aligned.tum", "est_cov_groundtruth.tum", "est_cov.png"} <= {
        p.name for p in out.iterdir()
    }
    entry = json.loads((camera_run / "summary.json").read_text())["localisation"]["/est_cov"]
    assert entry["associated_poses"] == entry["estimate_poses"] == len(estimate_of(POSES)[0]) == 30
    # The estimate's noise is 2 cm per axis (PoseBagSpec): the APE's rmse is about sqrt(3) x 1 cm.
    assert 0.01 < entry["ape_translation_rmse_m"] < 0.03


def test_no_fix_answers_are_not_scored(tmp_path: Path) -> None:
    messages = pose_messages(POSES)
    est_cov = [m for m in messages if m[0] == "/est_cov"]
    for _, _, _, msg in est_cov[::3]:
        msg.pose.covariance[0] = -1.0  # an estimator's "no fix" for this frame
    run = _run(tmp_path / "nofix", messages)
    assert main(["eval", str(run), "--estimate", "/est_cov"]) == 0
    entry = json.loads((run / "summary.json").read_text())["localisation"]["/est_cov"]
    assert entry["estimate_poses"] == len(est_cov) - len(est_cov[::3])
    assert entry["ape_translation_max_m"] < 0.1  # the identity poses of "no fix" would be metres off


def test_only_no_fix_answers(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    messages = pose_messages(POSES)
    for topic, _, _, msg in messages:
        if topic == "/est_cov":
            msg.pose.covariance[0] = -1.0
    run = _run(tmp_path / "allnofix", messages)
    _fail(capsys, ["eval", str(run), "--estimate", "/est_cov"], 'holds only "no fix" answers')
