"""`cinegen teleop`: bad input, a recorded run on the simulator, export, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time

import can
import numpy as np
import pytest

from cinegen.cli import main
from cinegen.protocol import codec
from cinegen.teleop.recording import load_task

pytestmark = pytest.mark.timing


def test_bad_input_is_one_clear_line_and_exit_1(tmp_path, capsys):
    assert main(["teleop", str(tmp_path / "missing.raff")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("cinegen teleop: error:") and "missing.raff" in err and "Traceback" not in err
    (tmp_path / "m.json").write_text('{"scale": -2}')
    from cinegen import raff

    (tmp_path / "m.json").write_text('{"mapping": {"scale": -2}}')
    assert main(["teleop", raff.example("ur5"), "--settings", str(tmp_path / "m.json")]) == 1
    assert "scale must be > 0" in capsys.readouterr().err
    assert main(["teleop", "--replay", str(tmp_path / "none.csv")]) == 1


@pytest.mark.needs_sim
def test_recorded_teleop_run_on_the_sim_then_export(tmp_path, capsys):
    from cinegen import raff

    task, bus = tmp_path / "task.csv", tmp_path / "bus.log"
    rc = main(["teleop", raff.example("ur5"), "--device", "sim:?transport=serial&hand=circle&clock=virtual",
               "--duration", "1.5", "--record", str(task), "--bus-log", str(bus)])
    assert rc == 0
    rec = load_task(task)
    assert rec.q.shape[1] == 6 and len(rec.t) > 100 and np.all(np.diff(rec.t) >= 0)
    assert np.ptp(rec.q, axis=0).max() > 1e-3  # the circling hand moved the robot
    msgs = list(can.LogReader(str(bus)))
    names = {codec.decode(m.arbitration_id, bytes(m.data)).name for m in msgs}
    assert {"dev_state_fd", "host_wrench_fd", "host_heartbeat", "host_mode_cmd"} <= names
    out = tmp_path / "robot.csv"
    assert main(["teleop", "--replay", str(task), "--export", str(out), "--rate", "125"]) == 0
    exported = load_task(out)
    assert np.allclose(np.diff(exported.t), 1 / 125)
    assert np.allclose(exported.q[-1], rec.at(exported.t[-1]))


@pytest.mark.needs_sim
def test_ctrl_c_turns_forces_off_and_closes_the_port():
    from cinegen import raff
    from cinegen.sim import TruthClient

    sim = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "sim", "--json", "--no-pty", "--hand", "hold", "--speed", "0.5"],
                           stdout=subprocess.PIPE, text=True)
    tele = None
    try:
        info = json.loads(sim.stdout.readline())
        truth = TruthClient(info["truth"])
        tele = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "teleop", raff.example("ur5"), "--device", info["serial_socket"]],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = tele.stdout.readline()
        assert line.startswith("teleoperating"), line + tele.stderr.read()
        deadline = time.monotonic() + 20
        while truth.status()["state_name"] != "forces_enabled" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert truth.status()["state_name"] == "forces_enabled"
        tele.send_signal(signal.SIGINT)
        assert tele.wait(20) == 0
        st = truth.status()
        # forces off by command (idle), not by the heartbeat timeout
        assert st["state_name"] == "ready" and "heartbeat_timeout" not in st["fault_names"]
        assert np.allclose(st["force_cmd"], 0.0, atol=1e-6)
    finally:
        if tele is not None and tele.poll() is None:
            tele.kill()
        sim.terminate()
        sim.wait(5)


def test_duration_is_counted_on_the_device_clock_and_survives_its_wrap():
    """--duration counts the device's seconds (a virtual-clock simulator or a late reader
    is not the run's length), the wall clock only while no state came."""
    from types import SimpleNamespace

    from cinegen.device import DeviceError
    from cinegen.teleop.cli import DeviceClock

    class Fake:
        now = None

        @property
        def state(self):
            if self.now is None:
                raise DeviceError("no state received yet")
            return SimpleNamespace(device_time=self.now)

    dev = Fake()
    clock = DeviceClock(dev)
    time.sleep(0.02)
    assert clock() >= 0.02  # silent: the wall clock
    dev.now = 4294.0  # the first state, just before the 32-bit microsecond wrap
    assert clock() == 0.0
    dev.now = 0.5  # 1.467296 s of device time later, across the wrap
    assert clock() == pytest.approx(4294.967296 - 4294.0 + 0.5, abs=1e-9)
    dev.now = 4294.0 + 1e-6
    assert clock() == pytest.approx(1e-6, abs=1e-9)


def test_a_heartbeat_timeout_at_the_end_says_how_long_this_host_was_silent():
    """The operator learns whether the host stalled (its own longest silence past the
    50 ms timeout) or its frames were lost on the way (a short silence)."""
    from cinegen.teleop.process import session_outcome

    line = session_outcome({"device_state": "fault", "faults": ["heartbeat_timeout"], "silence_before_fault_s": 0.0623})
    assert line.startswith("the device ended in fault") and "longest silence before it: 62.3 ms" in line, line
    other = session_outcome({"device_state": "fault", "faults": ["overforce"], "silence_before_fault_s": 0.0623})
    assert "longest silence" not in other, other


def test_a_snapshot_asked_while_the_teleop_process_stops_is_none_not_an_error():
    """The UI's bridge asks for snapshots while the demo stops the teleop process: a request
    queued behind "stop" reaches a child that has gone (a broken pipe, logged with a
    traceback at Ctrl-C in a fresh-clone run); once stopping, there is no snapshot."""
    from cinegen.errors import CinegenError
    from cinegen.teleop.process import TeleopProcess

    seen = []

    class _Gone:
        def is_alive(self):
            return True  # exiting, not reaped yet

        def request(self, op, *args, **kw):
            if op == "stop":
                seen.append(tp.snapshot())  # the bridge's request, just after "stop" was answered
                return {"device_state": "ready"}
            raise CinegenError("the teleop process is gone ([Errno 32] Broken pipe)")

        def close(self):
            pass

    tp = object.__new__(TeleopProcess)  # no child: the worker above stands in for it
    tp._worker, tp.final_status, tp._stopping = _Gone(), None, False
    tp.stop()
    assert seen == [None] and tp.snapshot() is None and tp.final_status == {"device_state": "ready"}
