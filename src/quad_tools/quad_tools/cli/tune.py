"""``quadsim tune SPEC.yaml --trials N``: search the controller gains with Optuna, each trial flown on Ray."""

from __future__ import annotations

import argparse
from datetime import datetime
from pathlib import Path

from quad_tools.campaign.spec import POSITION_NAMES
from quad_tools.campaign.tune_spec import load_tune
from quad_tools.campaign.tuner import BEST, BEST_POSITION, TRIALS, run_tune
from quad_tools.errors import CliError

from .sweep import add_ray_arguments, check_flight, fly_option_names

HELP = "search the controller gains with Optuna, each trial flown on Ray; best_gains.yaml and trials.csv"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC", help="tuning file: scenario, search, objective (docs/campaigns.md)")
    parser.add_argument("--trials", type=int, required=True, metavar="N", help="how many gain sets to fly")
    add_ray_arguments(parser, verb="tune", unit="trials")
    parser.add_argument(
        "--resume", action="store_true", help="tell Optuna the trials in DIR/trials.csv, then fly up to --trials in all"
    )
    parser.add_argument("--sampler-seed", type=int, default=0, metavar="N", help="Optuna's sampler seed (default 0)")


def main(args: argparse.Namespace) -> int:
    if args.trials < 1 or args.workers < 1:
        raise CliError(f"--trials and --workers must be >= 1, got {args.trials} and {args.workers}")
    tune = load_tune(args.spec, fly_options=fly_option_names())
    check_flight(tune.base, gains={n: [r.low, r.high] for n, r in tune.search.items()}, key="search")
    out = args.out or Path("runs") / f"tune-{datetime.now():%Y%m%d-%H%M%S}"
    best = run_tune(
        tune, out=out, trials=args.trials, workers=args.workers, address=args.address, sampler_seed=args.sampler_seed,
        resume=args.resume,
    )  # fmt: skip
    gains = ", ".join(f"{k} {v:.4g}" for k, v in best.gains.items())
    moves = any(n in POSITION_NAMES for n in best.gains)
    files = "Table II's and position.yaml's gains" if moves else "Table II's gains"
    versus = f" ({files}: {best.baseline:.4g})" if best.baseline is not None else ""
    print(f"best: trial {best.trial}, objective {best.objective:.4g}{versus}: {gains}")
    position = f" and {out / BEST_POSITION}" if moves else ""
    print(f"{out / BEST}{position}; every trial in {out / TRIALS}")
    return 0
