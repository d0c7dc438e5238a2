"""`cinegen ui --follow`: a read-only viewer of a robot endpoint. The bridge draws what the
robot publishes (its q, its sensor's force at its tool) and says who controls it; it puts
nothing on the command keys. Without a network: a RemoteRobot on the in-memory session."""

from __future__ import annotations

import numpy as np
import pytest

from cinegen.teleop.net import wire
from cinegen.teleop.net.fake_zenoh import FakeSession, Sample
from cinegen.teleop.net.remote import RemoteRobot
from cinegen.teleop.robot_side import RobotState, RobotStatus
from cinegen.ui.follow import FollowBridge, banner


class _Html:
    def __init__(self, content):
        self.content = content


class _App:
    """What the bridge uses of UiApp: the GUI's html element, feed(), the paused loop."""

    def __init__(self):
        self.frames = []
        self.paused = None
        app = self
        self.server = type("S", (), {"gui": type("G", (), {"add_html": staticmethod(lambda c, order: _Html(c))})()})()
        self.teleop_view = type("V", (), {"loop": type("L", (), {"pause": lambda _s, p: setattr(app, "paused", p)})()})()

    def feed(self, frame):
        self.frames.append(frame)

    def report_failure(self, where, text):
        raise AssertionError(f"{where}: {text}")


def _publish(fake, t, q, wrench, status, reason="", controller="alice@1f"):
    keys = wire.Keys("puma")
    st = RobotState(t=t, command_seq=3, q=q, tool=np.r_[0.4, 0.1, 0.5, 0, 0, 0, 1.0], dq=np.zeros(q.size),
                    wrench=wrench, status=status, reason=reason)
    for part, msg in wire.encode_state(st, "puma", values={"controller": controller}).items():
        fake.callbacks[getattr(keys, f"state_{part}")](Sample(msg))


def test_the_viewer_draws_the_published_q_and_force_says_who_controls_and_commands_nothing():
    fake, app = FakeSession(), _App()
    remote = RemoteRobot(fake, "puma", nq=6, operator="viewer-1")
    bridge = FollowBridge(app, remote, "tcp/127.0.0.1:7447")
    assert not bridge.pump() and bridge.kind == "waiting" and "no state from the robot yet" in bridge.banner.content
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    _publish(fake, 1.0, q, np.array([1.0, -2.0, 3.0, 0.1, 0.2, 0.3]), RobotStatus.TRACKING)
    assert bridge.pump()
    frame = app.frames[-1]
    assert frame.q.tolist() == q.tolist() and frame.t == 1.0
    assert frame.force.tolist() == [1.0, -2.0, 3.0] and frame.force_point.tolist() == [0.4, 0.1, 0.5]
    assert bridge.kind == "tracking" and "controlled by alice@1f" in bridge.banner.content
    _publish(fake, 1.004, q, np.zeros(6), RobotStatus.HOLDING, reason="operator alice@1f handed control back",
             controller="")
    assert bridge.pump() and bridge.kind == "holding"
    assert "nobody controls it" in bridge.banner.content and "handed control back" in bridge.banner.content
    remote.close()  # a viewer's close hands nothing back: it never commanded
    assert fake.puts == []


def test_the_banner_escapes_what_the_robot_says_and_is_red_in_fault():
    st = RobotState(t=0.0, command_seq=0, q=np.zeros(1), tool=np.zeros(7), status=RobotStatus.FAULT,
                    reason="<script>x</script>")
    from cinegen.ui.device_panel import RED

    kind, text = banner("puma", "tcp/127.0.0.1:7447", st, "<b>", 249.6)
    assert kind == "fault" and f"background:{RED}" in text and "<script>" not in text and "&lt;script&gt;" in text
    assert "controlled by &lt;b&gt;" in text and "250 states/s" in text and "data-follow='fault'" in text


@pytest.mark.parametrize("argv, says", [
    (["--follow", "127.0.0.1:7447"], "not a Zenoh endpoint"),
    (["--user", "alice"], "go with --follow"),
    (["--follow", "tcp/127.0.0.1:7447", "--user", "alice"], "--user and --password-file go together"),
])
def test_bad_follow_settings_are_one_line_and_nothing_is_served(argv, says, capsys):
    from cinegen.cli import main
    from cinegen import raff

    assert main(["ui", str(raff.example("industrial_6r")), "--no-watch", *argv]) == 1
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
