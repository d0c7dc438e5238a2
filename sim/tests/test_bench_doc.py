"""docs/sim.md's benchmark block: its sentences are what its table says (make bench-sim
writes both; a rerun cannot leave a sentence that contradicts the figures), and the goal
is the ratio to the baseline, decided at its exact value."""

from __future__ import annotations

from pathlib import Path

from cinegen.docblock import inner_text
from cinegen.sim import bench

DOC = Path(__file__).resolve().parents[2] / "docs" / "sim.md"


def _res(plant: float, device: float) -> dict:
    return {"plant": {"median": plant, "min": plant}, "device": {"median": device, "min": device},
            "end_to_end": {"median": 10.0, "min": 9.0},
            "realtime": {"virtual_s": 5.0, "wall_s": 5.0, "jitter_p50_us": 100.9, "jitter_p99_us": 253.2,
                         "jitter_max_us": 2500.7, "overruns": 0}}


def test_the_committed_block_is_its_table_rendered():
    inner = inner_text(DOC.read_text(), bench.BEGIN, bench.END)
    res, meta = bench.parse_block(inner)
    assert inner.strip() == bench.block(res, meta).strip()


def test_the_goal_is_the_ratio_to_the_plant_alone_at_its_exact_value():
    assert bench.goal_met(_res(100.0, 100.0 * bench.GOAL_RATIO))
    assert not bench.goal_met(_res(100.0, 100.0 * bench.GOAL_RATIO - 1e-9))
    # the same device on a CPU half as fast: the factors halve, the verdict stays
    assert bench.goal_met(_res(50.0, 50.0 * bench.GOAL_RATIO))


def test_the_prose_follows_the_figures():
    meta = {"reps": 5, "seconds": 10.0, "date": "2026-12-22", "cores": 2, "load": 19.6}
    fast, slow = bench.prose(_res(138.0, 75.0), meta), bench.prose(_res(95.0, 30.0), meta)
    assert "**met**, 0.54 (75x against 138x)" in fast and "load average 19.6" in fast
    assert "**NOT met**, 0.32 (30x against 95x)" in slow
    res, got = bench.parse_block(bench.block(_res(95.0, 45.0), meta))
    assert (res["device"]["median"], res["plant"]["median"], got) == (45.0, 95.0, meta)
