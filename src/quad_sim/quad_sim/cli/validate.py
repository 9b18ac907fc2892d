"""``quadsim validate``: fly the validation cases in PyBullet and the RK4 reference model, compare.

Prints one row per case with the largest differences and the bounds at this dt (both scale
with dt; see quad_sim.validation) and exits 0 only if every case is within its bounds.
"""

from __future__ import annotations

import argparse
import math

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle

from ..errors import SimConfigError
from ..validation import DEFAULT_DT, CaseResult, run_case, select_cases
from .errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--case", action="append", metavar="NAME", help="a case to run (repeatable; default: all)")
    parser.add_argument("--dt", type=float, default=DEFAULT_DT, metavar="S", help="physics step, s (default 0.001)")


def format_row(r: CaseResult) -> str:
    bp, bv, ba, bw = r.bounds
    bound = f"{bp:.1e}/{bv:.1e}/{math.degrees(ba):.1e}/{math.degrees(bw):.1e}"
    return (
        f"{r.name:<12} {r.position:>10.2e} {r.velocity:>10.2e} {math.degrees(r.attitude):>10.2e} "
        f"{math.degrees(r.rate):>10.2e}  {bound:<36} {'PASS' if r.passed else 'FAIL'}"
    )


HEADER = (
    f"{'case':<12} {'|dp| m':>10} {'|dv| m/s':>10} {'|datt| deg':>10} {'|dw| deg/s':>10}  "
    f"{'bound (p/v/att/w)':<36} result"
)


def validate(args: argparse.Namespace) -> int:
    dt = float(args.dt)
    if not (math.isfinite(dt) and 0.0 < dt <= 0.01):
        raise CliError(f"--dt must be a step in (0, 0.01] s, got {args.dt!r}")
    params = load_vehicle(default_vehicle())
    try:
        cases = select_cases(params, args.case)
    except SimConfigError as exc:
        raise CliError(f"--case: {exc}") from None
    print(f"dt = {dt:g} s: PyBullet (semi-implicit Euler) vs. reference model (RK4)")
    print(HEADER)
    ok = True
    for case in cases:
        try:
            result = run_case(case, params, dt)
        except SimConfigError as exc:
            raise CliError(f"case {case.name}: {exc}") from None
        print(format_row(result), flush=True)
        ok = ok and result.passed
    return 0 if ok else 1
