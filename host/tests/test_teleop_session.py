"""TeleopSession driven tick by tick: tracking, contact reaction, clutch, snapshots."""

import threading
import time

import coal
import numpy as np
import pinocchio as pin
import pytest

from cinegen.haptics.mapping import MappingSettings
from cinegen.teleop import HandSample, TeleopSession, TeleopSettings

from cinegen.teleop.testing import ArmRobot, Obstacle

pytestmark = pytest.mark.timing

ANCHOR = np.array([0.0, 0.0, -0.15])


def make_session(obstacles=(), **kw):
    robot = ArmRobot()
    mapping = MappingSettings(scale=2.0, device_anchor=tuple(ANCHOR), workspace_min=(-2, -2, -2), workspace_max=(2, 2, 2), anchor_at_start=False)
    settings = TeleopSettings(mapping=mapping, link=3, actuator_load=False, **kw)
    return TeleopSession(robot, obstacles=obstacles, settings=settings)


def run_path(session, points, buttons=0):
    out = None
    for p in points:
        out = session.tick(HandSample(np.asarray(p, float), np.zeros(3), buttons), applied=None)
    return out


def test_robot_tool_follows_the_scaled_device_motion_in_free_space():
    s = make_session()
    start = s.snapshot() or None
    tool0 = s._tool_pose(s.q).translation.copy()
    # 1 s circle of 2 cm radius in the device's xz plane
    ts = np.arange(1, 1001) * 1e-3
    path = [ANCHOR + 0.02 * np.array([np.sin(2 * np.pi * t), 0.0, 1 - np.cos(2 * np.pi * t)]) for t in ts]
    err = []
    for p in path:
        f, _ = s.tick(HandSample(p), applied=None)
        snap = s.snapshot()
        expected = tool0 + 2.0 * (p - ANCHOR)
        err.append(np.linalg.norm(snap.tool.translation - expected))
        assert np.linalg.norm(f) < 1.0, "free space must feel free"
    assert max(err) < 2e-3  # tracking error of the 1 kHz solver step, robot side


def test_pushing_into_a_wall_feels_the_proxy_spring_and_the_robot_stays_out():
    robot = ArmRobot()
    pin_data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pin_data, robot.q0)
    tool0 = pin_data.oMf[robot.frame_of(3)].translation.copy()
    wall_x = tool0[0] + 0.03 + robot.radius  # wall surface ~3 cm in front of the tool
    wall = Obstacle("wall", pin.SE3(np.eye(3), np.array([wall_x + 0.05, 0, 0.3])), coal.Box(0.1, 1.0, 1.0))
    s = make_session(obstacles=[wall], passivity=False, max_force=50.0)

    def push(dx, ticks=300):
        f = None
        for k in range(1, ticks + 1):
            f, _ = s.tick(HandSample(ANCHOR + np.array([dx, 0, 0])), applied=None)
        return f

    forces = {dx: push(dx) for dx in (0.025, 0.027, 0.029)}  # device pushes, target beyond the wall
    d = min(c.distance for c in s.proxy.distances(s.q))
    assert d >= 0.0 and d < 1e-3  # on the surface, not through it
    assert s.snapshot().contacts
    # out of the wall, and stiff: device stiffness = scale^2 * K (power-conserving mapping)
    fx = {dx: f[0] for dx, f in forces.items()}
    assert all(v < -1.0 for v in fx.values())
    k_device = (fx[0.025] - fx[0.029]) / 0.004
    # tangential components stay small: the god-object slides, it does not drag
    assert all(abs(f[2]) < 0.05 * abs(f[0]) for f in forces.values())
    assert k_device == pytest.approx(2.0**2 * s.settings.coupling_stiffness, rel=0.1)


def test_clutch_freezes_the_robot_and_removes_the_force():
    s = make_session()
    run_path(s, [ANCHOR + [0.01 * k / 50, 0, 0] for k in range(50)])
    q_held = s.q.copy()
    f, t = run_path(s, [ANCHOR + [0.01 - 0.02 * k / 50, 0, 0] for k in range(50)], buttons=1)
    assert np.allclose(s.q, q_held, atol=1e-9) and np.allclose(f, 0) and np.allclose(t, 0)


def test_snapshot_is_readable_at_30_hz_while_the_source_driven_loop_runs():
    s = make_session()
    phase = {"t": 0.0}

    def source():
        phase["t"] += 1e-3
        return HandSample(ANCHOR + 0.01 * np.array([np.sin(phase["t"]), 0, 0]))

    s.set_source(source)
    s.start()
    try:
        seen = []
        for _ in range(12):
            time.sleep(1 / 30)
            snap = s.snapshot()
            assert snap is not None and snap.q.shape == (3,) and np.isfinite(snap.sigma_min)
            seen.append(snap.ticks)
    finally:
        s.stop()
    assert all(b > a for a, b in zip(seen, seen[1:]))
    rate = (seen[-1] - seen[0]) / (11 / 30)
    assert rate > 100  # the loop keeps running between snapshots (1 kHz nominal, shared CPU)


def test_snapshot_converts_to_the_ui_teleop_frame():
    pytest.importorskip("cinegen.ui.twin")
    s = make_session()
    run_path(s, [ANCHOR + [0.001 * k, 0, 0] for k in range(5)])
    snap = s.snapshot()
    frame = snap.to_ui_frame()
    assert np.array_equal(frame.q, snap.q) and frame.sigma_min == snap.sigma_min
    assert np.array_equal(frame.force, snap.robot_wrench[:3])
    assert np.allclose(frame.device.platform_position, ANCHOR + [0.004, 0, 0])


def test_per_robot_settings_file_sets_mapping_and_teleop_fields(tmp_path):
    from cinegen.teleop import TeleopError, load_settings

    (tmp_path / "ur5.toml").write_text('[mapping]\nscale = 3.0\nclutch_button = 1\n[teleop]\ncoupling_stiffness = 900.0\nlink = 6\n')
    s = load_settings(tmp_path / "ur5.toml")
    assert s.mapping.scale == 3.0 and s.mapping.clutch_button == 1 and s.coupling_stiffness == 900.0 and s.link == 6
    assert s.max_force == TeleopSettings().max_force  # untouched fields keep their defaults
    (tmp_path / "bad.toml").write_text('[teleop]\nstifness = 1\n')
    with pytest.raises(TeleopError, match="stifness"):
        load_settings(tmp_path / "bad.toml")
    (tmp_path / "neg.json").write_text('{"teleop": {"max_force": -1}}')
    with pytest.raises(TeleopError, match="max_force must be a number > 0"):
        load_settings(tmp_path / "neg.json")
    (tmp_path / "dc.toml").write_text('[teleop]\ndevice_contact = true\n')
    assert load_settings(tmp_path / "dc.toml").device_contact is True and TeleopSettings().device_contact is False
    (tmp_path / "dc3.toml").write_text('[teleop]\ndevice_contact = 3\n')
    with pytest.raises(TeleopError, match=r"device_contact must be true or false, got 3$"):
        load_settings(tmp_path / "dc3.toml")
