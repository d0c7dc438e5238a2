"""A faulted device stops driving the robot; a failing loop stops the session safely.

On the simulated device through the real client (virtual clock: device time advances
only while the host reads the link, so the machine's load cannot fail a bound). Ground
truth is the simulator's: its state, its faults, the motor currents.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from cinegen.device import Device
from cinegen.haptics.mapping import MappingSettings
from cinegen.teleop import TeleopSession, TeleopSettings
from cinegen.teleop.testing import ArmRobot

pytestmark = [pytest.mark.needs_sim, pytest.mark.timeout(300), pytest.mark.timing]


def wait_virtual(link, seconds, wall_timeout=60.0):
    dev = link.device
    end = dev.time + seconds
    deadline = time.monotonic() + wall_timeout
    while dev.time < end and time.monotonic() < deadline:
        time.sleep(0.005)
    assert dev.time >= end, "virtual time did not advance"


def wait_for(cond, link, seconds=2.0, step=0.01):
    """Virtual seconds until cond() holds; the elapsed virtual time (fails past `seconds`)."""
    t0 = link.device.time
    while not cond():
        assert link.device.time - t0 < seconds, "condition not reached"
        wait_virtual(link, step)
    return link.device.time - t0


@pytest.fixture
def running():
    dev = Device.open("sim:?transport=serial&hand=hold&clock=virtual")
    link = dev._link
    dev.calibrate()
    wait_virtual(link, 0.3)
    session = TeleopSession(ArmRobot(), dev, settings=TeleopSettings(mapping=MappingSettings(scale=2.0), link=3,
                                                                     actuator_load=False))
    session.start()
    wait_virtual(link, 0.5)
    assert dev.device_state == "forces_enabled"
    yield session, dev, link
    session.stop()
    dev.close()


def _move_hand(link, offset, steps=20):
    centre = link.device.truth().position.copy()
    for k in range(1, steps + 1):
        link.device.set_hand_target(centre + np.asarray(offset) * k / steps)
        wait_virtual(link, 0.01)


def test_a_device_fault_stops_the_robot_shows_by_name_and_clears_to_continue(running):
    session, dev, link = running
    _move_hand(link, [0.004, 0.0, 0.0])
    wait_virtual(link, 0.2)
    assert session.snapshot().halted is None
    link.device.inject("supply_sag", voltage=5.0)  # below supply_min: supply_undervoltage, bridges off
    wait_for(lambda: session.snapshot().device_state == "fault", link)
    wait_virtual(link, 0.05)
    snap = session.snapshot()
    assert link.device.status().state_name == "fault"  # ground truth
    assert "supply_undervoltage" in snap.faults and snap.halted == "fault"
    assert np.all(snap.device_force == 0.0)
    q_fault = session.q.copy()
    # the hand goes on moving: the robot does not follow, and nothing is commanded
    _move_hand(link, [-0.01, 0.01, 0.0])
    wait_virtual(link, 0.2)
    assert np.array_equal(session.q, q_fault), "a faulted device still drove the robot"
    assert np.all(session.snapshot().device_force == 0.0)
    assert np.abs(np.asarray(link.device.truth().current)).max() < 0.01
    # the cause still there: resume refuses and says which fault and what to do
    with pytest.raises(Exception, match="supply_undervoltage.*power supply"):
        session.resume()
    # cause gone: clear and continue; the robot continues from where it stopped
    link.device.inject("clear")
    session.resume()
    wait_virtual(link, 0.1)
    assert dev.device_state == "forces_enabled" and session.snapshot().halted is None
    assert np.linalg.norm(session.q - q_fault) < 1e-3, "the robot jumped on resume"
    q_resumed = session.q.copy()
    _move_hand(link, [0.01, 0.0, 0.0])
    wait_virtual(link, 0.3)
    assert np.linalg.norm(session.q - q_resumed) > 1e-3, "the robot does not follow after resume"


def test_an_exception_in_the_tick_turns_the_forces_off_and_the_session_can_resume(running):
    session, dev, link = running
    real_tick = session.tick

    def broken(*a, **k):
        raise RuntimeError("injected into the tick")

    session.tick = broken
    wait_for(lambda: session.snapshot().halted is not None, link)
    snap = session.snapshot()
    assert snap.halted.startswith("error") and "injected into the tick" in session.error
    # the keepalive thread (not the reader) turns the forces off: the device leaves
    # forces_enabled, no motor current (ground truth); the listener is still there
    wait_for(lambda: link.device.status().state_name != "forces_enabled", link, seconds=1.0)
    ramp = wait_for(lambda: np.abs(np.asarray(link.device.truth().current)).max() < 0.01, link, seconds=0.1)
    print(f"forces off, currents < 10 mA {ramp * 1e3:.0f} ms (virtual) after the device left forces_enabled")
    assert session._on_state in dev._listeners
    session.tick = real_tick
    session.resume()
    wait_virtual(link, 0.1)
    assert dev.device_state == "forces_enabled" and session.snapshot().halted is None and session.error is None


def test_an_exception_in_the_keepalive_stops_the_session_safely_and_the_thread_lives_on(running):
    session, dev, link = running
    calls = []

    def broken(period):
        calls.append(period)
        raise RuntimeError("injected into the keepalive")

    session._keepalive_step = broken
    deadline = time.monotonic() + 30
    while session.halted is None and time.monotonic() < deadline:
        wait_virtual(link, 0.01)
    assert session.halted is not None and "injected into the keepalive" in session.halted
    n = len(calls)
    wait_virtual(link, 0.05)
    time.sleep(0.05)
    assert len(calls) > n and session._keepalive.is_alive(), "the keepalive thread died"


def test_an_exception_in_the_device_less_loop_halts_it_and_the_loop_lives_on():
    from cinegen.teleop.session import HandSample

    session = TeleopSession(ArmRobot(), None, settings=TeleopSettings(link=3, actuator_load=False))
    n = []

    def source():
        n.append(1)
        if len(n) == 50:
            raise RuntimeError("injected into the source")
        return HandSample(np.array([0.0, 0.0, -0.15]))

    session.set_source(source)
    session.start()
    try:
        deadline = time.monotonic() + 30
        while session.halted is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert "injected into the source" in session.halted
        assert session._pacer._thread.is_alive()
        session.resume()
        k = len(n)
        deadline = time.monotonic() + 30
        while len(n) < k + 20 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert len(n) >= k + 20 and session.halted is None
    finally:
        session.stop()


def test_every_fault_of_the_dbc_has_advice_for_the_operator():
    from cinegen.device.faults import ADVICE, describe
    from cinegen.device.state import FAULT_NAMES

    assert set(ADVICE) == set(FAULT_NAMES)
    assert describe(["overforce", "workspace_limit"]).count(":") >= 2


def test_a_paced_loop_whose_body_raises_counts_it_and_keeps_its_schedule():
    from cinegen.pacing import PacedLoop

    now = [0.0]
    ticks = []

    def body():
        ticks.append(now[0])
        if len(ticks) % 10 == 0:
            raise ValueError("injected")

    def sleep(dt):
        now[0] += dt

    loop = PacedLoop(body, 1e-3, clock=lambda: now[0], sleep=sleep)
    sleep_orig = loop.sleep
    loop.sleep = lambda dt: (sleep_orig(dt), len(ticks) >= 100 and loop.stop())
    loop.run_here()
    assert len(ticks) == 100 and loop.errors == 10 and "injected" in loop.last_error
    assert np.allclose(np.diff(ticks), 1e-3)  # the failures did not shift the schedule


def test_cinegen_teleop_with_a_fault_exits_non_zero_and_its_last_line_says_why():
    code = ("import sys; from cinegen.cli import main; sys.exit(main(['teleop', 'raff/examples/manipulator_5dof.raff', "
            "'--device', 'sim:?hand=circle&transport=serial&fault=supply_sag:voltage=5@6', '--duration', '5']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=240)
    lines = proc.stdout.strip().splitlines()
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert lines[-1].startswith("cinegen teleop: the device ended in fault: supply_undervoltage"), lines[-1]
    assert "power supply" in lines[-1]
    # the status line shows the state, the fault and the applied force beside the command
    faulted = [l for l in lines if l.startswith("FAULT")]
    assert faulted and "supply_undervoltage" in faulted[-1] and "applied" in faulted[-1] and "Hz gap" in faulted[-1]
    assert "Traceback" not in proc.stderr


def test_stop_turns_the_forces_off_while_the_keepalive_still_holds_the_link(running):
    """A loaded machine left >50 ms between the keepalive's end and the forces-off command
    when stop() joined the keepalive first: the device then latched heartbeat_timeout and
    the next session found it in fault. The forces go off while the keepalive still runs,
    with a zero command to repeat; the device ends ready, not in fault (ground truth)."""
    session, dev, link = running
    seen = []
    real = dev.disable_forces

    def disable():
        ka = session._keepalive
        seen.append((ka is not None and ka.is_alive() and session._running, session._last_out))
        real()

    dev.disable_forces = disable
    session.stop()
    assert len(seen) == 1
    alive, last = seen[0]
    assert alive, "the keepalive had stopped before the forces were off"
    assert not np.any(last[0]) and not np.any(last[1])
    wait_virtual(link, 0.1)
    assert link.device.status().state_name == "ready"
