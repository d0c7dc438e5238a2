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

def test_the_tracking_row_counts_the_acknowledged_command_and_meets_the_goal_at_exactly_2_mm():
    import numpy as np

    from cinegen.teleop.net.bench_tracking import GOAL, errors, render

    # commands 1..4 sent at 0.5, 1.0, 1.5, 2.0 s along x (1 mm apart); settle at 1 s: the
    # state acknowledging command 1 is the start-up, left out
    sent = {k: (0.5 * k, np.array([1e-3 * k, 0.0, 0.0])) for k in range(1, 5)}
    states = [(0.1, 1, np.array([0.0, 0.0, 0.0]), 2),  # start-up
              (0.2, 2, np.array([2e-3, 0.0, 0.0]), 4),  # 0 off its own command, 2 mm behind the newest
              (0.3, 3, np.array([3e-3, 0.0, 3e-3]), 4),  # 3 mm off its own (z), 1 mm x + 3 mm z off the newest
              (0.4, 9, np.array([0.0, 0.0, 0.0]), 4)]  # acknowledges a command never sent: ignored
    e = errors(states, sent, settle=1.0)
    assert e["n"] == 2
    assert e["own"]["max"] == 3e-3 and e["own"]["p50"] == 1.5e-3
    np.testing.assert_allclose(e["seen"]["max"], np.hypot(1e-3, 3e-3))

    def row(p99, mx, n=100):
        return {"rtt": 0.05, "loss": 0.0, "n": n, "own": {"p50": 0.0, "p99": p99, "max": mx},
                "seen": {"p50": 0.01, "p99": 0.012, "max": 0.013}, "holding": 0, "statuses": 100, "holds": 0,
                "commands": 5000, "received": 4990, "applied": 4990}

    rows = [row(GOAL, GOAL), row(1e-3, np.nextafter(GOAL, 1.0)), row(np.nextafter(GOAL, 1.0), GOAL), row(0.0, 0.0, n=0)]
    text = render(rows, "m")
    met = [line.rstrip(" |").rsplit("| ", 1)[-1] for line in text.splitlines() if line.startswith("| 50 ms")]
    assert GOAL == 2e-3 and met == ["yes", "no", "no", "no"]  # no states: not met
    assert "| 50 ms | 0 % | 100 | 0.00 / 2.00 / 2.00 | 10.00 / 12.00 |" in text


def test_the_tracking_path_is_free_space_and_the_robot_follows_it_in_process_within_its_closed_form():
    """The bench's circle on the simulated puma in-process (commands every tick, no network):
    nothing within 5 cm of the tool's links, always TRACKING, and the error bounded by the
    impedance law's closed forms: the centripetal acceleration a = v^2 / r is not fed forward,
    so the tool lags by a / omega^2 (omega = 2 pi x 8 Hz, the closed loop's bandwidth: 0.53 mm
    at 0.2 m/s round 30 mm), plus the friction offset (0.17 mm, the ramp test of
    test_teleop_robot_endpoint.py) and one period of path (0.2 mm): under 1 mm."""
    import numpy as np

    from cinegen import raff
    from cinegen.teleop.net.bench_tracking import RADIUS, SETTLE, SPEED, path_offset
    from cinegen.teleop.net.simrobot import SimSettings, SimulatedRobot
    from cinegen.teleop.robot_side import RobotCommand, RobotStatus

    w = raff.load(raff.example("workcell"))
    sim = SimulatedRobot(w.robots["puma"], w.obstacles, settings=SimSettings(ft_noise_force=0, ft_noise_torque=0))
    omega = 2 * np.pi * sim.settings.bandwidth
    bound = SPEED ** 2 / RADIUS / omega ** 2 + 0.17e-3 + SPEED * sim.period + 0.1e-3
    assert bound < 1e-3
    p0 = sim.tool_pose()
    worst, nearest = 0.0, np.inf
    for k in range(3000):
        t = k * sim.period
        p = p0.copy()
        p[:3] += path_offset(t)
        sim.command(RobotCommand(seq=k + 1, t=t, pose=p))
        sim.update(t)
        if k % 20 == 0:
            nearest = min(nearest, min(c.distance for c in sim.contact.distances(sim.q, cutoff=np.inf)
                                       if c.name_b.startswith("obstacle")))
        if t >= SETTLE:
            assert sim.status is RobotStatus.TRACKING
            worst = max(worst, float(np.linalg.norm(sim.tool_pose()[:3] - p[:3])))
    assert nearest > 0.05
    assert 0.3e-3 < worst < bound  # measured 0.61 mm
