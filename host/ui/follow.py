"""`cinegen ui ROBOT.raff --follow ENDPOINT`: a read-only viewer of a robot endpoint.

Any number of viewers, on any machine with viewer access, follow one `cinegen robot`: the
robot drawn in the configuration it publishes, its wrist sensor's force as the arrow at
its tool, and a banner saying what the robot does and which operator controls it. A
viewer puts nothing on the command keys (an access file's viewers may not), so it
cannot disturb the operator; its own tracking loop stays paused, the gizmo moves nothing.

    bridge = FollowBridge(app, remote, "tcp/10.0.0.2:7447").start()   # remote: a RemoteRobot
    ...
    bridge.stop()
"""

from __future__ import annotations

import html
import threading
import time

import numpy as np

from cinegen.ui.device_panel import GREEN, GREY, RED, banner_html
from cinegen.ui.supervisor import SupervisedThread
from cinegen.ui.twin import TeleopFrame


def banner(robot: str, endpoint: str, state, controller: str | None, rate_hz: float | None) -> tuple[str, str]:
    """(data-follow state, HTML) of the viewer's banner: `state` a RobotState or None
    (no state yet), `controller` from the robot's status ("" nobody, None unknown)."""
    where = f"{html.escape(robot)} at {html.escape(endpoint)}"
    if state is None:
        kind, colour, lines = "waiting", GREY, [f"<b>following {where}</b> (read-only)", "no state from the robot yet"]
    else:
        kind = state.status.value
        colour = GREEN if kind == "tracking" else RED if kind == "fault" else GREY
        what = kind + (f": {html.escape(state.reason)}" if state.reason else "")
        who = ("nobody controls it" if controller == "" else "controller unknown" if controller is None
               else f"controlled by {html.escape(controller)}")
        lines = [f"<b>following {where}</b> (read-only)", f"robot {what}", who]
        if rate_hz is not None:
            lines.append(f"{rate_hz:.0f} states/s")
    return kind, banner_html("data-follow", kind, colour, lines)


class FollowBridge:
    """Copies a RemoteRobot's newest state into the UI at the scene rate (`pump`)."""

    def __init__(self, app, remote, endpoint: str, rate: float = 60.0):
        self.app, self.remote, self.endpoint, self.rate = app, remote, endpoint, rate
        self.banner = app.server.gui.add_html(banner(remote.keys.robot, endpoint, None, None, None)[1], order=-1001)
        self.kind = "waiting"
        self.frames = 0
        self._rate = (0, time.monotonic(), None)  # (states, when, rate_hz) for the banner's rate
        self._stop = threading.Event()
        self._thread: SupervisedThread | None = None

    def pump(self) -> bool:
        """Show the newest state once; False while the robot has sent none."""
        remote = self.remote
        st = remote.state()
        status = remote.status
        controller = status.values.get("controller") if status is not None else None
        if st.t != st.t:  # NaN: nothing assembled yet
            self._show(None, controller)
            return False
        force = None if st.wrench is None else np.asarray(st.wrench[:3], float)
        self.app.feed(TeleopFrame(t=st.t, q=np.asarray(st.q, float), force_point=np.asarray(st.tool[:3], float),
                                  force=force))
        self.frames += 1
        self._show(st, controller)
        return True

    def _show(self, st, controller) -> None:
        n0, t0, rate = self._rate
        now, n = time.monotonic(), self.remote.states
        if now - t0 >= 1.0:
            self._rate = (n, now, (n - n0) / (now - t0))
        self.kind, text = banner(self.remote.keys.robot, self.endpoint, st, controller, self._rate[2])
        if self.banner.content != text:
            self.banner.content = text

    def start(self) -> "FollowBridge":
        self.app.teleop_view.loop.pause(True)  # the robot endpoint's controller is the one in charge
        self._thread = SupervisedThread("ui-follow", self._run, self._stop, self.app.report_failure).start()
        return self

    def _run(self) -> None:
        period = 1.0 / self.rate
        while not self._stop.wait(period):
            self.pump()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        self.app.teleop_view.loop.pause(False)
