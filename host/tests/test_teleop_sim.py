"""TeleopSession on the simulated device through the real client (virtual clock): the
simulated hand pushes the robot into a wall and feels it; stop() removes the forces."""

import time

import coal
import numpy as np
import pinocchio as pin
import pytest


from cinegen.device import Device
from cinegen.haptics.mapping import MappingSettings
from cinegen.teleop import TeleopSession, TeleopSettings
from cinegen.teleop.testing import ArmRobot, Obstacle

pytestmark = [pytest.mark.needs_sim, pytest.mark.timing]


def wait_virtual(link, seconds, wall_timeout=30.0):
    dev = link.device
    end = dev.time + seconds
    deadline = time.monotonic() + wall_timeout
    while dev.time < end and time.monotonic() < deadline:
        time.sleep(0.005)
    assert dev.time >= end, "virtual time did not advance"


def test_teleop_on_the_sim_pushes_into_a_wall_feels_it_and_stops_cleanly():
    robot = ArmRobot()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    tool0 = data.oMf[robot.frame_of(3)].translation.copy()
    wall_x = tool0[0] + 0.01  # surface 1 cm beyond the tool frame (the capsule reaches ~6 mm of it)
    wall = Obstacle("wall", pin.SE3(np.eye(3), np.array([wall_x + 0.05, 0, 0.3])), coal.Box(0.1, 1.0, 1.0))
    dev = Device.open("sim:?transport=serial&hand=hold&clock=virtual")
    link = dev._link
    try:
        dev.calibrate()
        wait_virtual(link, 0.3)
        settings = TeleopSettings(mapping=MappingSettings(scale=2.0), link=3, actuator_load=False)
        session = TeleopSession(robot, dev, obstacles=[wall], settings=settings)
        session.start()
        assert dev.device_state == "forces_enabled"
        centre = link.device.truth().position.copy()
        # the hand moves 15 mm along +x (robot: 30 mm; the wall is ~10 mm away)
        for k in range(1, 31):
            link.device.set_hand_target(centre + np.array([0.0005 * k, 0.0, 0.0]))
            wait_virtual(link, 0.01)
        wait_virtual(link, 0.5)
        snap = session.snapshot()
        truth = link.device.truth()
        # the robot is held at the wall (never through it) ...
        assert snap.contacts and min(c.distance for c in session.proxy.distances(session.q)) >= 0.0
        # ... and the device pushes the hand back along -x: the commanded force equals
        # what the simulated hand feels (ground truth, gravity compensated), and it is
        # the proxy spring: scale * K * (proxy - target) on the robot side
        assert snap.device_force[0] < -1.0
        assert truth.hand_force[0] == pytest.approx(-snap.device_force[0], abs=0.15 * abs(snap.device_force[0]) + 0.1)
        assert abs(snap.energy) < 1.0 and snap.energy > -5e-3
        assert session.snapshot().ticks > 300
        session.stop()
        wait_virtual(link, 0.05)
        assert link.device.status().state_name != "forces_enabled"
        assert np.allclose(link.device.status().force_cmd, 0.0)
    finally:
        dev.close()


def _pushed_into_the_wall_with_device_contact():
    """The arm's tool 1 cm from a wall, device_contact on, the simulated hand moved 15 mm
    into it (robot: 30 mm): (device, link, session, the hand's force before the push)."""
    robot = ArmRobot()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    tool0 = data.oMf[robot.frame_of(3)].translation.copy()
    wall_x = tool0[0] + 0.01
    wall = Obstacle("wall", pin.SE3(np.eye(3), np.array([wall_x + 0.05, 0, 0.3])), coal.Box(0.1, 1.0, 1.0))
    dev = Device.open("sim:?transport=serial&hand=hold&clock=virtual")
    link = dev._link
    try:
        dev.calibrate()
        wait_virtual(link, 0.3)
        settings = TeleopSettings(mapping=MappingSettings(scale=2.0), link=3, actuator_load=False, device_contact=True)
        session = TeleopSession(robot, dev, obstacles=[wall], settings=settings)
        session.start()
        centre = link.device.truth().position.copy()
        free = link.device.truth().hand_force.copy()
        for k in range(1, 31):
            link.device.set_hand_target(centre + np.array([0.0005 * k, 0.0, 0.0]))
            wait_virtual(link, 0.01)
        wait_virtual(link, 0.5)
    except BaseException:
        dev.close()
        raise
    return dev, link, session, free


def test_teleop_with_device_contact_the_firmware_renders_the_wall_the_plant_feels_it():
    """device_contact=True (#20): the session hands the wall to the device as a plane;
    the host's wrench no longer carries the push across it, yet the simulated hand (plant
    truth) is pushed back by the plane's stiffness x the true depth of the platform, the
    firmware's law; stop() clears the model and the push goes."""
    from cinegen.device import contact_model as cm

    dev, link, session, free = _pushed_into_the_wall_with_device_contact()
    try:
        snap = session.snapshot()
        truth = link.device.truth()
        model = dev.contact_model()
        assert snap.contacts and snap.primitives and model, "the wall reached the device as a plane"
        plane = model[0]
        assert isinstance(plane, cm.Plane) and plane.normal[0] < -0.9  # the wall's face, device axes
        n = np.array(plane.normal)
        pushed = -(truth.hand_force - free)  # what the plant's hand carries, gravity residual off
        law = plane.stiffness * plane.depth(truth.position)  # the firmware's law at the true position
        host = float(n @ snap.device_force)
        print(f"plant {n @ pushed:.3f} N, k x true depth {law:.3f} N, host wrench along n {host:.3f} N, "
              f"full contact term {np.linalg.norm(snap.terms['contact'][:3]):.3f} N (robot)")
        # the host's wrench lacks the push across the wall (the contact term's normal part) ...
        assert abs(host) < 0.05 * law + 0.05
        # ... and the platform is pushed back by k x true depth all the same
        assert law > 1.0
        assert n @ pushed == pytest.approx(law + host, abs=0.15 + 0.05 * law)
        assert np.linalg.norm(pushed - (n @ pushed) * n) < 0.15 + 0.05 * law  # along the normal only
        session.stop()
        wait_virtual(link, 0.1)
        assert dev.contact_model() == {}
        assert link.device.status().state_name != "forces_enabled"
    finally:
        dev.close()


def test_a_tick_in_flight_when_stop_clears_the_contact_model_does_not_send_it_again():
    """c14 (a loaded fresh clone): the model was back on the device after stop(). A tick
    the reader thread had begun before stop() removed the listener went on to set the
    model once stop() had cleared it. Held here at that point: its send_wrench waits
    until stop() has cleared the model, then the tick goes on; the model stays empty."""
    import threading

    dev, link, session, _ = _pushed_into_the_wall_with_device_contact()
    try:
        assert dev.contact_model(), "in contact before the stop"
        cleared, held = threading.Event(), threading.Event()
        send_wrench = dev.send_wrench

        def tick_held_until_the_model_is_cleared(f, t):
            if stopping.is_set() and not held.is_set():
                held.set()
                deadline = time.monotonic() + 5.0
                while dev.contact_model() and time.monotonic() < deadline:
                    time.sleep(0.001)
                cleared.set()
            send_wrench(f, t)

        stopping = threading.Event()
        dev.send_wrench = tick_held_until_the_model_is_cleared
        stopping.set()
        held.wait(5.0)  # a tick is inside _drive, before the model is set
        assert held.is_set(), "no tick reached send_wrench"
        session.stop()
        assert cleared.wait(5.0), "stop() did not clear the model"
        wait_virtual(link, 0.1)
        assert dev.contact_model() == {}
    finally:
        dev.close()
