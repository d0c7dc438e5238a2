"""The teleop loop in a process of its own, next to a web interface.

In the web server's process the 1 kHz loop shares one interpreter lock with viser (its
scene thread, websocket serialisation, callbacks) and, on a small machine, the cores
with a browser: measured with `make demo` on 2 cores, a headless page connected and the
hand moving, the loop ran at ~230-490 Hz and the host fell silent for 130-850 ms, so the
firmware dropped the forces (docs/ui.md, bench-ui rows E). Here the device client and the
session run in a child whose threads do nothing else, SCHED_FIFO when the OS allows it
(the threads the device client starts inherit it), and the web process only asks for a
snapshot at its frame rate.

    teleop = TeleopProcess("cell.raff", "arm", "socket://127.0.0.1:5000", settings)
    teleop.prepare()            # calibrate, wait for a still handle: its position
    teleop.start()              # forces on, the loop runs in the child
    teleop.snapshot()           # TeleopSnapshot, as TeleopSession.snapshot()
    teleop.wait_for_change("forces_enabled", 1 / 60)   # True at once when the device's state
                                # changes (e.g. into a fault), False after the timeout
    teleop.status()             # device state, faults, link statistics (largest send gap)
    teleop.stop()               # forces off, device closed, child gone
"""

from __future__ import annotations

import logging
import sys
import threading
import time

import numpy as np

from cinegen import worker
from cinegen.errors import CinegenError
from cinegen.pacing import DEFAULT_PRIORITY, make_realtime

log = logging.getLogger(__name__)


def prepare_handle(dev, timeout: float = 3.0) -> np.ndarray:
    """Homing (unless the device is homed already: it homes only in its dock), then the
    handle lifted off its dock and still: where it is (the mapping anchors at the first
    sample, so a UI's hand gizmo goes there)."""
    if dev.device_state in ("boot", "idle"):
        dev.calibrate()
    time.sleep(0.3)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and np.linalg.norm(dev.state.velocity) > 2e-3:
        time.sleep(0.05)
    return dev.get_position().copy()


def device_status(dev, session=None, stats: bool = True) -> dict:
    """{"device_state", "faults", "stats" (the client's link statistics; not computed with
    stats=False), "halted" (why the session does not drive the robot, None while it does),
    "error" (what stopped its loop), "silence_before_fault_s"}."""
    # the device's fault report names what is active now; a latched fault whose cause has
    # gone (a heartbeat timeout once the host is back) is named by what the session saw
    faults = list(dict.fromkeys(list(dev.faults.names) + list(getattr(session, "fault_names", ()))))
    return {"device_state": dev.device_state, "faults": faults, "stats": dev.stats.summary() if stats else None,
            "halted": getattr(session, "halted", None), "error": getattr(session, "error", None),
            "silence_before_fault_s": getattr(session, "silence_before_fault", None)}


def session_outcome(status: dict) -> str | None:
    """One line for a session that ended badly ({"device_state", "faults", "halted", "error"})."""
    from cinegen.device.faults import describe

    if status.get("error"):
        return f"the teleop loop failed ({status['error']}); forces were turned off"
    if status.get("device_state") == "fault" or status.get("halted") == "fault":
        names = status.get("faults") or []
        line = f"the device ended in fault: {describe(names) or 'no fault named'}"
        gap = status.get("silence_before_fault_s")
        if "heartbeat_timeout" in names and gap is not None:
            # whether this host was silent (its own stall) or its frames did not arrive (the link)
            line += f" (this host's longest silence before it: {gap * 1e3:.1f} ms)"
        return line
    return None


class TeleopProcess:
    """Parent side: the child's TeleopSession, by request (a `TeleopSession`-like surface
    for what a UI needs: snapshot, stop)."""

    def __init__(self, robot_file, robot_id: str, device_url: str, settings=None,
                 realtime: int | None = DEFAULT_PRIORITY, cpu: int | None = None, timeout: float = 60.0):
        self._worker = worker.Worker("cinegen.teleop.process", [], "teleop", timeout)
        self.final_status: dict | None = None
        self._stopping = False
        try:
            self._worker.request("open", str(robot_file), robot_id, device_url, settings, realtime, cpu)
        except BaseException:
            self._worker.close(("stop",))  # nothing left behind: no child, no socket folder
            raise

    def prepare(self, settle_timeout: float = 3.0) -> np.ndarray:
        """Calibrate the device (its homing), wait until the handle is still: its position."""
        return np.asarray(self._worker.request("prepare", settle_timeout), float)

    def start(self) -> None:
        self._worker.request("start")

    def snapshot(self):
        """The session's latest TeleopSnapshot; None once stopped."""
        return self._unless_stopped(None, "snapshot")

    def wait_for_change(self, seen: str | None, timeout: float) -> bool:
        """Block until the session's snapshot shows a device state other than `seen` (True)
        or `timeout` s pass (False): a UI polling at its frame rate learns of a fault as it
        happens, not up to a frame later. Other requests wait behind it (one at a time)."""
        return bool(self._unless_stopped(False, "wait_change", seen, float(timeout)))

    def status(self) -> dict:
        """{"device_state", "faults", "stats" (the client's link statistics), "loop" (the
        session's tick meter: `RateMeter.summary()`), "scheduling"}; once stopped, the
        child's last status."""
        return self._unless_stopped(None, "status") or dict(self.final_status or {})

    def _unless_stopped(self, stopped, *msg):
        """A UI's request: once the child is stopping or gone, `stopped` instead of an
        error (a frame that asks while the forces go off, or that was queued behind "stop",
        finds the child gone: the demo's Ctrl-C showed a traceback for it)."""
        if self._stopping or not self._worker.is_alive():
            return stopped
        try:
            return self._worker.request(*msg)
        except CinegenError:
            if self._worker.is_alive() and not self._stopping:
                raise
            return stopped

    def clear_stats(self) -> None:
        """Start a new window of the tick meter and of the largest send gap."""
        self._worker.request("clear_stats")

    def read_param(self, pid: int, vtype: str = "f32"):
        return self._worker.request("read_param", pid, vtype)

    def resume(self) -> None:
        """After a fault: `TeleopSession.resume` in the child (clear, home, forces on)."""
        self._worker.request("resume", timeout=15.0)

    def stop(self) -> None:
        """Forces off, then the device closed; the child's last status is kept. Idempotent."""
        self._stopping = True  # before the request: what waits behind it must not ask a gone child
        if self._worker.is_alive():
            try:
                self.final_status = self._worker.request("stop", timeout=10.0) or {}
            except Exception as exc:  # noqa: BLE001  (a dead child: the firmware's timeout holds)
                log.warning("teleop process: %s", exc)
                self.final_status = {}
        self._worker.close()


# --- the child -------------------------------------------------------------------------------
class _Child:
    def __init__(self):
        self.device = self.session = None
        self.scheduling = "normal"
        self._changed = threading.Condition()  # notified by the device's reader on a new state name
        self._device_state: str | None = None

    def handle(self, msg):
        op, args = msg[0], msg[1:]
        if op == "open":
            return self.open(*args)
        if op == "prepare":
            return prepare_handle(self.device, *args)
        if op == "start":
            # real time from here on, not for the setup: this thread (the keepalive the
            # session starts inherits it) and the device client's reader (the 1 kHz loop)
            self.scheduling = make_realtime(self._realtime, self._cpu, "teleop")
            make_realtime(self._realtime, self._cpu, "teleop device client", tid=self.device._thread.native_id)
            self.session.start()
            self.device.stats.clear_send_gap()  # from here on a silence would drop the forces
            return True
        if op == "snapshot":
            return self.session.snapshot()
        if op == "wait_change":
            return self.wait_change(*args)
        if op == "status":
            return self.status()
        if op == "clear_stats":
            self.session.meter.clear()
            self.device.stats.clear_send_gap()
            return True
        if op == "read_param":
            return self.device.read_param(*args)
        if op == "resume":
            return self.session.resume()
        if op == "stop":
            return worker.last(self.stop())
        raise ValueError(f"unknown request {op!r}")

    def open(self, robot_file, robot_id, url, settings, realtime, cpu):
        from cinegen import raff
        from cinegen.device import Device
        from cinegen.teleop.session import TeleopSession, TeleopSettings

        self._realtime, self._cpu = realtime, cpu
        world = raff.load(robot_file)
        self.device = Device.open(url, handshake_timeout=5.0)
        self.session = TeleopSession(world.robots[robot_id], self.device, obstacles=world.obstacles,
                                     settings=settings or TeleopSettings())
        self.device.add_listener(self._on_state)
        return True

    def _on_state(self, state) -> None:
        """In the device's reader thread (the haptic path): only a change of state name
        wakes a waiting request."""
        if state.state != self._device_state:
            with self._changed:
                self._device_state = state.state
                self._changed.notify_all()

    def wait_change(self, seen, timeout: float) -> bool:
        """Sleep (no interpreter lock held) until the device's state is not `seen`, then
        until the session's snapshot shows it: its tick runs after this listener, within
        a device tick or two."""
        with self._changed:
            if not self._changed.wait_for(lambda: self._device_state not in (None, seen), timeout):
                return False
        for _ in range(50):
            snap = self.session.snapshot() if self.session is not None else None
            if snap is not None and snap.device_state != seen:
                break
            time.sleep(0.0005)
        return True

    def status(self) -> dict:
        loop = self.session.meter.summary() if self.session is not None else None
        return {**device_status(self.device, self.session), "loop": loop, "scheduling": self.scheduling}

    def stop(self) -> dict:
        if self.session is not None:
            self.session.stop()  # forces off
        status = None
        if self.device is not None:
            time.sleep(0.05)  # the device's answer to forces-off arrives in its next state
            status = self.status()
            self.device.close()
        self.session = self.device = None
        return status


def main(argv=None) -> int:
    """The child: `python -m cinegen.teleop.process SOCKET`."""
    argv = sys.argv[1:] if argv is None else argv
    conn = worker.connect(argv[0])
    child = _Child()
    try:
        worker.serve(conn, child.handle)
    finally:
        child.stop()  # the parent is gone (or asked): forces off, device closed
        conn.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
