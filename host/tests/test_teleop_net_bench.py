"""bench-teleop-net's viewer table: the goal (>= 99.5 % of the operator's ticks on time) at
its exact value both sides, skipped ticks never on time, and the block its markers hold."""

from __future__ import annotations

from cinegen.teleop.net.bench import ON_TIME_GOAL, VIEWERS_BEGIN, VIEWERS_END, render_viewers


def _row(viewers, ticks, on_time, skipped=0):
    return {"viewers": viewers, "ticks": ticks, "on_time": on_time, "skipped": skipped, "late_p99": 4e-4,
            "viewer_rate": 250.0 if viewers else None, "loop": "SCHED_FIFO 10"}


def test_the_viewer_goal_is_met_at_exactly_99_5_percent_and_not_one_tick_below():
    assert ON_TIME_GOAL == 0.995
    text = render_viewers([_row(0, 4000, 4000), _row(1, 4000, 3980), _row(4, 4000, 3979), _row(16, 4000, 4000, 3)],
                          "2 CPUs")
    lines = [ln for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()]
    assert lines[0].endswith("| baseline |")
    assert "| 1 | 4000 | 99.50 % |" in lines[1] and lines[1].endswith("| yes |")  # 3980 / 4000 = 0.995
    assert "| 4 | 4000 | 99.48 % |" in lines[2] and lines[2].endswith("| no |")
    assert "(+3 skipped)" in lines[3] and lines[3].endswith("| no |")  # all on time, but ticks were dropped
    assert "| 250 |" in lines[1] and text.startswith("\n") and text.endswith("\n")
    assert VIEWERS_BEGIN not in text and VIEWERS_END not in text


def test_the_contact_rows_goals_at_their_exact_values():
    import numpy as np

    from cinegen.teleop.net.bench_contact import ENERGY_GOAL, PP_GOAL, render

    def row(pp, e, faults=()):
        return {"mode": "model", "rtt": 0.05, "pp": pp, "energy_min": e, "push": 1.0, "state": "forces_enabled",
                "faults": list(faults)}

    rows = [row(np.nextafter(PP_GOAL, 0.0), ENERGY_GOAL), row(PP_GOAL, 0.0), row(0.0, np.nextafter(ENERGY_GOAL, -1.0)),
            row(0.0, 0.0, ["overforce"])]
    met = [line.rstrip(" |").rsplit("| ", 1)[-1] for line in render(rows, "m").splitlines() if line.startswith("| 50 ms")]
    assert met == ["yes", "no", "no", "no"]


def test_the_viewers_row_gives_the_operator_a_core_and_the_robot_side_the_rest():
    import os

    from cinegen.teleop.net.bench import split_cores

    cores = os.sched_getaffinity(0)
    split = split_cores()
    if len(cores) == 1:
        assert split is None
        return
    operator, robot = split
    assert len(operator) == 1 and operator.isdisjoint(robot) and operator | robot == cores
