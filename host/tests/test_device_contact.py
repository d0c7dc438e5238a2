"""The local contact model through the device client and SDK (issue 20): the frames the
host builds (decoded back through the DBC), bad input, and on the simulator a floor the
firmware renders, checked against the plant's ground truth (hand force vs k x depth)."""

import time
from types import SimpleNamespace

import pytest

from cinegen.device import contact_model as cm
from cinegen.protocol import codec


def wait_device_time(link, seconds, wall_timeout=60.0):
    """Wait until the simulated device has run `seconds` more of its own time."""
    end = link.device.time + seconds
    deadline = time.monotonic() + wall_timeout
    while link.device.time < end:
        assert time.monotonic() < deadline, "the simulated device stopped advancing"
        time.sleep(0.002)


def _decode(name, signals):
    fid, data = codec.encode(name, signals, node_id=1)
    return codec.decode(fid, data).signals


def test_fd_frame_carries_the_plane_within_one_lsb():
    plane = cm.Plane((0.01, -0.02, -0.15), (0.0, 3.0, 4.0), 5000.0, 2.5)
    assert plane.normal == pytest.approx((0.0, 0.6, 0.8))
    [(name, sig)] = cm.frames(2, plane, 70000, fd=True)
    got = _decode(name, sig)
    assert name == "host_contact_fd" and got["slot"] == 2 and got["seq"] == 70000 % 65536
    assert got["p_z"] == pytest.approx(-0.15, abs=1e-5) and got["n_z"] == pytest.approx(0.8, abs=2 ** -15)
    assert got["stiffness"] == 5000 and got["damping"] == pytest.approx(2.5)
    assert got["validity"] == pytest.approx(cm.DEFAULT_VALIDITY)


def test_classic_parts_share_slot_and_seq_and_the_sphere_takes_the_radius_branch():
    ball = cm.Sphere((0.0, 0.01, -0.17), 0.02, 2000.0)
    parts = cm.frames(3, ball, 300, fd=False)
    assert [n for n, _ in parts] == ["host_contact_point", "host_contact_shape", "host_contact_law"]
    decoded = [_decode(n, s) for n, s in parts]
    assert {d["slot"] for d in decoded} == {3} and {d["seq"] for d in decoded} == {300 % 256}
    assert decoded[1]["kind"] == 2 and decoded[1]["radius"] == pytest.approx(0.02)
    assert decoded[0]["p_y"] == pytest.approx(0.01) and decoded[2]["stiffness"] == 2000


def test_depth_is_the_firmware_formula():
    assert cm.Plane((0, 0, -0.1), (0, 0, 1), 1.0).depth((0.3, 0.0, -0.102)) == pytest.approx(0.002)
    assert cm.Sphere((0, 0, 0), 0.03, 1.0).depth((0.0, 0.02, 0.0)) == pytest.approx(0.01)


@pytest.mark.parametrize("make, message", [
    (lambda: cm.Plane((0, 0, 0), (0, 0, 0), 1000.0), "normal is zero"),
    (lambda: cm.Plane((0, 0, 0), (0, 0, 1), 50000.5), "stiffness 50000.5 N/m is outside"),
    (lambda: cm.Plane((0, 0, 0), (0, 0, 1), -1.0), "stiffness -1 N/m is outside"),
    (lambda: cm.Plane((0, 0, 0), (0, 0, 1), 1000.0, 200.01), "damping 200.01"),
    (lambda: cm.Plane((0, 0, 0.33), (0, 0, 1), 1000.0), r"outside \+-0\.32767 m"),
    (lambda: cm.Sphere((0, 0, 0), 0.5001, 1000.0), "radius 0.5001 m is outside"),
    (lambda: cm.Sphere((0, 0, 0), 0.0, 1000.0), "radius 0 m is outside"),
    (lambda: cm.frames(4, None, 0, True), "slot 4 is outside 0..3"),
    (lambda: cm.frames(0, None, 0, True, validity=1.001), "validity 1.001 s"),
])
def test_bad_primitives_say_which_value_and_its_range(make, message):
    with pytest.raises(cm.ContactModelError, match=message) as err:
        make()
    assert "\n" not in str(err.value)


def test_the_limits_themselves_are_accepted():
    cm.Plane((0, 0, -0.32767), (0, 0, 1), cm.MAX_STIFFNESS, cm.MAX_DAMPING)
    cm.Sphere((0, 0, 0), cm.MAX_RADIUS, 0.0)
    for name, sig in cm.frames(3, cm.Plane((0, 0, 0), (0, 0, -1), cm.MAX_STIFFNESS), 0, True, validity=1.0):
        assert _decode(name, sig)["stiffness"] == 50000


@pytest.mark.needs_sim
@pytest.mark.parametrize("url", ["sim:?transport=serial&hand=hold&clock=virtual", "sim:?fd=0&hand=hold&clock=virtual"])
def test_floor_rendered_by_the_firmware_pushes_the_hand_by_k_times_true_depth(url):
    from cinegen.device import Device

    k = 5000.0
    with Device.open(url) as dev:
        link = dev._link
        dev.calibrate()
        wait_device_time(link, 1.0)
        dev.enable_forces(timeout=5.0)
        wait_device_time(link, 0.3)
        before = link.truth()
        floor = float(before.position[2]) + 0.003  # 3 mm above: the hand holds it inside
        dev.set_floor(floor, stiffness=k)
        wait_device_time(link, 0.6)
        inside = link.truth()
        depth = floor - float(inside.position[2])
        assert 0.0001 < depth < 0.002  # the held hand yields: the platform rises towards the floor
        # the hand (plant truth) carries the floor's push: k x true depth, up, within the
        # drive's static friction (15 mN m brush friction per arm, about 0.15 N here)
        pushed = -(inside.hand_force[2] - before.hand_force[2])
        print(f"pushed {pushed:.3f} N, k x depth {k * depth:.3f} N")
        assert pushed == pytest.approx(k * depth, abs=0.15)
        assert pushed > 0.5  # the hold hand is soft (it yields most of the 3 mm)
        dev.clear_contact()
        wait_device_time(link, 0.6)
        after = link.truth()
        assert after.hand_force[2] == pytest.approx(before.hand_force[2], abs=0.15)
        assert dev.contact_model() == {}


@pytest.mark.needs_sim
def test_the_docs_three_line_floor_runs_on_the_simulator_and_is_felt():
    import re
    from pathlib import Path

    from cinegen.device import Device

    doc = (Path(__file__).resolve().parents[2] / "docs" / "haptics.md").read_text()
    block = re.search(r"```python\n(# example \(device floor\).*?)```", doc, re.S).group(1)
    assert len([ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#")]) == 3
    block = block.replace('Device.open("sim:?hand=hold")', 'Device.open("sim:?hand=hold&clock=virtual")')
    # the simulated hand first lifts the handle into the workspace: let it settle there
    block = block.replace("    dev.set_floor(", "    _settle(dev)\n    dev.set_floor(")
    block += "    _check(dev)\n"
    seen = {}

    def _settle(dev):
        wait_device_time(dev._link, 1.0)

    def _check(dev):
        link = dev._link
        floor = dev.contact_model()[0].point[2]
        wait_device_time(link, 0.3)
        seen["hand0"] = link.truth().hand_force[2]  # free, above the floor: the compensation's residual
        link.device.set_hand_target(link.truth().position - [0, 0, 0.03])  # push 1 cm past it
        wait_device_time(link, 0.8)
        truth = link.truth()
        seen["depth"], seen["hand"] = floor - truth.position[2], truth.hand_force[2]

    exec(compile(block, "docs/haptics.md", "exec"), {"Device": Device, "_check": _check, "_settle": _settle})
    # the hand, pulled 3 cm down, rests on the floor: it carries k x true depth (within
    # the drive's static friction and the gravity compensation's residual)
    assert 0.0 < seen["depth"] < 0.002
    assert -(seen["hand"] - seen["hand0"]) == pytest.approx(5000.0 * seen["depth"], abs=0.2)


def test_stage_5_planes_become_device_primitives_that_render_the_same_force():
    """The teleop session's stage 5 (a wall contact) handed to the device: the firmware's
    formula on the device model gives the stage's own plane force at the hand."""
    import coal
    import numpy as np
    import pinocchio as pin

    from cinegen.haptics.mapping import MappingSettings
    from cinegen.teleop import HandSample, TeleopSession, TeleopSettings
    from cinegen.teleop.stages.contact_model import device_model, plane_force, without_rendered
    from cinegen.teleop.testing import ArmRobot, Obstacle

    robot = ArmRobot()
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, robot.q0)
    tool0 = d.oMf[robot.frame_of(3)].translation.copy()
    wall_x = tool0[0] + 0.01 + robot.radius
    wall = Obstacle("wall", pin.SE3(np.eye(3), np.array([wall_x + 0.05, 0, 0.3])), coal.Box(0.1, 1.0, 1.0))
    mapping = MappingSettings(scale=2.0, align_rpy=(0.0, 0.0, 0.4), anchor_at_start=False,
                              workspace_min=(-2, -2, -2), workspace_max=(2, 2, 2))
    settings = TeleopSettings(mapping=mapping, link=3, passivity=False, max_force=50.0, actuator_load=False,
                              joint_limits=False, device_contact=True)
    s = TeleopSession(robot, obstacles=[wall], settings=settings)
    hand = np.array([0.0, 0.0, -0.15]) + s.mapping.direction_to_device([1.0, 0.0, 0.0]) * 0.02
    for _ in range(400):
        s.tick(HandSample(hand.copy()), applied=None)
    snap = s.snapshot()
    model = device_model(snap.primitives)
    assert list(model) == list(range(len(snap.primitives))) and model
    plane, prim = model[0], snap.primitives[0]
    expected = plane_force(prim, hand)
    rendered = max(0.0, plane.stiffness * plane.depth(hand)) * np.array(plane.normal)
    np.testing.assert_allclose(rendered, expected, rtol=1e-9, atol=1e-9)
    assert np.linalg.norm(expected) > 5.0
    # without a device the session renders everything itself: the contact term stays in;
    # handed to a device, the term keeps only its force across the planes' normals
    assert "contact" in snap.terms
    left = without_rendered(snap.terms, snap.primitives, s.mapping)["contact"]
    normals = np.array([s.mapping._align @ np.asarray(p.normal) for p in snap.primitives])  # robot axes
    assert np.linalg.norm(normals @ left[:3]) < 1e-9 * (1.0 + np.linalg.norm(snap.terms["contact"][:3]))
    np.testing.assert_allclose(left[:3] + normals.T @ np.linalg.lstsq(normals.T, snap.terms["contact"][:3], rcond=None)[0],
                               snap.terms["contact"][:3], atol=1e-9)
    np.testing.assert_array_equal(left[3:], snap.terms["contact"][3:])
    assert without_rendered(snap.terms, (), s.mapping)["contact"] is snap.terms["contact"]
    np.testing.assert_allclose(snap.device_force, s.mapping.force_to_device(sum(snap.terms.values())[:3]), atol=1e-9)


def test_device_contact_on_a_protocol_2_device_is_refused_in_one_line():
    """A v2 device cannot render the model: the session would drop the wall from the
    wrench and nobody would render it. start() says so instead."""
    from cinegen.teleop import TeleopError, TeleopSession, TeleopSettings
    from cinegen.teleop.testing import ArmRobot

    dev = SimpleNamespace(device_protocol=2)
    s = TeleopSession(ArmRobot(), dev, settings=TeleopSettings(link=3, device_contact=True))
    with pytest.raises(TeleopError, match="protocol 2; the local contact model needs protocol 3") as err:
        s.start()
    assert "\n" not in str(err.value) and not s._running


def test_set_contact_model_sends_a_new_slot_and_a_cleared_one_at_once_a_changed_one_later():
    """The teleop loop calls set_contact_model every tick: only a slot that appears or
    goes is sent there and then (decoded back through the DBC); a moved one waits for
    the reader's period; a bad slot is one line."""
    from cinegen.device.sdk import SdkApi

    class Dev(SdkApi):
        def __init__(self):
            self.sent = []

        def _send(self, name, signals):
            self.sent.append(_decode(name, signals))

    dev = Dev()
    floor = cm.Plane((0.0, 0.0, -0.19), (0.0, 0.0, 1.0), 5000.0)
    dev.set_contact_model({0: floor})
    assert [(m["slot"], m["kind"]) for m in dev.sent] == [(0, 1)] and dev.sent[0]["p_z"] == pytest.approx(-0.19, abs=1e-5)
    dev.sent.clear()
    dev.set_contact_model({0: cm.Plane((0.0, 0.0, -0.18), (0.0, 0.0, 1.0), 5000.0)})
    assert dev.sent == [] and dev.contact_model()[0].point[2] == -0.18  # the reader sends it
    ball = cm.Sphere((0.0, 0.02, -0.17), 0.02, 2000.0)
    dev.set_contact_model({1: ball})
    assert [(m["slot"], m["kind"]) for m in dev.sent] == [(0, 0), (1, 2)]  # cleared, then the new one
    with pytest.raises(cm.ContactModelError, match="slot 4 is outside 0..3") as err:
        dev.set_contact_model({4: ball})
    assert "\n" not in str(err.value) and list(dev.contact_model()) == [1]


def test_a_refresh_waits_while_the_device_lags_behind_our_wrenches_but_never_past_half_its_validity():
    """A link slower than what the host sends (QEMU's UART carries ~230 wrench frames a
    second) must not queue model refreshes behind the wrenches: at exactly
    LINK_BEHIND_WRENCHES unechoed wrenches the refresh goes out, one more and it waits
    (counted); a wait reaches half the model's validity at most, so the model never
    expires for it; and a caught-up echo sends it again at the model's period."""
    from cinegen.device.sdk import LINK_BEHIND_WRENCHES, SdkApi
    from cinegen.device.state import LinkStatistics

    class Dev(SdkApi):
        def __init__(self):
            self.sent, self.stats, self._seq, self._state = [], LinkStatistics(), 500, None

        def _send(self, name, signals):
            self.sent.append(_decode(name, signals))

    dev = Dev()
    dev._contact = {0: cm.Plane((0.0, 0.0, -0.19), (0.0, 0.0, 1.0), 5000.0)}
    period = cm.PERIOD_TICKS["fd"]
    half = 500.0 * dev._contact_validity()  # ticks (1 kHz): 22.5 for the 45 ms default
    assert half == pytest.approx(1e3 * cm.DEFAULT_VALIDITY / 2)

    def refresh(tick, lag):
        dev._refresh_contact(SimpleNamespace(seq=tick % 65536, state="forces_enabled",
                                             wrench_seq=(dev._seq - lag) % 65536))
        return len(dev.sent), dev.stats.refresh_deferred

    assert refresh(0, LINK_BEHIND_WRENCHES + 5) == (1, 0)  # the first one always goes
    assert refresh(period, LINK_BEHIND_WRENCHES) == (2, 0)
    last = period
    assert refresh(last + period, LINK_BEHIND_WRENCHES + 1) == (2, 1)
    assert refresh(last + int(half), LINK_BEHIND_WRENCHES + 1) == (2, 2)  # 22 < 22.5 ticks
    assert refresh(last + int(half) + 1, LINK_BEHIND_WRENCHES + 1) == (3, 2)  # due: sent anyway
    last += int(half) + 1
    dev._seq = 3  # the echo compared across the 16-bit wrap
    assert refresh(last + period, LINK_BEHIND_WRENCHES) == (4, 2)
    assert refresh(65530, LINK_BEHIND_WRENCHES) == (5, 2)
    assert refresh(65530 + int(half) + 1, LINK_BEHIND_WRENCHES + 1) == (6, 2)  # due across the tick wrap
