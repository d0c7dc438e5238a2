"""`cinegen demo` for the operator, without a browser: the banner's state follows the
device, Record records the session's robot, every loop of the UI and of the session is
supervised (an exception injected into each is shown and the loop goes on, or the session
stops with its forces off), and the demo's outcome says why it ended badly.

The simulator runs in this process on its virtual clock (see test_demo.py)."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pinocchio as pin
import pytest

from cinegen import raff

pytestmark = [pytest.mark.timeout(400), pytest.mark.needs_sim, pytest.mark.timing]

VIRTUAL_SIM = "sim:demo-operator-{}?clock=virtual&transport=serial&hand=hold"
_names = itertools.count()


def _until(cond, seconds=60.0, step=0.02):
    deadline = time.monotonic() + seconds
    while not cond():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(step)


@pytest.fixture
def demo():
    from cinegen.demo import Demo
    from cinegen.ui.browser import free_port

    d = Demo(raff.example("workcell"), port=free_port(), device_url=VIRTUAL_SIM.format(next(_names)))
    d.start()
    yield d
    d.stop()


def test_the_banner_follows_the_device_into_a_fault_and_the_outcome_says_why(demo):
    panel = demo.app.device_panel
    _until(lambda: panel.kind == "forces_enabled")
    assert demo.outcome() is None
    assert "applied" in panel._shown and "largest gap" in panel._shown
    demo.sim.inject("supply_sag", voltage=5.0)
    _until(lambda: panel.kind == "fault")
    assert "supply_undervoltage" in panel._shown and "power supply" in panel._shown
    assert panel.resume_btn.visible
    # the twin turns red with it
    from cinegen.ui.twin import FAULT_RED

    _until(lambda: demo.app.twin._colour == FAULT_RED)
    why = demo.outcome()
    assert why.startswith("the device ended in fault: supply_undervoltage"), why
    # the page's button: clear and continue (the supply is back)
    demo.sim.inject("clear")
    panel._resume()
    _until(lambda: panel.kind == "forces_enabled")
    assert demo.outcome() is None and panel.resume_error is None


def test_record_in_the_demo_records_the_session_driven_robot(demo):
    app = demo.app
    _until(lambda: demo.session.snapshot() is not None)
    app.start_recording()
    hand0 = demo.bridge.hand_position.copy()
    qs = []
    for k in range(1, 41):
        demo.bridge._on_hand(pin.SE3(np.eye(3), hand0 + np.array([0.0005 * k, 0.0, 0.0])))
        t_dev = demo.device.next_state(2.0).device_time
        while demo.device.next_state(2.0).device_time < t_dev + 0.02:
            pass
        qs.append(demo.session.snapshot().q.copy())
    _until(lambda: len(app.feed_recorder._t) > 10)
    task = app.stop_recording()
    assert task.q.shape[1] == app.robot.model.nq and len(task.t) > 10
    assert np.all(np.diff(task.t) > 0)
    # what was recorded is what the session drove: the first and last samples lie on its path
    path = np.array(qs)
    moved = np.linalg.norm(task.q[-1] - task.q[0])
    assert moved > 1e-3, "the recorded robot did not move"
    assert min(np.linalg.norm(path - task.q[-1], axis=1)) < 0.2 * moved


def test_an_exception_in_each_ui_loop_is_shown_and_the_loop_goes_on(demo):
    app, bridge = demo.app, demo.bridge
    panel = app.device_panel
    # the scene loop: one frame raises
    real_draw = app.draw_frame
    calls = {"n": 0}

    def draw_once_broken(*a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("injected into the scene loop")
        return real_draw(*a, **k)

    app.draw_frame = draw_once_broken
    _until(lambda: "ui-scene" in panel.errors)
    assert "injected into the scene loop" in panel.errors["ui-scene"]
    n = calls["n"]
    _until(lambda: calls["n"] > n + 10)  # restarted: frames are drawn again
    # the bridge's loop
    real_pump = bridge.pump
    bridge.pump = lambda: (_ for _ in ()).throw(RuntimeError("injected into the bridge"))
    _until(lambda: "ui-teleop-bridge" in panel.errors)
    bridge.pump = real_pump
    frames = bridge.frames
    _until(lambda: bridge.frames > frames + 5)
    # the kinematics process killed: reported and started again
    old = app.loop_host.process
    old.kill()
    _until(lambda: "kinematics process" in panel.errors and app.loop_host.process is not old)
    _until(lambda: app.loop_host.is_alive() and all(v.loop.host is app.loop_host for v in app.views.values()))
    assert np.all(np.isfinite(app.state()["q"]))
    # the page shows every one of them
    for where in ("ui-scene", "ui-teleop-bridge", "kinematics process"):
        assert f"{where} failed" in panel._shown, panel._shown


@pytest.mark.parametrize("before_first_tick", [False, True], ids=["running", "before-first-tick"])
def test_an_exception_in_the_session_loop_stops_it_safely_and_the_page_says_so(demo, before_first_tick):
    session = demo.session

    def broken(*a, **k):
        raise RuntimeError("injected into the teleop tick")

    with session._lock:
        if before_first_tick:  # a session that fails on its first tick has no snapshot to say why
            session._snapshot = None
        session.tick = broken
    _until(lambda: "teleop session" in demo.app.device_panel.errors)
    assert "injected into the teleop tick" in demo.app.device_panel.errors["teleop session"]
    _until(lambda: demo.device.device_state != "forces_enabled")  # forces off
    _until(lambda: np.abs(np.asarray(demo.sim.truth().current)).max() < 0.01)
    why = demo.outcome()
    assert why.startswith("the teleop loop failed") and "forces were turned off" in why
