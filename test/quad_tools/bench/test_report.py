"""The benchmark report's sections, from made-up figures (no flights)."""

from __future__ import annotations


def test_the_readers_section_shows_each_case_and_says_when_it_did_not_run() -> None:
    from quad_tools.bench.report import readers_section

    stat = {"median": 500.0, "min": 480.0, "max": 520.0}
    one = {"median": 1.0, "min": 1.0, "max": 1.0}
    case = {"us_per_step": stat, "vs_gate_off": one, "startup_time": one, "settle_s": one, "windows": one}
    lines = readers_section({"gate off": {**case, "waited_s": one}, "outside reader": {**case, "waited_s": one}})
    rows = [line for line in lines if line.startswith("| gate off") or line.startswith("| outside reader")]
    assert len(rows) == 2
    assert "500 (480 - 520)" in rows[0]
    assert readers_section(None)[-1] == "Not run (--skip-graph)."
