"""UI model pieces without a browser: tracking, joint speed and load, twin, recording."""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cinegen.errors import CinegenError
from cinegen.ui.recording import TaskRecorder, Trajectory
from cinegen.ui.twin import DeltaGeometry, delta_arm_angles, delta_points

PENDULUM = """RAFF pendulum
robot p {
  base { }
  link 1 {
    parameters { alpha 90.0 }
    type 2 pred 0 range { -180.0 180.0 } torque 4.0 mass 2.0 com 100.0 0.0 0.0
  }
}
"""


def _raff_robot(text, tmp_path):
    from cinegen.ui.source import RobotSource

    path = tmp_path / "robot.raff"
    path.write_text(text)
    return RobotSource(path).load()


def test_joint_load_colour_input_is_rnea_torque_over_limit_m_g_l_for_a_horizontal_pendulum(tmp_path):
    from cinegen.ui.runtime import KinematicsLoop

    robot = _raff_robot(PENDULUM, tmp_path)
    loop = KinematicsLoop(robot)
    snap = loop.step_once()
    g = float(np.linalg.norm(robot.model.gravity.linear))
    # the arm is horizontal at theta = 0 (joint axis horizontal after alpha = 90 deg)
    lever = 0.100  # the COM, 100 mm along the link's x axis
    assert abs(snap.tau[0]) == pytest.approx(2.0 * g * lever, rel=1e-9)
    assert snap.load[0] == pytest.approx(2.0 * g * lever / 4.0, rel=1e-9)


def test_joint_speed_estimate_follows_a_driven_ramp_at_its_slope(tmp_path):
    from cinegen.ui.runtime import KinematicsLoop

    robot = _raff_robot(PENDULUM, tmp_path)
    loop = KinematicsLoop(robot)
    rate, dt = 0.8, 1e-3  # rad/s
    for k in range(400):  # the low-pass settles in ~50 ticks
        loop.drive(0, rate * dt * (k + 1))
        snap = loop.step_once(dt)
    assert snap.q[0] == pytest.approx(rate * dt * 400, abs=1e-9)
    assert snap.qdot[0] == pytest.approx(rate, rel=1e-6)


def _ur5_path():
    for parent in __import__("pathlib").Path(pin.__file__).resolve().parents:
        cand = parent / "share" / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
        if cand.is_file():
            return cand
    pytest.skip("example-robot-data UR5 URDF not found")


@pytest.mark.parametrize("tracker_name", ["DlsTracker", "SolverTracker"])
def test_tracking_reaches_a_reachable_gizmo_pose_computed_by_forward_kinematics(tracker_name):
    from cinegen.ui import tracking
    from cinegen.ui.robot import from_urdf

    robot = from_urdf(_ur5_path())
    if tracker_name == "SolverTracker":
        solver_adapter = pytest.importorskip("cinegen.ui.solver_adapter")
        tracker = solver_adapter.SolverTracker(robot)
    else:
        tracker = tracking.DlsTracker(robot)
    rng = np.random.default_rng(7)
    q = np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.2])
    goal = q + rng.uniform(-0.15, 0.15, 6)
    data = robot.model.createData()
    fid = robot.link("wrist_3_link").frame_id
    pin.framesForwardKinematics(robot.model, data, goal)
    target = pin.SE3(data.oMf[fid])
    tracker.set_target("wrist_3_link", target)
    for _ in range(3000):
        q, info = tracker.step(q, 1e-3)
    pin.framesForwardKinematics(robot.model, data, q)
    err = pin.log6(data.oMf[fid].actInv(target)).vector
    assert np.linalg.norm(err) < 1e-6
    assert info.sigma_min > 1e-3


def test_driven_joint_holds_its_value_while_the_gizmo_pulls():
    from cinegen.ui.robot import from_urdf
    from cinegen.ui.tracking import make_tracker

    robot = from_urdf(_ur5_path())
    tracker = make_tracker(robot)
    q = np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.2])
    data = robot.model.createData()
    fid = robot.link("wrist_3_link").frame_id
    goal = q + np.array([0.0, 0.1, -0.12, 0.08, 0.1, -0.1])  # same base angle: reachable
    pin.framesForwardKinematics(robot.model, data, goal)
    target = pin.SE3(data.oMf[fid])
    tracker.set_target("wrist_3_link", target)
    tracker.drive(0, 0.3)
    for _ in range(2000):
        q, _info = tracker.step(q, 1e-3)
    assert q[0] == pytest.approx(0.3, abs=1e-9)
    pin.framesForwardKinematics(robot.model, data, q)
    assert np.linalg.norm(data.oMf[fid].translation - target.translation) < 1e-6  # the free ones reached it


def test_an_idle_loop_stops_solving_and_a_new_target_wakes_it_up_to_reach_the_fk_pose():
    from cinegen.ui.robot import from_urdf
    from cinegen.ui.runtime import SETTLE_STEPS, KinematicsLoop

    robot = from_urdf(_ur5_path())
    loop = KinematicsLoop(robot)
    loop.set_q(np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.2]))
    for _ in range(50):  # no target, nothing driven: the solver soon moves nothing
        loop.step_once()
    assert loop.settled
    steps, q_idle, tick = loop.solver_steps, loop.snapshot().q.copy(), loop.snapshot().tick
    for _ in range(100):
        snap = loop.step_once()
    assert loop.solver_steps == steps  # skipped: no solver call while settled ...
    assert snap.tick == tick + 100 and np.array_equal(snap.q, q_idle)  # ... but the loop still ticks
    # a gizmo target (a pose forward kinematics gives) wakes it; it reaches it, then settles again
    goal = q_idle + np.array([0.1, -0.1, 0.1, 0.05, -0.1, 0.1])
    data = robot.model.createData()
    fid = robot.link("wrist_3_link").frame_id
    pin.framesForwardKinematics(robot.model, data, goal)
    loop.set_target("wrist_3_link", pin.SE3(data.oMf[fid]))
    assert not loop.settled
    for _ in range(3000):
        snap = loop.step_once()
    pin.framesForwardKinematics(robot.model, data, snap.q)
    assert np.linalg.norm(pin.log6(data.oMf[fid].actInv(pin.SE3(loop.tracker.target))).vector) < 1e-6
    assert loop.settled and loop.solver_steps < steps + 3000
    assert np.abs(snap.qdot).max() < 1e-3  # the speed spheres shrink to nothing
    # a driven joint is a command too
    loop.drive(0, float(snap.q[0]) + 0.05)
    loop.step_once()
    assert not loop.settled or SETTLE_STEPS == 0


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.23, -0.12))
def test_twin_arm_angles_put_every_forearm_at_its_length(x, y, z):
    geom = DeltaGeometry()
    p = np.array([x, y, z])
    theta = delta_arm_angles(geom, p)
    pts = delta_points(geom, p, theta)
    np.testing.assert_allclose(np.linalg.norm(pts["elbows"] - pts["shoulders"], axis=1), geom.upper_arm, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pts["elbows"] - pts["attach"], axis=1), geom.forearm, atol=1e-9)
    # elbow-outward branch: each elbow is farther from the z axis than its shoulder
    assert np.all(np.linalg.norm(pts["elbows"][:, :2], axis=1) > geom.base_radius - 1e-12)


def test_twin_rejects_a_platform_position_outside_the_workspace():
    with pytest.raises(ValueError, match="outside the DELTA workspace"):
        delta_arm_angles(DeltaGeometry(), np.array([0.0, 0.0, -0.5]))


# --- task recording -------------------------------------------------------------------------
finite = st.floats(-10, 10, allow_nan=False, width=32)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4), st.lists(st.tuples(st.floats(0.0, 1.0), st.lists(finite, min_size=4, max_size=4)), min_size=1, max_size=30))
def test_task_exports_read_back_to_the_same_trajectory(tmp_path_factory, nq, rows):
    t = np.cumsum([r[0] for r in rows])
    q = np.array([r[1][:nq] for r in rows], float)
    traj = Trajectory([f"j{i}" for i in range(nq)], t - t[0], q, "arm")
    folder = tmp_path_factory.mktemp("task")
    for fmt, text in (("csv", traj.to_csv()), ("json", traj.to_json())):
        path = folder / f"task.{fmt}"
        path.write_text(text)
        back = Trajectory.load(path)
        assert back.joints == traj.joints
        np.testing.assert_allclose(back.t, traj.t, atol=1e-6)
        np.testing.assert_allclose(back.q, traj.q, rtol=1e-8, atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200), st.sampled_from(["csv", "json"]))
def test_task_loader_turns_any_garbage_into_a_clear_error(tmp_path_factory, text, fmt):
    path = tmp_path_factory.mktemp("bad") / f"task.{fmt}"
    path.write_text(text)
    try:
        Trajectory.load(path)
    except CinegenError as exc:
        assert str(path) in str(exc)


def test_playback_interpolates_linearly_between_samples():
    traj = Trajectory(["a", "b"], np.array([0.0, 1.0, 3.0]), np.array([[0.0, 1.0], [2.0, 1.0], [2.0, -3.0]]))
    q, done = traj.sample(2.0)
    np.testing.assert_allclose(q, [2.0, -1.0])
    assert not done
    assert traj.sample(3.5)[1]


def test_recorder_keeps_at_most_one_sample_per_interval():
    rec = TaskRecorder(min_interval=0.01)
    rec.start()
    for k in range(1000):  # 1 kHz for one second
        rec.sample(k * 1e-3, np.array([k * 1e-3]))
    traj = rec.stop(["j"])
    assert 99 <= len(traj.t) <= 101
    assert np.all(np.diff(traj.t) >= 0.01 - 1e-12)
    with pytest.raises(CinegenError):
        TaskRecorder().stop(["j"])


def test_cli_reports_a_raff_error_in_one_line_and_exits_1(tmp_path, capsys):
    from cinegen.cli import main

    bad = tmp_path / "bad.raff"
    bad.write_text("RAFF x\nrobot r {\n  link 1 { type 9 pred 0 }\n}\n")
    assert main(["ui", str(bad), "--port", "0"]) == 1  # a bad port is refused before anything
    capsys.readouterr()
    assert main(["ui", str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.raff:3:" in err[0], err
    assert main(["ui", str(tmp_path / "missing.raff")]) == 1
    assert "no such file" in capsys.readouterr().err


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs Linux thread affinity")
def test_a_paced_loop_given_a_core_runs_its_thread_there_and_leaves_the_caller_alone():
    from cinegen.pacing import PacedLoop

    cores = sorted(os.sched_getaffinity(0))
    before, seen = set(os.sched_getaffinity(0)), []
    loop = PacedLoop(lambda: (seen.append(os.sched_getaffinity(0)), loop._stop.set()), 1e-3, cpu=cores[-1])
    loop.start()
    loop._thread.join(5.0)
    assert seen and seen[0] == {cores[-1]}
    assert loop.scheduling.endswith(f"on CPU {cores[-1]}")
    assert os.sched_getaffinity(0) == before  # per thread: the caller keeps its cores


def test_the_realtime_options_refuse_a_core_this_process_may_not_use():
    import argparse

    from cinegen.pacing import DEFAULT_PRIORITY, add_realtime_arguments, realtime_options

    ap = argparse.ArgumentParser()
    add_realtime_arguments(ap)
    assert realtime_options(ap.parse_args([])) == (DEFAULT_PRIORITY, None)
    assert realtime_options(ap.parse_args(["--no-realtime", "--rt-cpu", "0"]))[0] is None
    with pytest.raises(CinegenError, match="--rt-cpu 4096"):
        realtime_options(ap.parse_args(["--rt-cpu", "4096"]))


# --- the 1 kHz pacing, on a virtual clock (deterministic: no wall-clock timing in tests) ---
class _VirtualClock:
    def __init__(self):
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds


def _paced_run(cost, until: float = 1.0, max_backlog: float = 0.02):
    """Run a PacedLoop whose k-th tick costs cost(k) s of virtual time; (loop, start times)."""
    from cinegen.ui.runtime import PacedLoop

    clock, starts = _VirtualClock(), []

    def body():
        starts.append(clock.t)
        clock.t += cost(len(starts) - 1)
        if clock.t >= until:
            loop.stop()

    loop = PacedLoop(body, 1e-3, clock=clock.now, sleep=clock.sleep, max_backlog=max_backlog)
    loop.run_here()
    return loop, np.array(starts)


def test_paced_loop_keeps_every_1khz_deadline_on_average_when_ticks_run_late():
    # 0.1 ms ticks, but every 50th takes 2.5 ms: the two ticks it overruns follow at once
    loop, starts = _paced_run(lambda k: 2.5e-3 if k % 50 == 49 else 1e-4)
    ticks = len(starts)
    # the schedule: tick k is due at k ms and never starts before it
    assert np.all(starts >= 1e-3 * np.arange(ticks) - 1e-12)
    # ... so 1 s holds 1000 ticks (a loop that restarts its schedule when late loses 1-2 per stall)
    assert ticks == 1000, ticks
    assert loop.dropped == 0
    late = starts - 1e-3 * np.arange(ticks)
    assert late.max() == pytest.approx(1.5e-3, abs=1e-9)  # the 2.5 ms tick delays the next by 1.5 ms
    assert loop.meter.summary()["rate_hz"] == pytest.approx(1000.0, rel=2e-3)


def test_paced_loop_drops_the_backlog_of_a_stall_longer_than_its_limit_instead_of_bursting():
    loop, starts = _paced_run(lambda k: 50e-3 if k == 100 else 1e-4, until=0.5)
    # after the 50 ms stall at t = 100 ms the next tick starts at once, 49 ms late: that
    # is more than the 20 ms limit, so those ticks are given up and counted
    assert loop.dropped == 49
    gaps = np.diff(starts[101:])
    np.testing.assert_allclose(gaps, 1e-3, atol=1e-9)  # then on schedule again: no burst


# --- the initial camera ----------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 40), aspect=st.floats(0.5, 3.0),
       width=st.integers(500, 2600), log_scale=st.floats(-1.0, 1.0))
def test_fitted_camera_puts_every_point_inside_the_free_view_and_the_box_fills_it(seed, n, aspect, width, log_scale):
    from types import SimpleNamespace

    from cinegen.ui.browser import project
    from cinegen.ui.camera import FOV, UP, fit_camera, free_fraction

    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)) * 10**log_scale + rng.uniform(-3, 3, size=3)
    height = width / aspect
    free = free_fraction(width)
    eye, look_at = fit_camera(pts, aspect=aspect, view_fraction=free)
    # project with the test helper's own pinhole model of the three.js camera
    client = SimpleNamespace(camera=SimpleNamespace(position=eye, look_at=look_at, up_direction=UP, fov=FOV))
    px = np.array([project(client, p, width=width, height=height) for p in pts])
    f = (look_at - eye) / np.linalg.norm(look_at - eye)
    assert np.all((pts - eye) @ f > 0), "a point behind the camera"
    free_w = free * width
    assert px[:, 0].min() >= -1e-6 and px[:, 0].max() <= free_w + 1e-6
    assert px[:, 1].min() >= -1e-6 and px[:, 1].max() <= height + 1e-6
    # tight: the closest camera that fits, so some point touches the 90 % margin
    nx = np.abs(px[:, 0] - free_w / 2) / (free_w / 2)
    ny = np.abs(px[:, 1] - height / 2) / (height / 2)
    assert max(nx.max(), ny.max()) == pytest.approx(0.9, abs=1e-6)


# --- every robot of a world ------------------------------------------------------------------
def test_every_robot_of_a_two_robot_world_is_drawn_and_tracks_its_own_gizmo():
    from pathlib import Path

    import cinegen.raff as raff
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    path = Path(__file__).resolve().parents[2] / "raff" / "examples" / "workcell.raff"
    world = raff.load(path)
    assert len(world.robots) == 2
    app = UiApp(path, UiOptions(port=free_port(), watch=False)).start()
    try:
        assert app.robot_ids == list(world.robots)
        first, second = app.robot_ids
        # every link of every robot has a node, drawn where the RAFF model's own FK puts it
        time.sleep(0.3)
        for rid, robot in world.robots.items():
            data = robot.model.createData()
            pin.framesForwardKinematics(robot.model, data, robot.q0)
            nodes = app.views[rid].scene.link_nodes
            assert set(nodes) == {f"link{i}" for i in robot.link_ids}
            for i in robot.link_ids:
                np.testing.assert_allclose(nodes[f"link{i}"].position, data.oMf[robot.frame_of(i)].translation,
                                           atol=1e-9)
        # the second robot's gizmo pulls its tool 3 cm down; the first robot does not move
        q_first = app.state(first)["q"]
        app.select_link("link5", robot_id=second)
        start = app.state(second)["poses"]["link5"]
        target = start[0] + np.array([0.0, 0.0, -0.03])
        app.move_gizmo(pin.SE3(start[1], target), robot_id=second)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and np.linalg.norm(app.state(second)["poses"]["link5"][0] - target) > 1e-4:
            time.sleep(0.05)
        after = app.state(second)
        assert np.linalg.norm(after["poses"]["link5"][0] - target) < 1e-4
        np.testing.assert_array_equal(app.state(first)["q"], q_first)
        assert app.views[second].gizmo.visible and not app.views[first].gizmo.visible
        # the scene shows the moved link (the scene thread drew a frame since)
        time.sleep(0.2)
        drawn = np.asarray(app.views[second].scene.link_nodes["link5"].position)
        assert np.linalg.norm(drawn - app.state(second)["poses"]["link5"][0]) < 5e-3
    finally:
        app.stop()


def test_a_position_only_gizmo_offers_no_rotation_rings_and_a_pose_gizmo_does():
    from pathlib import Path

    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    path = Path(__file__).resolve().parents[2] / "raff" / "examples" / "minidelta.raff"
    app = UiApp(path, UiOptions(port=free_port(), watch=False)).start()
    try:
        view = app.view
        # a parallel robot's platform follows the gizmo's position by default
        assert view.loop.tracker.mode == "position" and view.gizmo.disable_rotations
        view.set_mode("pose")
        assert view.loop.tracker.mode == "pose" and not view.gizmo.disable_rotations
        view.set_mode("position")
        assert view.gizmo.disable_rotations
        with pytest.raises(ValueError, match="gizmo mode"):
            view.set_mode("spin")
    finally:
        app.stop()


def test_a_joint_value_a_client_typed_is_not_overwritten_before_its_callback_drives_it():
    """viser stores a client's slider edit, then runs our callback on its thread pool; the
    panel's periodic refresh may run in between and must not put the old value back."""
    from pathlib import Path
    from types import SimpleNamespace

    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    path = Path(__file__).resolve().parents[2] / "raff" / "examples" / "manipulator_5dof.raff"
    app = UiApp(path, UiOptions(port=free_port(), watch=False)).start()
    try:
        panels = app.panels
        qi = min(panels.joint_rows)
        slider, driven, scale = panels.joint_rows[qi]
        q0 = app.loop.snapshot().q.copy()
        typed = round(float(np.degrees(q0[qi])) + 40.0, 1)
        slider._impl.value = typed  # what viser does with the client's message, before the callback
        panels.refresh(q0, 1.0)  # the scene thread's refresh comes first
        assert slider.value == typed
        panels._on_joint(SimpleNamespace(client_id=1), qi, slider, driven, scale)  # then the callback
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and abs(app.loop.snapshot().q[qi] - np.radians(typed)) > 1e-9:
            time.sleep(0.05)
        assert app.loop.snapshot().q[qi] == pytest.approx(np.radians(typed), abs=1e-9)
    finally:
        app.stop()
