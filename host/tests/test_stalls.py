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


PAUSED = """
import json, sys, time
from cinegen.stalls import MachinePauses
with MachinePauses() as p:
    print("ready", flush=True)
    time.sleep(float(sys.argv[1]))
print(json.dumps({"pauses": p.pauses, "trustworthy": p.trustworthy}), flush=True)
"""


def test_a_stopped_process_is_a_machine_pause_of_the_length_it_was_stopped_for():
    """SIGSTOP stands in for a hypervisor descheduling the vCPU: to the watcher's thread
    both are the same, a wake-up that comes as late as the stop was long."""
    import json
    import os
    import signal
    import subprocess

    proc = subprocess.Popen([sys.executable, "-c", PAUSED, "1.5"], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGSTOP)
    time.sleep(0.2)
    os.kill(proc.pid, signal.SIGCONT)
    stopped = time.monotonic() - t0
    out = json.loads(proc.stdout.readline())
    proc.wait(timeout=30)
    long_ones = [length for _start, length, _steal in out["pauses"] if length >= 0.15]
    assert out["trustworthy"] and len(long_ones) == 1, out
    # at least the 0.2 s between the signals less the stop's delivery (the watcher may wake
    # once more after SIGSTOP is sent, before it takes hold: c30 saw 0.1992 s); at most what
    # the parent measured around them (a wider window: it may itself be preempted there)
    # plus the watcher's 1 ms sleep
    assert 0.2 - 2e-3 <= long_ones[0] <= stopped + 5e-3, (long_ones[0], stopped)


def test_a_heartbeat_loss_is_the_machines_only_during_a_real_time_pause_of_at_least_45_ms():
    import numpy as np

    from cinegen.stalls import MACHINE_PAUSE_S, MachinePauses

    p = MachinePauses()
    p.realtime = True
    p.pauses = [(10.0, MACHINE_PAUSE_S, 10)]  # exactly the bound: explains it
    loss = "the device ended in fault: heartbeat_timeout: ..."
    why = p.explain_heartbeat_loss(loss, 9.0, 11.0, what="`cinegen teleop`")
    assert why.startswith("this machine stopped running threads for 45 ms while `cinegen teleop` ran")
    assert "steal +10 ticks" in why
    assert p.explain_heartbeat_loss(loss, 10.05, 11.0) is None  # the pause ended before the window
    assert p.explain_heartbeat_loss("exit 1: some other failure", 9.0, 11.0) is None
    p.pauses = [(10.0, float(np.nextafter(MACHINE_PAUSE_S, 0.0)), 10)]  # one ulp short: the host's own
    assert p.explain_heartbeat_loss(loss, 9.0, 11.0) is None
    p.pauses, p.realtime = [(10.0, 0.2, 10)], False  # at normal priority a late wake-up proves nothing
    assert p.explain_heartbeat_loss(loss, 9.0, 11.0) is None
