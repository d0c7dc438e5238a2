"""The stall trace (cinegen.stalls): when the arming thread does not come back within
`after`, every thread's stack is in the file, the stalling one included; while it comes
back in time, nothing is written; a teleop session arms it from its keepalive."""

from __future__ import annotations

import sys
import time

import pytest

from cinegen.stalls import ENV, StallTrace


def hold_the_interpreter(seconds: float) -> None:
    """Run Python without letting any other thread in (the GIL switch interval is raised
    past `seconds`), as a C call that does not release the lock would."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(10.0)
    try:
        t_end = time.perf_counter() + seconds
        while time.perf_counter() < t_end:
            pass
    finally:
        sys.setswitchinterval(old)


def test_a_stall_longer_than_after_writes_every_threads_stack_with_the_staller_in_it(tmp_path):
    path = tmp_path / "stalls.txt"
    trace = StallTrace(path, after=0.05, what="the test")
    trace.arm()
    hold_the_interpreter(0.3)  # 6x `after`: the watchdog (C, no lock) fires during it
    trace.close()
    text = path.read_text()
    assert text.startswith("--- the test: pid ") and "stall trace after 50 ms" in text
    assert "Timeout (0:00:00.050000)!" in text
    assert "hold_the_interpreter" in text  # the thread that held the lock, named by its frame


def test_a_thread_that_comes_back_within_after_leaves_only_the_header(tmp_path):
    path = tmp_path / "stalls.txt"
    trace = StallTrace(path, after=1.0)
    for _ in range(10):  # 0.5 s in all, re-armed every 50 ms: never 1 s without an arm
        trace.arm()
        time.sleep(0.05)
    trace.close()
    time.sleep(1.2)  # a watchdog left armed by close() would fire now
    assert path.read_text().count("\n") == 1 and trace.arms == 10


def test_from_env_is_off_unset_and_a_path_it_cannot_write_is_a_warning_not_an_error(tmp_path, monkeypatch, caplog):
    monkeypatch.delenv(ENV, raising=False)
    assert StallTrace.from_env() is None
    monkeypatch.setenv(ENV, str(tmp_path))  # a directory: not a file to append to
    assert StallTrace.from_env() is None
    assert f"{ENV}={tmp_path}: cannot write the stall trace there" in caplog.text
    with pytest.raises(ValueError, match="after must be > 0 s"):
        StallTrace(tmp_path / "x.txt", after=0.0)


@pytest.mark.needs_sim
def test_a_teleop_session_arms_it_from_its_keepalive_so_a_stalled_loop_is_traced(tmp_path, monkeypatch):
    from cinegen.device import Device
    from cinegen.teleop import TeleopSession, TeleopSettings
    from cinegen.teleop.testing import ArmRobot

    path = tmp_path / "stalls.txt"
    monkeypatch.setenv(ENV, str(path))
    dev = Device.open("sim:?transport=serial&hand=hold&clock=virtual")
    try:
        dev.calibrate()
        session = TeleopSession(ArmRobot(), dev, settings=TeleopSettings(actuator_load=False))
        session.start()
        try:
            time.sleep(0.2)
            assert path.read_text().startswith("--- cinegen teleop session: pid ")  # armed, nothing to trace yet
            hold_the_interpreter(0.3)
        finally:
            session.stop()
    finally:
        dev.close()
    text = path.read_text()
    assert "Timeout (0:00:00.040000)!" in text and "hold_the_interpreter" in text
    assert "_run_keepalive" in text  # the keepalive, waiting for the lock, is in the dump too
