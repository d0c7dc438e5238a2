"""`cinegen teleop` driving a remote robot: the operator's fade when the robot falls
silent, and the robot's own hold when the operator does.

Truths: the fade's closed form at its exact limits (a virtual clock); the simulated
device's own commanded force (its firmware's record, not the host's) against the fade's
envelope while a `cinegen robot` process is stopped (SIGSTOP: its connection stays up,
nothing comes, as with a hung robot or a cut link) and when it comes back; the robot's
own clock (its status values hold_at / silent_since) and its published tool pose for
the hold after the operator stops."""

from __future__ import annotations


import math
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from cinegen import raff
from cinegen.teleop.net.fade import FeedbackFade
from cinegen.teleop.net.fake_zenoh import FakeSession, Sample

pytestmark = pytest.mark.timing

ROBOT_FILE = raff.example("industrial_6r")
CINEGEN = [sys.executable, "-m", "cinegen.cli"]


# --- the fade on a virtual clock ---------------------------------------------------------------
def test_fade_holds_full_gain_up_to_the_silence_exactly_then_falls_to_zero_over_the_fade():
    f = FeedbackFade(silence=0.125, fade=0.25, gain=1.0, _fresh=True)
    assert f.update(1.0, 1.0) == 1.0
    assert f.update(1.125, 1.0) == 1.0  # exactly `silence` after the newest state: still full
    g = FeedbackFade(silence=0.125, fade=0.25, gain=1.0, _fresh=True)
    g.update(1.0, 1.0)
    assert g.update(math.nextafter(1.125, 2.0), 1.0) < 1.0  # one ulp later: falling
    h = FeedbackFade(silence=0.125, fade=0.25, gain=1.0, _fresh=True)
    h.update(1.125, 1.0)
    assert h.update(1.25, 1.0) == 0.5  # half the fade: half the gain (linear)
    assert h.update(1.375, 1.0) == 0.0  # silence + fade: nothing
    assert h.update(9.0, 1.0) == 0.0


def test_fade_rises_back_at_the_same_rate_from_the_state_that_ends_the_silence():
    f = FeedbackFade(silence=0.125, fade=0.25)
    assert f.update(0.0, None) == 0.0  # no state yet: nothing rendered
    assert f.update(1.0, None) == 0.0
    # a state arrives at 1.0625, the next update at 1.125: only 62.5 ms of rise
    assert f.update(1.125, 1.0625) == 0.25
    assert f.update(1.1875, 1.125) == 0.5  # current since the last update: the whole interval
    assert f.update(1.25, 1.25) == 0.75
    assert f.update(1.5, 1.5) == 1.0  # capped
    # a silence that ends before the gain reached zero: rise from where it is
    f.update(1.75, 1.5)  # 0.125 past the deadline 1.625: 1 - 0.5
    assert f.gain == 0.5
    assert f.update(1.8125, 1.8125) == 0.5  # the state came now: no rise yet
    assert f.update(1.875, 1.875) == 0.75


def test_fade_settings_must_be_positive():
    for bad in ({"silence": 0.0}, {"fade": -1.0}, {"fade": float("nan")}):
        with pytest.raises(ValueError):
            FeedbackFade(**bad)


# --- a teleop session on the simulated device, the robot in its own process ---------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_robot(endpoint: str) -> subprocess.Popen:
    proc = subprocess.Popen([*CINEGEN, "robot", ROBOT_FILE, "--zenoh", endpoint], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line.startswith("robot puma"):
        proc.kill()
        raise AssertionError(f"robot endpoint did not start: {line!r} {proc.stderr.read()}")
    return proc


def _remote(endpoint: str, **kw):
    import zenoh

    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import session_config

    return RemoteRobot(zenoh.open(session_config(connect=[endpoint])), "puma", own_session=True, **kw)


def _record(dev_sim, remote, seconds: float, own: np.ndarray, hand=None) -> list[tuple[float, float, float | None]]:
    """(operator clock, |force| the device's firmware commands less its own gravity
    compensation `own`, newest state's arrival) every ~2 ms for `seconds`; `hand(t)`
    moves the simulated hand meanwhile."""
    out = []
    t0 = time.monotonic()
    while (now := time.monotonic()) - t0 < seconds:
        if hand is not None:
            hand(now - t0)
        out.append((now, float(np.linalg.norm(dev_sim.status().force_cmd - own)), remote.last_arrival))
        time.sleep(0.002)
    return out


@pytest.mark.needs_sim
def test_a_silent_robot_fades_the_operator_force_out_and_back_and_the_robot_holds_when_the_operator_stops(
        tmp_path, monkeypatch):
    """A heartbeat loss here (the device's forces off during the robot's silence: seen in
    fresh-clone runs as |command - gravity| = 1.47 N, no command at all) is a skip only when
    the machine itself stopped running threads for nearly the timeout (MachinePauses)."""
    from cinegen.stalls import MachinePauses

    t0 = time.monotonic()
    with MachinePauses() as pauses:
        try:
            _fade_out_and_back(tmp_path, monkeypatch)
        except AssertionError as exc:
            why = pauses.explain_heartbeat_loss(str(exc), t0, what="the fade test")
            if why is None:
                raise
            pytest.skip(why)


def _fade_out_and_back(tmp_path, monkeypatch):
    from cinegen.device import Device
    from cinegen.stalls import ENV
    from cinegen.teleop import TeleopSession, TeleopSettings

    silence, fade = 0.25, 0.5
    stalls = tmp_path / "stalls.txt"
    monkeypatch.setenv(ENV, str(stalls))  # the session's keepalive traces a stall of this process
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    proc = _start_robot(endpoint)
    watcher = remote = dev = session = None
    try:
        puma = raff.load(ROBOT_FILE).robots["puma"]
        remote = _remote(endpoint, nq=puma.model.nq, fade=FeedbackFade(silence, fade), wall_stamps=True)
        watcher = _remote(endpoint)  # a viewer: the robot's own word on its hold
        assert remote.wait_for_state(30.0) and watcher.wait_for_state(30.0)
        dev = Device.open("sim:?transport=serial&hand=hold&clock=realtime")
        sim = dev._link.device
        dev.calibrate()
        dev.enable_forces(timeout=5.0)
        time.sleep(0.2)  # the host commands nothing yet: what the firmware commands is its own
        own = np.mean([sim.status().force_cmd for _ in range(20)], axis=0)
        settings = TeleopSettings(actuator_load=False)
        session = TeleopSession(puma, dev, settings=settings, robot_side=remote)
        session.start(enable_forces=False)  # enabled above
        t_end = time.monotonic() + 20
        while remote.fade.gain < 1.0 and time.monotonic() < t_end:
            time.sleep(0.01)
        assert remote.fade.gain == 1.0, "the feedback never came up"
        centre = sim.truth().position.copy()

        # the robot falls silent; the hand moves 15 mm away from where the robot stopped
        proc.send_signal(signal.SIGSTOP)
        silent = _record(sim, remote, 1.3, own, hand=lambda t: sim.set_hand_target(
            centre + np.array([0.015 * min(1.0, t / 0.1), 0.0, 0.0])))
        t_last = max(a for _, _, a in silent if a is not None)
        t_zero = t_last + silence + fade
        snap = session.snapshot()
        undamped = float(np.linalg.norm(sum(snap.terms.values())[:3]))
        # without the fade the hand would feel the spring to the frozen robot: a few N
        assert undamped > 2.0, snap.terms
        lag = 0.03  # s, host tick -> firmware command on this loaded machine
        over = [(t - t_zero, f) for t, f, _ in silent if t > t_zero + lag and f > 0.05]
        fw = sim.status()  # a failure says whether the device faulted and how long the host was silent
        why = (f"device state {fw.state}, faults {', '.join(dev.faults.names) or fw.faults}, last fault "
               f"{fw.last_fault}, host's longest silence {dev.stats.send_gap_max * 1e3:.1f} ms")
        if stalls.exists() and "Timeout" in stalls.read_text():
            why += f"; stall traces:\n{stalls.read_text()[-6000:]}"
        assert not over, f"force after the fade ended: {over[:5]} ({why})"
        env = [(t - t_last, f) for t, f, _ in silent
               if f > settings.max_force * min(1.0, max(0.0, (t_zero + lag - t) / fade)) + 0.1]
        assert not env, f"force above the fade's envelope: {env[:5]} ({why})"
        assert max(f for t, f, _ in silent if t <= t_last + silence) > 0.5  # it was felt until the silence

        # the robot comes back (it was never told anything: it resumes tracking the hand)
        proc.send_signal(signal.SIGCONT)
        back = _record(sim, remote, 2.0, own)
        t_back = min((a for _, _, a in back if a is not None and a > t_last), default=None)
        assert t_back is not None, "no state after SIGCONT"
        # the envelope while the gain comes back; past it the fade limits nothing (this
        # measure, the firmware's command less its gravity compensation, may pass max_force
        # there: 10.15 N seen 1.17 s later, the firmware's limit is on the sum)
        env = [(t - t_back, f) for t, f, _ in back if t - t_back < fade - lag
               and f > settings.max_force * min(1.0, max(0.0, (t - t_back + lag) / fade)) + 0.1]
        assert not env, f"force rose faster than the fade: {env[:5]} (faults {', '.join(dev.faults.names)})"
        assert remote.fade.gain == 1.0

        # the operator stops (its link open, nothing sent: not a hand-over): the robot holds by
        # itself, within 100 ms on its own clock
        session.stop()
        session = None
        history = []
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            st = watcher.state()
            if not history or st.t != history[-1][0]:
                history.append((st.t, st.tool[:3].copy()))
            time.sleep(0.002)
        rep = watcher.status
        assert rep.status.value == "holding" and "operator silent" in rep.reason, rep
        v = rep.values
        assert float(v["hold_at"]) - float(v["silent_since"]) <= 0.1, v
        after = [p for t, p in history if t >= float(v["hold_at"])]
        assert after and float(np.linalg.norm(after[-1] - after[0])) < 1e-3
    finally:
        if session is not None:
            session.stop()
        for r in (remote, watcher):
            if r is not None:
                r.close()
        if dev is not None:
            dev.close()
        proc.send_signal(signal.SIGCONT)
        proc.terminate()
        proc.communicate(timeout=20)


# --- recording the wire as a ROS 2 bag ------------------------------------------------------------
def test_a_bag_is_refused_in_one_line_without_a_remote_robot_or_over_an_existing_one(tmp_path, capsys):
    from cinegen.cli import main

    assert main(["teleop", ROBOT_FILE, "--record", str(tmp_path / "run.mcap")]) == 1
    err = capsys.readouterr().err
    assert "--robot-endpoint" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    (tmp_path / "old").mkdir()
    assert main(["teleop", ROBOT_FILE, "--robot-endpoint", "tcp/127.0.0.1:1", "--record", str(tmp_path / "old.mcap")]) == 1
    err = capsys.readouterr().err
    assert "exists already" in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"]  # nothing written


@pytest.mark.needs_sim
def test_cinegen_teleop_records_the_wire_as_a_rosbag2_that_rosbags_reads_back(tmp_path, capsys):
    """The bag, read by rosbags' reader, against truths of its own: each recorded tool
    pose is the forward kinematics (pinocchio, here) of the joints of its instant; the
    commands are all there (seq by seq); every ack is a command that was sent; and the
    robot applied no more commands than the bag holds."""
    import pinocchio as pin
    from rosbags.highlevel import AnyReader

    from cinegen.cli import main
    from cinegen.teleop.net import wire
    from cinegen.teleop.net.simrobot import driven_frame

    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    proc = _start_robot(endpoint)
    try:
        rc = main(["teleop", ROBOT_FILE, "--device", "sim:?transport=serial&hand=circle&clock=realtime",
                   "--robot-endpoint", endpoint, "--robot-wait", "60", "--duration", "3", "--record",
                   str(tmp_path / "run.mcap")])
        out = capsys.readouterr().out
        assert rc == 0, out
        assert "ROS 2 bag written to" in out
    finally:
        proc.terminate()
        robot_out, _ = proc.communicate(timeout=30)
    applied = int(robot_out.split("holding: ")[1].split(" commands applied")[0])
    assert (tmp_path / "run" / "run.mcap").is_file() and (tmp_path / "run" / "metadata.yaml").is_file()

    puma = raff.load(ROBOT_FILE).robots["puma"]
    frame, placement = driven_frame(puma)
    placement = placement if placement is not None else pin.SE3.Identity()
    data = puma.model.createData()
    msgs: dict[str, list] = {}
    with AnyReader([tmp_path / "run"], default_typestore=wire.typestore()) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append((t_ns, reader.deserialize(raw, conn.msgtype)))
    base = "/cinegen/v1/puma"
    assert types == {f"{base}/cmd/pose": wire.POSE, f"{base}/state/joints": wire.JOINTS, f"{base}/state/tool": wire.POSE,
                     f"{base}/state/wrench": wire.WRENCH, f"{base}/state/status": wire.STATUS,
                     f"{base}/state/contact_model": wire.CONTACT_MODEL}
    seqs = [int(m.header.frame_id.split("seq=")[1].split(";")[0]) for _, m in msgs[f"{base}/cmd/pose"]]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # every command, in order
    assert applied <= len(seqs) and applied > 0
    acks = {int(m.header.frame_id.split("ack=")[1]) for _, m in msgs[f"{base}/state/joints"]}
    assert acks - {0} <= set(seqs)
    # the contact model is published with every state (empty while nothing is near), with
    # the state's acks
    model_acks = {int(m.header.frame_id.split("ack=")[1]) for _, m in msgs[f"{base}/state/contact_model"]}
    assert model_acks - {0} <= set(seqs) and len(msgs[f"{base}/state/contact_model"]) >= 0.9 * len(msgs[f"{base}/state/joints"])
    tools = {wire.seconds(m.header.stamp): m.pose for _, m in msgs[f"{base}/state/tool"]}
    checked = 0
    for _, m in msgs[f"{base}/state/joints"]:
        pose = tools.get(wire.seconds(m.header.stamp))
        if pose is None:
            continue
        pin.framesForwardKinematics(puma.model, data, np.asarray(m.position))
        truth = data.oMf[frame] * placement
        p = pose.position
        assert np.allclose([p.x, p.y, p.z], truth.translation, atol=1e-9)
        checked += 1
    assert checked >= 0.9 * len(msgs[f"{base}/state/joints"]) and checked > 100


def test_a_bad_or_silent_robot_endpoint_is_one_line_and_nothing_starts(capsys):
    from cinegen.cli import main

    for argv, says in ((["--robot-endpoint", "127.0.0.1:7447"], "not a Zenoh endpoint"),
                       (["--robot-endpoint", "tcp/127.0.0.1:7447", "--robot-silence", "0"], "--robot-silence must be > 0"),
                       (["--robot-endpoint", "tcp/127.0.0.1:7447", "--user", "alice"], "go together"),
                       (["--robot-endpoint", f"tcp/127.0.0.1:{_free_port()}", "--robot-wait", "0.5"], "no robot 'puma' answered")):
        assert main(["teleop", ROBOT_FILE, *argv]) == 1
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_a_state_assembled_before_any_status_message_is_not_reported_as_tracking():
    from cinegen.teleop.net import wire
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.robot_side import RobotState, RobotStatus

    fake = FakeSession()
    rr = RemoteRobot(fake, "puma", nq=6)
    keys = wire.Keys("puma")

    def send(t, status, parts):
        st = RobotState(t=t, command_seq=0, q=np.zeros(6), tool=np.r_[0.4, 0.1, 0.5, 0, 0, 0, 1.0], dq=np.zeros(6),
                        wrench=np.zeros(6), status=status, reason="no command yet" if status is RobotStatus.HOLDING else "")
        msgs = wire.encode_state(st, "puma")
        for part in parts:
            fake.callbacks[getattr(keys, f"state_{part}")](Sample(msgs[part]))

    # the robot holds, but its status message of that instant comes after joints and tool
    send(1.0, RobotStatus.HOLDING, ("joints", "tool"))
    assert rr.state().status is RobotStatus.HOLDING and rr.states == 1, rr.state()
    send(1.0, RobotStatus.HOLDING, ("status",))
    send(1.004, RobotStatus.TRACKING, ("status", "joints", "tool"))
    assert rr.state().status is RobotStatus.TRACKING and rr.state().reason == "" and rr.states == 2


def test_feedback_fades_out_while_another_operator_controls_and_close_hands_control_back():
    from cinegen.teleop.cli import remote_status
    from cinegen.teleop.net import wire
    from cinegen.teleop.net.fade import FeedbackFade
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.robot_side import RobotCommand, RobotState, RobotStatus

    now = [0.0]
    fake = FakeSession()
    rr = RemoteRobot(fake, "puma", nq=6, operator="alice@1f", fade=FeedbackFade(silence=0.1, fade=0.2),
                     clock=lambda: now[0])
    keys = wire.Keys("puma")

    def state(t, controller):
        st = RobotState(t=t, command_seq=0, q=np.zeros(6), tool=np.r_[0.4, 0.1, 0.5, 0, 0, 0, 1.0], dq=np.zeros(6),
                        wrench=np.zeros(6), status=RobotStatus.TRACKING)
        for part, msg in wire.encode_state(st, "puma", values={"controller": controller}).items():
            fake.callbacks[getattr(keys, f"state_{part}")](Sample(msg))

    for k in range(100):  # alice controls: the feedback rises to full (over the fade's 0.2 s)
        now[0] = k * 4e-3
        state(now[0], "alice@1f")
        gain = rr.feedback_gain()
    assert gain == 1.0 and rr.controlled_by_other is None and "CONTROLLED BY" not in remote_status(rr)
    t_own = now[0]  # alice's last state in control
    for k in range(1, 101):  # bob took over: the states still come, alice's feedback fades as for silence
        now[0] = t_own + k * 4e-3
        state(now[0], "bob@2e")
        gain = rr.feedback_gain()
        assert gain == pytest.approx(float(np.clip(1.0 - (now[0] - t_own - 0.1) / 0.2, 0.0, 1.0)), abs=1e-9)
    assert gain == 0.0 and rr.controlled_by_other == "bob@2e"
    assert "CONTROLLED BY bob@2e: this operator's commands are refused" in remote_status(rr)

    rr.command(RobotCommand(seq=41, t=7.0, pose=np.r_[0.4, 0.1, 0.5, 0, 0, 0, 1.0]))
    now[0] += 0.25
    rr.close()  # the last command again, seq + 1, marked release, 0.25 s later on its clock
    sent = [wire.decode_command_pose(d) for k, d in fake.puts if k == keys.cmd_pose]
    assert [(c.seq, c.operator, c.release) for c in sent] == [(41, "alice@1f", False), (42, "alice@1f", True)]
    assert sent[1].t == pytest.approx(7.25) and sent[1].pose.tolist() == sent[0].pose.tolist()


def test_a_bad_operator_id_is_refused_when_the_remote_robot_is_made_not_in_the_loop():
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.wire import WireError

    with pytest.raises(WireError, match="operator id 'al ice'"):
        RemoteRobot(FakeSession(), "puma", nq=6, operator="al ice")


@pytest.mark.needs_sim
def test_cinegen_teleop_model_mediated_drives_the_remote_robot_with_the_device_rendering(monkeypatch, capsys):
    """`--model-mediated`: the session gets device_contact and model_mediated and the
    remote robot, drives it (ticks), and the coupling term never reaches the wrench."""
    from cinegen.cli import main
    from cinegen.teleop.session import TeleopSession

    made = []
    init = TeleopSession.__init__

    def spy(self, *a, **kw):
        init(self, *a, **kw)
        made.append(self)

    monkeypatch.setattr(TeleopSession, "__init__", spy)
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    proc = _start_robot(endpoint)
    try:
        rc = main(["teleop", ROBOT_FILE, "--device", "sim:?transport=serial&hand=circle&clock=realtime",
                   "--robot-endpoint", endpoint, "--robot-wait", "60", "--duration", "1.5", "--model-mediated"])
        out = capsys.readouterr().out
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
    assert rc == 0, out
    (session,) = made
    assert session.settings.device_contact and session.settings.model_mediated
    assert type(session.robot_side).__name__ == "RemoteRobot"
    snap = session.snapshot()
    assert snap.ticks > 100
    # the coupling to the measured tool is computed (stage 4) but leaves the wrench whole
    assert np.linalg.norm(snap.terms["contact"][:3]) > 0.0
    others = sum(v for k, v in snap.terms.items() if k != "contact")
    assert snap.robot_wrench == pytest.approx(others if not np.isscalar(others) else np.zeros(6), abs=1e-12)
