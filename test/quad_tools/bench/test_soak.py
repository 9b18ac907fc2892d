"""The soak's arithmetic and its section of benchmarks.md, from made-up samples (no flights)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from quad_tools.bench.report import soak_section
from quad_tools.bench.soak import Sample, Soak, sample


def made_up() -> Soak:
    # 40 MB of warm-up over the first flights, then flat; one thread more at flight 7, gone at 8.
    rss = [150.0, 190.0, 200.0, 200.5, 201.0, 201.0, 201.2, 201.5, 201.5, 202.0]
    threads = [28] * 6 + [29] + [28] * 3
    samples = [Sample(t, 34, r) for t, r in zip(threads, rss, strict=True)]
    return Soak(samples=samples, statuses=["ok"] * 9 + ["incomplete"], wall_s=23.0, date="2026-12-18 13:25 UTC")


def test_growth_is_per_flight_from_the_flight_given_and_worst_is_the_highest_above_it() -> None:
    soak = made_up()
    assert soak.at(1).rss_mb == 150.0 and soak.at(10).rss_mb == 202.0
    growth = soak.growth(5)
    assert growth["threads"] == 0.0 and growth["fds"] == 0.0
    assert growth["rss_mb"] == pytest.approx((202.0 - 201.0) / 5)
    assert soak.worst(5) == {"threads": 1, "fds": 0, "rss_mb": pytest.approx(1.0)}
    report = soak.report(5)
    assert report["flights"] == 10 and report["ok"] == 9 and report["since"] == 5
    assert report["first"] == {"threads": 28, "fds": 34, "rss_mb": 150.0}


def test_the_section_gives_the_absolute_figures_and_the_growth_per_flight() -> None:
    lines = soak_section(made_up().report(5))
    text = "\n".join(lines)
    assert "Measured 2026-12-18 13:25 UTC: 10 flights of 0.1 s" in text and "9 ok" in text
    assert "| after flight 1 | 28 | 34 | 150.0 |" in lines
    assert "| after flight 5 | 28 | 34 | 201.0 |" in lines
    assert "| after flight 10 | 28 | 34 | 202.0 |" in lines
    assert "| growth per flight, flights 5 to 10 | +0.00 | +0.00 | +0.200 |" in lines
    assert "| most above flight 5 | +1 | +0 | +1.0 |" in lines
    assert soak_section(None)[-1] == "Not run (--skip-graph)."


def test_a_sample_of_this_process_counts_a_descriptor_it_opens(tmp_path: Path) -> None:
    before = sample()
    fd = os.open(tmp_path / "f", os.O_CREAT | os.O_WRONLY)
    try:
        assert sample().fds == before.fds + 1
    finally:
        os.close(fd)
    assert sample().fds == before.fds and before.threads >= 1 and before.rss_mb > 0


def test_bench_refuses_a_soak_of_no_flights_before_measuring_anything(tmp_path: Path) -> None:
    from quad_tools.cli import bench
    from quad_tools.cli.main import build_parser
    from quad_tools.errors import CliError

    args = build_parser().parse_args(["bench", "--soak-flights", "0", "--out", str(tmp_path)])
    assert args.soak_flights == 0
    with pytest.raises(CliError, match=r"--soak-flights must be >= 1, got 0"):
        bench.main(args)
    assert not list(tmp_path.iterdir())
    assert build_parser().parse_args(["bench"]).soak_flights == 25  # about a minute
