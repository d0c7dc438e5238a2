"""Feed the UI from a teleop session, and let the operator's hand be a gizmo.

    app = UiApp("robot.raff").start()
    bridge = TeleopBridge(app, session, hand=sim.set_hand_target).start()

- every scene frame the bridge copies `session.snapshot().to_ui_frame()` into
  `app.feed(...)`: the robot shows the session's configuration, the reaction-force arrow,
  contacts, sigma_min and the device twin with its force;
- the hand gizmo sits on the twin (device frame); moving it calls `hand(position)`
  (e.g. `SimDevice.set_hand_target`, so the simulated device is pulled there and the
  robot follows through the real device -> mapping -> solver path), or, with
  `hand=None` and a session without device, sets the session's hand source directly;
- while a session feeds it the UI's own tracking loop is paused (one solver in charge).
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import numpy as np
import pinocchio as pin

from cinegen.ui.app import UiApp


class TeleopBridge:
    def __init__(self, app: UiApp, session, hand: Callable[[np.ndarray], None] | None = None,
                 rate: float = 60.0, hand_start=(0.0, 0.0, -0.17)):
        self.app, self.session, self.rate = app, session, rate
        self._hand_fn = hand
        self.hand_position = np.asarray(hand_start, float).copy()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames = 0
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
        self._thread = threading.Thread(target=self._run, name="ui-teleop-bridge", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        self.app.teleop_view.loop.pause(False)

    def pump(self) -> bool:
        """Copy the session's latest state into the UI once; False when there is none yet."""
        snap = self.session.snapshot()
        if snap is None:
            return False
        self.app.feed(snap.to_ui_frame())
        self.frames += 1
        return True

    def _run(self) -> None:
        period = 1.0 / self.rate
        while not self._stop.is_set():
            self.pump()
            time.sleep(period)
