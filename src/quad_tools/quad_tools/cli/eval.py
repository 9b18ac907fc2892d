"""``quadsim eval RUN --estimate TOPIC``: an estimate in a run's bag scored against the ground truth.

APE and RPE as evo defines them (quad_tools/trajectory, docs/localisation.md); the figures go
to the terminal, into summary.json beside the bag (``localisation``, one entry per topic)
and into RUN/eval/: the estimate and its associated ground truth
as TUM files (as recorded, aligned as scored) and a figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.bagfile import bag_dir
from quad_tools.errors import CliError
from quad_tools.export.tum import topic_file
from quad_tools.figures.localisation import write_estimate_figure
from quad_tools.trajectory.align import Alignment
from quad_tools.trajectory.associate import DEFAULT_MAX_DIFF_NS
from quad_tools.trajectory.evaluate import DEFAULT_RPE_DELTA_M, Evaluation
from quad_tools.trajectory.scoring import Frame, record_in_summary, score
from quad_tools.trajectory.tum import write_tum

HELP = "score an estimate topic of a run against the ground truth: APE and RPE (evo's definitions), a figure"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="RUN", help="a run directory (quadsim fly --out) or its bag directory")
    parser.add_argument(
        "--estimate",
        required=True,
        metavar="TOPIC",
        help="the estimate: PoseStamped, PoseWithCovarianceStamped or Odometry, in the bag",
    )
    parser.add_argument(
        "--align",
        default=Alignment.NONE.value,
        choices=[a.value for a in Alignment],
        help="none (default: the estimate is in odom already), se3, sim3 (with scale) or posyaw "
        "(translation and yaw, for visual-inertial estimators)",
    )
    parser.add_argument(
        "--frame",
        default=Frame.BODY.value,
        choices=[f.value for f in Frame],
        help="what the estimate is the pose of: body (base_link, default) or camera (camera_optical)",
    )
    parser.add_argument(
        "--rpe-delta",
        type=float,
        default=DEFAULT_RPE_DELTA_M,
        metavar="M",
        help=f"RPE over this much travelled path, m (default {DEFAULT_RPE_DELTA_M:g})",
    )
    parser.add_argument(
        "--max-diff",
        type=float,
        default=DEFAULT_MAX_DIFF_NS * 1e-9,
        metavar="S",
        help=f"association: the largest stamp difference of a pair, s (default {DEFAULT_MAX_DIFF_NS * 1e-9:g}, evo's)",
    )
    parser.add_argument("-o", "--out", metavar="DIR", help="where the TUM files and the figure go (default: RUN/eval)")
    parser.add_argument("--namespace", default="", metavar="NS", help="vehicle namespace, e.g. quad0")


def check_args(args: argparse.Namespace) -> None:
    """Refuse bad numbers before the bag is read."""
    if not args.rpe_delta > 0.0:
        raise CliError(f"--rpe-delta must be > 0 m, got {args.rpe_delta:g}")
    if not args.max_diff >= 0.0:
        raise CliError(f"--max-diff must be >= 0 s, got {args.max_diff:g}")


def main(args: argparse.Namespace) -> int:
    check_args(args)
    bag = bag_dir(Path(args.run))
    run = bag.resolve().parent
    topic = topic_name(args.namespace, args.estimate)
    estimate, result = score(
        bag,
        topic,
        alignment=Alignment(args.align),
        frame=Frame(args.frame),
        namespace=args.namespace,
        rpe_delta_m=args.rpe_delta,
        max_diff_ns=round(args.max_diff * 1e9),
    )
    out = Path(args.out) if args.out else run / "eval"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"cannot create {out}: {exc.strerror}") from None
    stem = topic_file(topic).removesuffix(".tum")
    written = [
        write_tum(out / f"{stem}.tum", estimate),
        write_tum(out / f"{stem}_aligned.tum", result.estimate),
        write_tum(out / f"{stem}_groundtruth.tum", result.reference),
        write_estimate_figure(result, topic, out / f"{stem}.png"),
    ]
    for line in report_lines(topic, result):
        print(line)
    summary = run / "summary.json"
    if summary.is_file():
        record_in_summary(summary, topic, result)
        written.append(summary)
    for path in written:
        print(path)
    return 0


def report_lines(topic: str, result: Evaluation) -> list[str]:
    lines = [
        f"{topic}: {len(result.estimate)} of {result.estimate_poses} poses associated, "
        f"{result.alignment.value} alignment"
        + (f" (scale {result.transform.scale:.4f})" if result.alignment is Alignment.SIM3 else ""),
        f"APE translation rmse {result.ape.translation.rmse:.4f} m, max {result.ape.translation.max:.4f} m; "
        f"rotation rmse {result.ape.rotation.rmse:.3f} deg",
    ]
    if result.rpe is None:
        lines.append(f"RPE: not scored: {result.rpe_note}")
    else:
        lines.append(
            f"RPE over {result.rpe_delta_m:g} m ({result.rpe.translation.count} pairs): translation rmse "
            f"{result.rpe.translation.rmse:.4f} m, rotation rmse {result.rpe.rotation.rmse:.3f} deg"
        )
    return lines
