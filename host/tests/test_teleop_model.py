"""Model-mediated teleoperation (#19): the robot side estimates its contact as planes with
the stiffness of its contact law and sends them (state/contact_model); the operator side
hands them to the device, which renders them at its own 1 kHz tick, with no network in
that loop.

Truths: the closed form of a ball of radius r pushed into a flat face (the plane the tool
point meets is the face moved out by r, its normal the face's), the simulated robot's
contact law (10 N/mm), its own noise-free contact force; the operator clock of the test
for the model's validity; on the device, the simulated plant's ground truth (the force
the hand carries) against the firmware's law k x the platform's true depth."""

from __future__ import annotations

import socket
import time

import coal
import numpy as np
import pinocchio as pin
import pytest

from cinegen.teleop.net import wire
from cinegen.teleop.net.contact_estimate import contact_planes
from cinegen.teleop.net.fake_zenoh import FakeSession, Sample
from cinegen.teleop.net.server import RobotServer
from cinegen.teleop.net.simrobot import SimSettings, SimulatedRobot
from cinegen.teleop.robot_side import ContactPrimitive, RobotCommand
from cinegen.teleop.testing import BallRobot, Obstacle

QUIET = SimSettings(ft_noise_force=0.0, ft_noise_torque=0.0)


def wall_at(face_x: float, rotation=np.eye(3)):
    """A 10 cm thick box whose face (normal `rotation @ -x`) passes through x = face_x on the x axis."""
    centre = np.array([face_x, 0.0, 0.0]) + rotation @ np.array([0.05, 0.0, 0.0])
    return Obstacle("wall", pin.SE3(rotation, centre), coal.Box(0.1, 1.0, 1.0))


def settle(sim, target, n=2000, seq0=0):
    for k in range(n):
        sim.command(RobotCommand(seq=seq0 + k + 1, t=k * sim.period, pose=target))
        sim.update(k * sim.period)
    return sim.state()


# --- the robot side's estimate against the closed form --------------------------------------------
@pytest.mark.parametrize("tilt_deg", [0.0, 25.0])
def test_a_ball_pushed_into_a_face_gives_the_face_moved_out_by_its_radius_and_the_contact_law(tilt_deg):
    robot = BallRobot()
    r, face = robot.radius, 0.03
    rot = pin.utils.rotate("z", np.radians(tilt_deg))
    n_face = rot @ np.array([-1.0, 0.0, 0.0])  # out of the box
    sim = SimulatedRobot(robot, [wall_at(face, rot)], link=3, settings=QUIET)
    # commanded 3 mm behind the face at the ball's contact point: the robot presses in
    target = np.r_[np.array([face, 0.0, 0.0]) + (r - 0.003) * n_face, 0, 0, 0, 1.0]
    state = settle(sim, target)
    assert len(state.contact_model) == 1
    plane = state.contact_model[0]
    tool = state.tool[:3]
    # the normal is the face's, the plane is the face moved out along it by r
    assert plane.kind == "plane" and plane.normal == pytest.approx(n_face, abs=1e-6)
    assert float(n_face @ plane.point) == pytest.approx(float(n_face @ np.array([face, 0, 0])) + r, abs=1e-6)
    # the contact law the robot simulates, 10 N/mm and its damper
    assert (plane.stiffness, plane.damping) == (QUIET.contact_stiffness, QUIET.contact_damping) == (1e4, 60.0)
    # the tool really is inside the face by the depth the model gives (closed form of a ball) ...
    depth = float(plane.normal @ (plane.point - tool))
    assert depth == pytest.approx(float(n_face @ (np.array([face, 0, 0]) - tool)) + r, abs=1e-6)
    assert depth > 5e-4
    # ... and the model at the tool is the force the robot's contact makes (at rest: no damping part)
    f = sim.true_wrench[:3]
    assert plane.stiffness * depth * plane.normal == pytest.approx(f, abs=0.01 * np.linalg.norm(f))
    assert state.contact_model == sim.contact_model()


def test_the_model_begins_a_margin_before_touching_and_is_empty_in_free_space():
    robot = BallRobot()
    face = 0.03
    sim = SimulatedRobot(robot, [wall_at(face)], link=3, settings=QUIET)
    near = settle(sim, np.r_[face - robot.radius - 0.001, 0, 0, 0, 0, 0, 1.0])  # 1 mm before touching
    assert len(near.contact_model) == 1 and not np.any(sim.true_wrench)
    plane = near.contact_model[0]
    assert float(plane.normal @ (plane.point - near.tool[:3])) == pytest.approx(-0.001, abs=1e-5)  # outside by 1 mm
    far = settle(sim, np.r_[face - robot.radius - 0.012, 0, 0, 0, 0, 0, 1.0], seq0=5000)  # past the 10 mm margin
    assert far.contact_model == ()


def test_planes_of_one_face_fold_into_the_deepest_and_at_most_four_are_kept():
    from cinegen.haptics.contact import Contact

    def c(pair, d, n):
        return Contact(pair, "link", "obstacle:x", d, np.zeros(3), np.zeros(3), np.asarray(n, dtype=float))

    x, y = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]
    tilted = [np.cos(0.05), np.sin(0.05), 0.0]  # 3 degrees off x: the same face
    contacts = [c(0, -0.001, x), c(1, -0.002, tilted), c(2, 0.001, y), c(3, 0.01, [0, 0, 1.0])]
    planes = contact_planes(contacts, lambda pair: "a", np.zeros(3), 1e4, 60.0)
    # the robot is side a: the normal out of the obstacle is -normal; the deeper of the x pair stays
    assert [p.normal.tolist() for p in planes] == [(-np.array(tilted)).tolist(), [-0.0, -1.0, -0.0]]
    assert planes[0].point == pytest.approx(0.002 * -np.array(tilted))  # tool - d n: 2 mm beyond the tool
    many = [c(k, -0.001 * k, [np.cos(k), np.sin(k), 0.0]) for k in range(6)]
    assert len(contact_planes(many, lambda pair: "b", np.zeros(3), 1e4, 0.0)) == 4
    assert contact_planes(contacts, lambda pair: None, np.zeros(3), 1e4, 0.0) == ()  # not the driven links


# --- the server publishes it, the operator side keeps it while it is valid -----------------------
def test_the_server_publishes_the_model_with_every_state_and_an_empty_one_without_contact():
    robot = BallRobot()
    sim = SimulatedRobot(robot, [wall_at(0.03)], link=3, settings=QUIET)
    session = FakeSession()
    now = [0.0]
    server = RobotServer(sim, session, "ball", clock=lambda: now[0], state_every=4)
    for k in range(8):
        now[0] = k * 1e-3
        server._tick()
    models = [d for key, d in session.puts if key == "cinegen/v1/ball/state/contact_model"]
    joints = [d for key, d in session.puts if key.endswith("state/joints")]
    assert len(models) == len(joints) == 2
    assert wire.decode_contact_model(models[-1])[2] == ()  # free: "no contact", said
    sim.q[:] = [0.03 - robot.radius + 0.001, 0.0, 0.0]  # the ball 1 mm into the face
    sim.update(1.0)
    server.publish(1.0)
    t, _ack, (plane,) = wire.decode_contact_model([d for key, d in session.puts if key.endswith("contact_model")][-1])
    assert t == wire.decode_joints(session.puts[-1][1])[0]  # the instant of the state it goes with
    assert plane.stiffness == 1e4 and plane.normal == pytest.approx([-1.0, 0.0, 0.0])
    server.send_model = False
    n = len(session.puts)
    server.publish(1.001)
    assert not any(key.endswith("contact_model") for key, _ in session.puts[n:])


def _remote(clock, validity=0.1):
    from cinegen.teleop.net.remote import RemoteRobot

    session = FakeSession()
    return session, RemoteRobot(session, "ball", nq=3, clock=clock, model_validity=validity, operator="me")


PLANE = ContactPrimitive("plane", np.array([0.01, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), stiffness=1e4, damping=60.0)


def _deliver_state(session, t, model=None):
    from cinegen.teleop.robot_side import RobotState

    state = RobotState(t=t, command_seq=1, q=np.zeros(3), tool=np.r_[0, 0, 0, 0, 0, 0, 1.0])
    if model is not None:
        session.callbacks["cinegen/v1/ball/state/contact_model"](Sample(wire.encode_contact_model(t, 1, model)))
    for name, data in wire.encode_state(state, "ball").items():
        session.callbacks[f"cinegen/v1/ball/state/{name}"](Sample(data))


def test_the_operator_side_uses_a_model_for_its_validity_then_renders_none():
    now = [10.0]
    session, rr = _remote(lambda: now[0], validity=0.1)
    _deliver_state(session, 1.0, (PLANE,))
    got = rr.state().contact_model
    assert len(got) == 1 and got[0].point.tolist() == PLANE.point.tolist() and got[0].stiffness == 1e4
    # states keep coming, the model does not: valid up to exactly its validity, then gone
    now[0] = 10.1
    _deliver_state(session, 1.1)
    assert len(rr.state().contact_model) == 1
    now[0] = np.nextafter(10.1, 11.0)
    assert rr.state().contact_model == ()
    assert rr.states == 2 and rr.models == 1
    # a newer model comes back; an older one (reordered on the way) is not taken
    _deliver_state(session, 1.2, (PLANE,))
    assert len(rr.state().contact_model) == 1
    session.callbacks["cinegen/v1/ball/state/contact_model"](Sample(wire.encode_contact_model(1.15, 1, ())))
    assert len(rr.state().contact_model) == 1
    # the robot says the contact ended: an empty model is taken at once
    session.callbacks["cinegen/v1/ball/state/contact_model"](Sample(wire.encode_contact_model(1.25, 1, ())))
    assert rr.state().contact_model == ()
    # garbage on the key is counted, never a crash
    session.callbacks["cinegen/v1/ball/state/contact_model"](Sample(b"\x00\x01\x00\x00\xff"))
    assert rr.malformed == 1


def test_no_model_is_rendered_while_another_operator_controls_the_robot():
    from cinegen.teleop.robot_side import RobotState

    now = [0.0]
    session, rr = _remote(lambda: now[0])
    _deliver_state(session, 1.0, (PLANE,))
    assert len(rr.state().contact_model) == 1
    other = RobotState(t=1.001, command_seq=1, q=np.zeros(3), tool=np.r_[0, 0, 0, 0, 0, 0, 1.0])
    session.callbacks["cinegen/v1/ball/state/status"](Sample(wire.encode_state(other, "ball", values={"controller": "other"})["status"]))
    assert rr.controlled_by_other == "other" and rr.state().contact_model == ()


# --- end to end: robot endpoint on loopback Zenoh, the operator's session, the simulated device --
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_device(link, seconds, wall_timeout=60.0):
    dev = link.device
    end, deadline = dev.time + seconds, time.monotonic() + wall_timeout
    while dev.time < end and time.monotonic() < deadline:
        time.sleep(0.002)
    assert dev.time >= end, "device time did not advance"


@pytest.mark.needs_sim
@pytest.mark.timing
def test_model_mediated_contact_over_loopback_is_rendered_by_the_device_and_goes_when_the_model_stops():
    """The ball robot (face 15 mm ahead, ball r = 10 mm: the tool meets the plane at 5 mm)
    as an in-process endpoint on a real Zenoh loopback link; the operator's session with
    device_contact on the simulated device; the hand pushed 10 mm toward the face. The
    device renders the robot's plane: its normal, its place mapped to device coordinates
    (closed form: start + 5 mm / scale), its stiffness x the mapping's impedance scale, and
    the plant's hand carries k x the platform's true depth (ground truth). Then the robot
    side stops sending the model: within its validity (0.25 s) plus a few ticks of device
    time the device's model is empty and its contact force is gone."""
    import zenoh

    from cinegen.device import Device
    from cinegen.device import contact_model as cm
    from cinegen.haptics.mapping import MappingSettings
    from cinegen.teleop import TeleopSession, TeleopSettings
    from cinegen.teleop.net.remote import MODEL_VALIDITY, RemoteRobot
    from cinegen.teleop.net.zconfig import session_config

    robot = BallRobot()
    face = 0.015
    sim = SimulatedRobot(robot, [wall_at(face)], link=3, settings=QUIET)
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    zs = zenoh.open(session_config(listen=[endpoint]))
    server = RobotServer(sim, zs, "ball").start()
    remote = RemoteRobot(zenoh.open(session_config(connect=[endpoint])), "ball", nq=3, own_session=True,
                         wall_stamps=True)
    dev = None
    try:
        assert remote.wait_for_state(20.0), "no state from the endpoint"
        dev = Device.open("sim:?transport=serial&hand=hold")
        link = dev._link
        dev.calibrate()
        _wait_device(link, 0.3)
        scale = 1.0
        settings = TeleopSettings(mapping=MappingSettings(scale=scale), link=3, actuator_load=False, device_contact=True)
        session = TeleopSession(robot, dev, settings=settings, robot_side=remote)
        session.start()
        centre = link.device.truth().position.copy()
        free = link.device.truth().hand_force.copy()
        for k in range(1, 41):  # 10 mm along +x in 0.4 s
            link.device.set_hand_target(centre + np.array([0.00025 * k, 0.0, 0.0]))
            _wait_device(link, 0.01)
        _wait_device(link, 0.5)
        model, truth, snap = dev.contact_model(), link.device.truth(), session.snapshot()
        assert list(model) == [0] and isinstance(model[0], cm.Plane), f"the robot's plane on the device: {model}"
        plane = model[0]
        k_dev = QUIET.contact_stiffness * session.mapping.impedance_scale
        assert np.array(plane.normal) == pytest.approx([-1.0, 0.0, 0.0], abs=1e-6)
        assert plane.point[0] == pytest.approx(centre[0] + (face - robot.radius) / scale, abs=2e-5)
        assert plane.stiffness == pytest.approx(k_dev) and plane.damping == pytest.approx(
            min(QUIET.contact_damping * session.mapping.impedance_scale, cm.MAX_DAMPING))
        n = np.array(plane.normal)
        pushed = -(truth.hand_force - free)  # what the plant's hand carries
        depth = plane.depth(truth.position)
        law = plane.stiffness * depth
        host = float(n @ snap.device_force)
        print(f"depth {depth * 1e3:.3f} mm, plant {n @ pushed:.3f} N, k x depth {law:.3f} N, host {host:.3f} N")
        assert depth > 5e-5 and law > 0.5, "the hand is held at the plane, inside it"
        assert abs(host) < 0.05 * law + 0.05  # the push across the plane is not in the host's wrench ...
        # ... the device renders it: the firmware's k x true depth, within its 10 um position step
        # (0.1 N at 10 N/mm) and the plant's residual motion
        assert n @ pushed == pytest.approx(law + host, abs=0.15 + 0.05 * law)
        # the robot side stops sending its model (its states go on, and it still touches the face)
        t_stop = link.device.time
        server.send_model = False
        t_end = t_stop + 2.0
        while dev.contact_model() and link.device.time < t_end:
            time.sleep(0.001)
        t_gone = link.device.time
        print(f"model gone from the device after {1e3 * (t_gone - t_stop):.1f} ms of device time")
        assert dev.contact_model() == {}
        # the host drops it at MODEL_VALIDITY after the last one arrived (+ a tick and a state period);
        # a host that stalled would see the device fade it sooner (validity 45 ms + 20 ms fade)
        assert t_gone - t_stop <= MODEL_VALIDITY + 0.05
        _wait_device(link, 0.3)  # the hand settles against the coupling spring alone
        truth, snap = link.device.truth(), session.snapshot()
        pushed = -(truth.hand_force - free)
        assert snap.primitives == () and remote.state().wrench is not None and remote.state().wrench[0] < -0.5
        # what the hand carries across the face is the host's command alone: no contact force
        # on the device (the other axes carry the gravity residual of another place than `free`'s)
        assert float(n @ pushed) == pytest.approx(float(n @ snap.device_force), abs=0.15)
        session.stop()
    finally:
        if dev is not None:
            dev.close()
        remote.close()
        server.stop()
        zs.close()


def test_the_model_is_recorded_in_the_bag_with_its_type_and_read_back(tmp_path):
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    from cinegen.teleop.net.bag import BagRecorder

    bag = BagRecorder(tmp_path / "run.mcap", "ball")
    bag.tap("cinegen/v1/ball/state/contact_model", wire.encode_contact_model(1.0, 3, (PLANE,)), 1.0)
    bag.tap("cinegen/v1/ball/state/contact_model", wire.encode_contact_model(1.004, 3, ()), 1.004)
    bag.close()
    with AnyReader([Path(tmp_path / "run")], default_typestore=wire.typestore()) as reader:
        got = [(c.topic, c.msgtype, reader.deserialize(raw, c.msgtype)) for c, _t, raw in reader.messages()]
    assert [(topic, t) for topic, t, _m in got] == [("/cinegen/v1/ball/state/contact_model", wire.CONTACT_MODEL)] * 2
    first, second = got[0][2], got[1][2]
    assert first.primitives[0].stiffness == 1e4 and first.primitives[0].normal.x == -1.0 and second.primitives == []


def test_model_mediated_drops_the_delayed_coupling_in_free_motion_and_in_contact():
    from cinegen.teleop.stages.contact_model import without_rendered

    terms = {"contact": np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]), "workspace": np.array([0.5, 0, 0, 0, 0, 0])}
    # device_contact alone: without primitives the coupling stays whole; with a plane its normal part goes
    assert without_rendered(terms, ())["contact"].tolist() == terms["contact"].tolist()
    plane = ContactPrimitive("plane", np.zeros(3), np.array([1.0, 0.0, 0.0]), stiffness=1e4)
    assert without_rendered(terms, (plane,))["contact"].tolist() == [0.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    # model-mediated: the contact term goes entirely, with or without a model; the others stay
    for prims in ((), (plane,)):
        out = without_rendered(terms, prims, whole=True)
        assert not out["contact"].any() and out["workspace"].tolist() == terms["workspace"].tolist()
    assert terms["contact"].tolist() == [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]  # the caller's terms untouched


def test_model_mediated_is_a_setting_of_the_file_and_must_be_a_boolean(tmp_path):
    from cinegen.teleop.settings import TeleopError, load_settings

    good = tmp_path / "good.toml"
    good.write_text("[teleop]\ndevice_contact = true\nmodel_mediated = true\n")
    s = load_settings(good)
    assert s.device_contact and s.model_mediated
    bad = tmp_path / "bad.toml"
    bad.write_text("[teleop]\nmodel_mediated = 1\n")
    with pytest.raises(TeleopError, match="model_mediated must be true or false"):
        load_settings(bad)
    alone = tmp_path / "alone.toml"
    alone.write_text("[teleop]\nmodel_mediated = true\n")
    with pytest.raises(TeleopError, match="model_mediated needs device_contact = true"):
        load_settings(alone)
