"""Feed the UI from a teleop session, and let the operator's hand be a gizmo.

    app = UiApp("robot.raff").start()
    bridge = TeleopBridge(app, session, hand=sim.set_hand_target).start()

- every scene frame (and at once when the device's state changes, e.g. into a fault:
  a listener on a device in this process wakes the bridge; a session in a process of its
  own answers `wait_for_change` at the change) the bridge copies
  `session.snapshot().to_ui_frame()` into `app.feed(...)`: the robot shows the session's configuration, the reaction-force arrow,
  contacts, sigma_min and the device twin with its force;
- the hand gizmo sits on the twin (device frame); moving it calls `hand(position)`
  (e.g. `SimDevice.set_hand_target`, so the simulated device is pulled there and the
  robot follows through the real device -> mapping -> solver path), or, with
  `hand=None` and a session without device, sets the session's hand source directly;
- while a session feeds it the UI's own tracking loop is paused (one solver in charge);
- the page's device banner (`cinegen.ui.device_panel`) shows the device's state, faults,
  applied and commanded force from every snapshot at once, the link health from
  `status()` (a callable returning `Demo.status()`'s dict) a few times a second, and its
  "Clear fault and continue" button calls `session.resume()`;
- the bridge's own loop is supervised (`SupervisedThread`): an exception is shown in the
  page and the loop goes on; a session that stopped by itself (its process gone, its
  loop failed) is shown too.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np
import pinocchio as pin

from cinegen.ui.app import UiApp
from cinegen.ui.device_panel import DeviceReport
from cinegen.ui.supervisor import SupervisedThread


class TeleopBridge:
    def __init__(self, app: UiApp, session, hand: Callable[[np.ndarray], None] | None = None,
                 rate: float = 60.0, hand_start=(0.0, 0.0, -0.17), status: Callable[[], dict] | None = None,
                 status_rate: float = 4.0, source: str = "sim"):
        self.app, self.session, self.rate = app, session, rate
        self._status_fn, self._status_period, self.source = status, 1.0 / status_rate, source
        self._link: dict = {}
        self._next_status = 0.0
        self._hand_fn = hand
        self.hand_position = np.asarray(hand_start, float).copy()
        self._stop = threading.Event()
        self._wake = threading.Event()  # set by the device's reader thread on a state change
        self._device_state: str | None = None
        self._pumped_state: str | None = None  # the device state of the last snapshot shown
        self._thread: SupervisedThread | None = None
        self.frames = 0
        app.device_panel.on_resume = self.resume if hasattr(session, "resume") else None
        app.add_hand_gizmo(self._on_hand, pin.SE3(np.eye(3), self.hand_position.copy()))
        if hand is None and getattr(session, "device", None) is None and hasattr(session, "set_source"):
            # a device-less session in this process: the gizmo is its hand
            from cinegen.teleop.session import HandSample

            session.set_source(lambda: HandSample(self.hand_position.copy()))

    def _on_hand(self, pose: pin.SE3) -> None:
        self.hand_position = np.asarray(pose.translation, float).copy()
        if self._hand_fn is not None:
            self._hand_fn(self.hand_position.copy())

    def start(self) -> "TeleopBridge":
        self.app.teleop_view.loop.pause(True)
        device = getattr(self.session, "device", None)
        if device is not None and hasattr(device, "add_listener"):
            device.add_listener(self._on_device_state)
        self._thread = SupervisedThread("ui-teleop-bridge", self._run, self._stop, self.app.report_failure).start()
        return self

    def resume(self) -> None:
        """The page's "Clear fault and continue"."""
        self.session.resume()
        self.app.report_failure("teleop session", None)

    def _on_device_state(self, state) -> None:
        """In the device's reader thread (the haptic path): only notice a change of state."""
        if state.state != self._device_state:
            self._device_state = state.state
            self._wake.set()

    def stop(self) -> None:
        device = getattr(self.session, "device", None)
        if device is not None and hasattr(device, "remove_listener"):
            device.remove_listener(self._on_device_state)
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        self.app.teleop_view.loop.pause(False)

    def pump(self) -> bool:
        """Copy the session's latest state into the UI once; False when there is none yet."""
        snap = self.session.snapshot()
        if snap is None:
            # stopped by an error before its first tick: no snapshot to carry the reason
            self._report_halted(getattr(self.session, "halted", None))
            self._check_alive()
            return False
        self._pumped_state = snap.device_state
        frame = snap.to_ui_frame()
        if frame.device is not None:
            frame.device.source = self.source
            if self.app.hand is not None:
                self.app.hand.follow(frame.device.platform_position)  # a released hand goes with the device
        self.app.feed(frame)
        self.frames += 1
        now = time.monotonic()
        if self._status_fn is not None and now >= self._next_status:
            self._next_status = now + self._status_period
            stats = (self._status_fn() or {}).get("stats") or {}
            self._link = {"rate_hz": stats.get("rate_hz"), "gap_ms": 1e3 * stats.get("arrival_gap_max_s", 0.0),
                          "send_gap_ms": 1e3 * stats.get("send_gap_max_s", 0.0),
                          "refresh_deferred": int(stats.get("refresh_deferred", 0))} if stats else {}
        self.app.device_panel.show(DeviceReport(
            state=snap.device_state, faults=tuple(snap.faults), halted=snap.halted, commanded=snap.device_force,
            applied=snap.applied_force, source=self.source, **self._link))
        self._report_halted(snap.halted)
        return True

    def _report_halted(self, halted: str | None) -> None:
        """A session stopped by an error (not by a device fault, which the banner shows)."""
        if halted is not None and halted != "fault":
            self.app.report_failure("teleop session", halted)

    def _check_alive(self) -> None:
        """A session in a process of its own that is gone: the page must say so (the
        device's heartbeat timeout has turned its forces off)."""
        worker = getattr(self.session, "_worker", None)
        if worker is not None and not worker.is_alive() and getattr(self.session, "final_status", None) is None:
            self.app.report_failure("teleop process", f"stopped (exit code {worker.process.returncode}); "
                                    "the device turned its forces off (heartbeat timeout)")

    def _run(self) -> None:
        period = 1.0 / self.rate
        # a session in a process of its own (TeleopProcess) cannot set our event: it holds
        # the snapshot request until its device's state changes, or a frame has passed
        wait_in_session = getattr(self.session, "wait_for_change", None)
        while not self._stop.is_set():
            shown = self._pumped_state
            self.pump()
            if wait_in_session is not None and self._pumped_state is not None:
                if self._pumped_state == shown:  # (a change just shown: look again at once)
                    wait_in_session(self._pumped_state, period)
                continue
            if self._wake.wait(period):
                self._wake.clear()
                # the session's own listener (its fault gate) may run after ours: its
                # snapshot catches up within a device tick or two
                for _ in range(20):
                    if self.pump() and self._pumped_state == self._device_state:
                        break
                    time.sleep(0.001)
