"""RemoteRobot against a `cinegen robot` process: over loopback (tcp/127.0.0.1, no
scouting), with authentication and access control, and between two network namespaces
joined by a veth pair, through a userspace relay adding delay, jitter and loss.

Truths: the robot's published q through the test's own pinocchio forward kinematics
(the tool pose it claims), the relay's set delay (the round trip cannot be shorter), the
robot's own clock for the hold (status values hold_at / silent_since)."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from cinegen import raff
from cinegen.teleop.robot_side import RobotCommand, RobotStatus

pytestmark = pytest.mark.timing

ROBOT_FILE = raff.example("industrial_6r")
CINEGEN = [sys.executable, "-m", "cinegen.cli"]


def free_port(kind=socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_robot(endpoint, *extra, prefix=()):
    proc = subprocess.Popen([*prefix, *CINEGEN, "robot", ROBOT_FILE, "--zenoh", endpoint, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line.startswith("robot puma"):  # its first line says it is serving
        proc.kill()
        raise AssertionError(f"robot endpoint did not start: {line!r} {proc.stderr.read()}")
    return proc


def stop(proc):
    proc.terminate()
    try:
        out, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err


def operator(endpoint, user=None, password=None):
    import zenoh

    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import session_config

    session = zenoh.open(session_config(connect=[endpoint], user=user, password=password))
    return RemoteRobot(session, "puma", own_session=True)


def wait(pred, timeout=15.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(0.005)
    return False


def _settled_counts(rr, still_s=0.5, timeout=15.0):
    keys = ("received", "applied", "out_of_order", "stale")
    counts = lambda: {k: int(rr.status.values[k]) for k in keys}  # noqa: E731
    last, since, t0 = counts(), time.monotonic(), time.monotonic()
    while time.monotonic() - t0 < timeout:
        time.sleep(0.02)
        now = counts()
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= still_s:
            break
    return last


def drive(rr, start, seq0, n, dz=0.0, t_offset=0.0):
    for k in range(n):
        p = start.copy()
        p[2] += dz * min(1.0, k / (0.5 * n))
        rr.command(RobotCommand(seq=seq0 + k, t=time.time() + t_offset, pose=p))
        time.sleep(1e-3)
    return p


@pytest.fixture(scope="module")
def loopback_robot():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = start_robot(endpoint)
    yield endpoint
    rc, out, err = stop(proc)
    assert rc == 0, err
    assert "stopped, holding" in out


def test_remote_robot_tracks_and_holds_within_100_ms(loopback_robot):
    model = raff.load(ROBOT_FILE).robots["puma"]
    rr = operator(loopback_robot)
    try:
        assert wait(lambda: rr.states > 0 and rr.commands_routed()), "no state from the robot"
        st = rr.state()
        assert st.status is RobotStatus.HOLDING  # nothing commanded yet
        # the tool pose it publishes is the forward kinematics of the q it publishes
        m, d = model.model, model.model.createData()
        fid = model.frame_of(model.devices[0].link)
        pin.framesForwardKinematics(m, d, st.q)
        np.testing.assert_allclose(st.tool[:3], d.oMf[fid].translation, atol=1e-9)
        start = st.tool.copy()
        goal = drive(rr, start, 1, 800, dz=0.01)
        t_sent = time.monotonic()
        # silence: the robot holds by itself, and says so, within 100 ms on its own clock
        assert wait(lambda: rr.state().status is RobotStatus.HOLDING and rr.state().command_seq > 0, timeout=5.0)
        held = rr.state()
        # commands 400..800 all ask for the goal; on a loaded machine the last few may be
        # dropped on the way (stale, or congestion), never applied out of order
        assert 400 <= held.command_seq <= 800, held.command_seq
        assert "operator silent" in held.reason
        values = rr.status.values
        hold_delay = float(values["hold_at"]) - float(values["silent_since"])
        assert 0.05 < hold_delay <= 0.1, hold_delay
        assert time.monotonic() - t_sent < 5.0
        # it reached the target before holding (1 mm), and it does not move once holding (1 mm)
        assert np.linalg.norm(held.tool[:3] - goal[:3]) < 1e-3
        time.sleep(0.3)
        assert np.linalg.norm(rr.state().tool[:3] - held.tool[:3]) < 1e-3
        assert rr.state().t > held.t  # still publishing
    finally:
        rr.close()


def test_stale_and_out_of_order_commands_are_dropped_and_counted(loopback_robot):
    rr = operator(loopback_robot)
    try:
        # a new session's commands go nowhere until the robot's subscription is known here
        assert wait(lambda: rr.states > 0 and rr.status is not None and rr.commands_routed())
        # the counts from before this test, once the robot's status has stopped moving (a
        # status published before the last of an earlier session's commands arrived made
        # the exact counts below miss on a loaded machine)
        base = _settled_counts(rr)
        start = rr.state().tool.copy()
        seq = 10_000
        drive(rr, start, seq, 20)  # 10000..10019, fresh
        assert wait(lambda: int(rr.status.values["received"]) == base["received"] + 20 and rr.state().command_seq >= seq)
        time.sleep(0.1)
        ack = rr.state().command_seq  # 10019, unless a stall made the last ones stale
        drive(rr, start, seq + 5, 5)  # replays: out of order
        drive(rr, start, seq + 30, 1, t_offset=-0.5)  # a new number, but 0.5 s late: stale
        assert wait(lambda: int(rr.status.values["received"]) == base["received"] + 26)
        time.sleep(0.1)
        v = rr.status.values
        assert int(v["out_of_order"]) - base["out_of_order"] == 5
        assert int(v["stale"]) - base["stale"] >= 1  # more only if the machine stalled a fresh one past 0.1 s
        assert int(v["applied"]) - base["applied"] == 20 - (int(v["stale"]) - base["stale"] - 1)
        assert rr.state().command_seq == ack  # neither the replays nor the late one were applied
    finally:
        rr.close()


class _KeepsDriving:
    """An operator commanding its start pose every 2 ms on a thread of its own (so it stays
    inside its control lease whatever else the test waits for)."""

    def __init__(self, rr, pose):
        import threading

        self.rr, self.pose, self.seq = rr, pose, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            self.seq += 1
            self.rr.command(RobotCommand(seq=self.seq, t=time.time(), pose=self.pose))
            time.sleep(2e-3)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *_exc):
        self._stop.set()
        self._thread.join(timeout=2.0)


def test_one_operator_at_a_time_and_the_next_one_takes_over_when_the_first_hands_back(loopback_robot):
    alice, bob = operator(loopback_robot), operator(loopback_robot)
    try:
        for rr in (alice, bob):
            assert wait(lambda rr=rr: rr.states > 0 and rr.status is not None and rr.commands_routed())
        start = alice.state().tool.copy()
        with _KeepsDriving(alice, start) as driving:
            assert wait(lambda: bob.status.values["controller"] == alice.operator)
            refused0 = int(bob.status.values["not_controller"])
            drive(bob, start, 100_000, 50)  # seqs alice never sends: the ack shows whose were applied
            assert wait(lambda: int(bob.status.values["not_controller"]) >= refused0 + 45)  # a few may drop on the way
            assert bob.state().command_seq < 100_000 and bob.controlled_by_other == alice.operator
            assert alice.controlled_by_other is None
            assert wait(lambda: driving.seq > 100)  # (her last seq well above where bob's stream starts)
        alice.close()  # her last command again, marked release: the robot is free at once
        assert wait(lambda: bob.status.values["controller"] == "" and "handed control back" in bob.state().reason)
        # bob's own stream from seq 1, far below alice's last: his first claims the robot
        drive(bob, start, 1, 200)
        assert wait(lambda: bob.status.values["controller"] == bob.operator and 150 <= bob.state().command_seq <= 200)
    finally:
        alice.close()
        bob.close()


def test_cinegen_teleop_refuses_in_one_line_to_start_on_a_robot_another_operator_controls(loopback_robot, capsys):
    from cinegen.cli import main

    alice = operator(loopback_robot)
    try:
        assert wait(lambda: alice.states > 0 and alice.commands_routed())
        with _KeepsDriving(alice, alice.state().tool.copy()):
            assert wait(lambda: alice.status.values["controller"] == alice.operator)
            # refused before any device is opened (sim: would be the first thing after it)
            assert main(["teleop", ROBOT_FILE, "--device", "sim:", "--robot-endpoint", loopback_robot]) == 1
        err = capsys.readouterr().err
        assert f"is controlled by operator {alice.operator!r}: one operator at a time" in err, err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    finally:
        alice.close()


def test_a_ui_viewer_follows_the_robot_an_operator_drives_and_commands_nothing(loopback_robot):
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import open_session
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.follow import FollowBridge

    alice = operator(loopback_robot)
    app = UiApp(ROBOT_FILE, UiOptions(port=free_port(), watch=False, loop_process=False, realtime=None))
    viewer = RemoteRobot(open_session(loopback_robot), "puma", nq=6, own_session=True, operator="viewer-test")
    bridge = FollowBridge(app, viewer, loopback_robot)
    try:
        assert wait(lambda: alice.states > 0 and alice.commands_routed() and viewer.states > 0)
        refused0 = int(alice.status.values["not_controller"])
        start = alice.state().tool.copy()
        goal = drive(alice, start, 1, 400, dz=0.02)
        assert wait(lambda: np.linalg.norm(alice.state().tool[:3] - goal[:3]) < 1e-3)
        time.sleep(0.1)  # the robot holds (operator silent): its q stays
        assert bridge.pump()
        shown, truth = app._teleop.q, alice.state().q
        np.testing.assert_allclose(shown, truth, atol=1e-6)  # what the viewer draws is the robot's own q
        # holding, and who controls it: alice, or nobody once her lease has run out (unit-tested)
        assert bridge.kind == "holding" and "following puma at" in bridge.banner.content
        # a command of the viewer's would have been refused (alice controls) and counted
        assert int(alice.status.values["not_controller"]) == refused0
    finally:
        bridge.stop()
        viewer.close()
        alice.close()
        app.stop()


ACCESS = """\
operators = ["op"]
viewers = ["view"]
[users]
op = "op-secret"
view = "view-secret"
"""


def test_unauthenticated_peers_watch_only_what_they_may_and_command_nothing(tmp_path):
    access = tmp_path / "access.toml"
    access.write_text(ACCESS)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = start_robot(endpoint, "--access", str(access))
    try:
        op = operator(endpoint, "op", "op-secret")
        assert wait(lambda: op.states > 0 and op.status is not None and op.commands_routed())
        start = op.state().tool.copy()

        def applied():
            return int(op.status.values["applied"])

        intruders = {"viewer": operator(endpoint, "view", "view-secret"),
                     "anonymous": operator(endpoint),
                     "wrong password": operator(endpoint, "op", "guess")}
        try:
            time.sleep(1.0)
            before = applied()
            for who, rr in intruders.items():
                drive(rr, start + np.r_[0, 0, 0.05, 0, 0, 0, 0], 1_000_000, 50)
            time.sleep(0.5)
            assert applied() == before, "a command from someone not an operator was applied"
            assert intruders["viewer"].states > 0, "the viewer may watch the state"
            assert intruders["anonymous"].states == 0 and intruders["wrong password"].states == 0
            # the operator still commands
            drive(op, start, 1, 20)
            assert wait(lambda: applied() == before + 20)
        finally:
            for rr in intruders.values():
                rr.close()
            op.close()
    finally:
        stop(proc)


def test_off_loopback_without_access_is_refused_in_one_line():
    # a documentation address (RFC 5737): refused before anything is bound or sent
    r = subprocess.run([*CINEGEN, "robot", ROBOT_FILE, "--zenoh", "tcp/192.0.2.1:7447"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "needs authentication" in lines[0] and "--access" in lines[0], r.stderr


def test_a_bad_endpoint_is_one_line():
    r = subprocess.run([*CINEGEN, "robot", ROBOT_FILE, "--zenoh", "127.0.0.1:7447"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1 and "PROTOCOL/HOST:PORT" in r.stderr


# --- two hosts: namespaces, veth, relay -----------------------------------------------------------
@pytest.fixture
def netlab():
    from cinegen.teleop.net.lab import NetLab

    reason = NetLab.unavailable()
    if reason:
        pytest.skip(f"two-host test needs network namespaces: {reason}")
    lab = NetLab(tag=f"cg{os.getpid() % 100000}", subnet=os.getpid() % 250).up()
    try:
        yield lab
    finally:
        lab.down()


def test_two_hosts_over_a_delayed_lossy_path(netlab, tmp_path):
    access = tmp_path / "access.toml"
    access.write_text(ACCESS)
    robot_endpoint = f"tcp/{netlab.robot_ip}:7447"
    # a lossy TCP path holds commands up behind a 200 ms retransmission: stale only past 0.5 s
    robot = start_robot(robot_endpoint, "--access", str(access), "--stale-after", "0.5", "--state-rate", "50",
                        prefix=netlab.exec_args(netlab.robot_ns, []))
    # each way: 50-60 ms round trip; 1 % of the stream's chunks retransmitted (200 ms)
    delay, jitter, loss = 0.025, 0.005, 0.01
    relay = subprocess.Popen(netlab.exec_args(netlab.op_ns, [sys.executable, "-m", "cinegen.teleop.net.lab", "relay", "tcp",
                                                             "127.0.0.1:0", f"{netlab.robot_ip}:7447",
                                                             str(delay), str(jitter), str(loss)]),
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        port = json.loads(relay.stdout.readline())["relay"]
        probe = subprocess.run(netlab.exec_args(netlab.op_ns, [sys.executable, "-m", "cinegen.teleop.net.lab", "probe",
                                                               f"tcp/127.0.0.1:{port}", "puma", "2.0", "op", "op-secret"]),
                               capture_output=True, text=True, timeout=120)
        assert probe.returncode == 0, probe.stderr
        out = json.loads(probe.stdout.strip().splitlines()[-1])
        assert out["connected"] and out["routed"], out
        rtt = np.array(out["rtt"])
        info = {k: v for k, v in out.items() if k != "rtt"}
        assert rtt.size >= 1, info  # how many depends on the load (GIL: a round trip each time an ack is seen)
        # the round trip cannot beat the relay's two delays (its median under load is a
        # benchmark's business: make bench-teleop-net)
        assert rtt.min() >= 2 * delay, info
        # the robot held by itself when the probe fell silent, within 100 ms of its clock
        v = out["robot"]
        assert out["status"] == "holding" and int(v["holds"]) >= 1
        assert float(v["hold_at"]) - float(v["silent_since"]) <= 0.1, v
        assert out["moved_after_hold"] is not None and out["moved_after_hold"] < 1e-3, info
        # every command that arrived is accounted for: applied, or dropped as stale (held up
        # behind a retransmission) or out of order; and the robot applied the operator's
        # last ones before it held
        # (how many were lost on the way depends on the machine's load: measured by the bench)
        assert int(v["applied"]) + int(v["out_of_order"]) + int(v["stale"]) == int(v["received"]), v
        assert int(v["applied"]) > 0 and int(v["ack"]) >= out["commands"] - 50, v
    finally:
        relay.stdin.close()
        relay.wait(timeout=10)
        stop(robot)
