"""The robot endpoint without a network: the command gate's limits at their exact values,
the server's hold on a virtual clock, and the simulated robot against closed forms
(gravity held by RNEA, a penalty contact's force = stiffness x depth, the F/T sensor)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cinegen import raff
from cinegen.teleop.net.fake_zenoh import FakeSession, Sample
from cinegen.teleop.net.server import CommandGate, RobotDriver, RobotServer
from cinegen.teleop.net.simrobot import SimSettings, SimulatedRobot
from cinegen.teleop.robot_side import RobotCommand, RobotState, RobotStatus

POSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def cmd(seq, t):
    return RobotCommand(seq=seq, t=t, pose=POSE)


def test_stale_bound_at_its_exact_value_both_sides():
    gate = CommandGate(stale_after=0.125)
    assert gate.admit(cmd(1, 1.0), now=1.0)  # best delay 0
    assert gate.admit(cmd(2, 1.0), now=1.125)  # exactly stale_after late: used
    assert not gate.admit(cmd(3, 1.0), now=np.nextafter(1.125, 2.0))  # one ulp later: stale
    assert gate.counters.stale == 1 and gate.counters.applied == 2


def test_clock_offset_cancels():
    gate = CommandGate(stale_after=0.05)
    # the operator's clock is 1000 s ahead: every delay is -1000 + transit
    assert gate.admit(cmd(1, 2000.0), now=1000.01)
    assert gate.admit(cmd(2, 2000.1), now=1000.11)
    assert not gate.admit(cmd(3, 2000.2), now=1000.31)  # 0.1 s later than the best: stale


def test_out_of_order_and_duplicates_are_dropped_and_counted():
    gate = CommandGate()
    assert gate.admit(cmd(5, 0.0), 0.0)
    assert not gate.admit(cmd(5, 0.0), 0.0)  # duplicate
    assert not gate.admit(cmd(4, 0.0), 0.0)  # older
    assert gate.admit(cmd(6, 0.0), 0.0)
    assert gate.counters.out_of_order == 2 and gate.last_seq == 6


def test_sequence_wraps_modulo_2_32():
    gate = CommandGate()
    assert gate.admit(cmd(2**32 - 1, 0.0), 0.0)
    assert gate.admit(cmd(0, 0.0), 0.0)  # wrapped: newer
    assert not gate.admit(cmd(2**31, 0.0), 0.0)  # half the range ahead: not newer
    assert gate.admit(cmd(2**31 - 1, 0.0), 0.0)


def op_cmd(operator, seq, t, release=False):
    return RobotCommand(seq=seq, t=t, pose=POSE, operator=operator, release=release)


def test_one_operator_controls_another_is_refused_until_the_lease_runs_out_exactly():
    gate = CommandGate(lease=0.5)
    assert gate.admit(op_cmd("alice", 500, 10.0), now=10.0) and gate.controller == "alice"
    assert not gate.admit(op_cmd("bob", 1, 10.0), now=10.0)  # alice is live
    assert not gate.admit(op_cmd("bob", 2, 10.5), now=10.5)  # exactly the lease after alice's last: still hers
    assert gate.counters.not_controller == 2
    # one ulp past the lease: the robot is free and bob's stream starts at his own seq 3,
    # which is "older" than alice's 500 but is his first
    assert gate.admit(op_cmd("bob", 3, 10.5), now=np.nextafter(10.5, 11.0))
    assert gate.controller == "bob" and gate.counters.claims == 2 and gate.last_seq == 3
    assert not gate.admit(op_cmd("alice", 501, 10.6), now=10.6)  # now she is the one refused


def test_the_status_shows_a_silent_controller_until_its_lease_ends_exactly():
    gate = CommandGate(lease=0.5)
    assert gate.holder(0.0) is None  # free before any command
    assert gate.admit(op_cmd("alice", 1, 3.0), now=3.0)
    assert gate.holder(3.5) == "alice"  # exactly the lease: still hers
    assert gate.holder(np.nextafter(3.5, 4.0)) is None  # one ulp past: anyone may take it (what others see)
    assert gate.controller == "alice" and gate.admit(op_cmd("alice", 2, 9.0), now=9.0)  # and she may resume


def test_a_release_hands_control_over_at_once_and_the_next_operator_has_his_own_clock():
    gate = CommandGate(stale_after=0.1)
    for k in range(1, 101):
        assert gate.admit(op_cmd("alice", k, 1000.0 + k * 1e-3), now=5.0 + k * 1e-3)  # her clock: 995 s ahead
    assert gate.admit(op_cmd("alice", 101, 1000.101, release=True), now=5.101)
    assert gate.controller is None
    # bob's clock is 995 s behind alice's: judged against his own best delay, not hers
    # (against hers his commands would be 995 s stale), and his seq 1 is his first
    assert gate.admit(op_cmd("bob", 1, 5.0), now=5.102) and gate.controller == "bob"
    assert gate.admit(op_cmd("bob", 2, 5.001), now=5.103)
    assert not gate.admit(op_cmd("bob", 3, 5.002), now=5.104 + 0.1 + 1e-6)  # stale by his own measure
    assert gate.counters.claims == 2 and gate.counters.stale == 1 and gate.counters.out_of_order == 0


def test_a_refused_operator_does_not_extend_the_controllers_lease():
    gate = CommandGate(lease=0.5)
    assert gate.admit(op_cmd("alice", 1, 0.0), now=0.0)
    for k in range(1, 60):  # bob keeps sending for 0.59 s: alice's lease runs from her own last command
        gate.admit(op_cmd("bob", k, k * 0.01), now=k * 0.01)
    assert gate.controller == "bob" and gate.counters.not_controller == 50  # refused up to t = 0.50 inclusive


class _Driver(RobotDriver):
    def __init__(self):
        self.commands, self.holds, self.t = [], [], 0.0

    def command(self, c):
        self.commands.append(c.seq)

    def hold(self, reason):
        self.holds.append((self.t, reason))

    def update(self, now):
        self.t = now

    def state(self):
        return RobotState(t=self.t, command_seq=self.commands[-1] if self.commands else 0, q=np.zeros(2), tool=POSE)


def test_server_holds_one_period_after_the_silence_timeout_exactly():
    from cinegen.teleop.net import wire

    now = [0.0]
    session, driver = FakeSession(), _Driver()
    tick = 2.0**-10  # virtual 1 ms ticks, binary-exact, so one lands on the timeout itself
    server = RobotServer(driver, session, "r", silence_timeout=48 * tick, clock=lambda: now[0])
    cb = session.callbacks["cinegen/v1/r/cmd/pose"]
    cb(Sample(wire.encode_command_pose(RobotCommand(seq=1, t=0.0, pose=POSE))))
    for k in range(200):
        now[0] = k * tick
        server._tick()
        if driver.holds:
            break
    # the last command arrived at 0: silence of exactly the timeout is allowed, the tick after holds
    assert driver.commands == [1]
    assert server.silent_since == 0.0
    assert server.hold_at == 49 * tick
    assert "operator silent" in driver.holds[0][1] and server.counters().holds == 1
    # the status message says so, with the robot-clock times
    status = [d for k, d in session.puts if k.endswith("state/status")]
    assert status, "the state was published"


def test_server_holds_when_the_controller_hands_over_and_says_who_controls():
    from cinegen.teleop.net import wire

    now = [0.0]
    session, driver = FakeSession(), _Driver()
    server = RobotServer(driver, session, "r", clock=lambda: now[0], state_every=1)
    cb = session.callbacks["cinegen/v1/r/cmd/pose"]

    def status():
        return wire.decode_status([d for k, d in session.puts if k.endswith("state/status")][-1]).values

    cb(Sample(wire.encode_command_pose(op_cmd("alice", 7, 0.0))))
    server._tick()
    assert driver.commands == [7] and status()["controller"] == "alice"
    cb(Sample(wire.encode_command_pose(op_cmd("bob", 1, 0.0))))  # refused: alice controls
    now[0] = 1e-3
    server._tick()
    assert driver.commands == [7] and status()["not_controller"] == "1"
    cb(Sample(wire.encode_command_pose(op_cmd("alice", 8, 2e-3, release=True))))
    now[0] = 2e-3
    server._tick()
    assert driver.commands == [7, 8] and "alice handed control back" in driver.holds[-1][1]
    assert status()["controller"] == ""  # free
    cb(Sample(wire.encode_command_pose(op_cmd("bob", 2, 3e-3))))
    now[0] = 3e-3
    server._tick()
    assert driver.commands == [7, 8, 2] and status()["controller"] == "bob" and status()["claims"] == "2"


def test_server_drops_garbage_and_counts_it():
    session, driver = FakeSession(), _Driver()
    server = RobotServer(driver, session, "r", clock=lambda: 0.0)
    session.callbacks["cinegen/v1/r/cmd/pose"](Sample(b"\x00\x01\x00\x00garbage"))
    assert server.counters().malformed == 1 and server.counters().applied == 0


# --- the simulated robot ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def workcell():
    return raff.load(raff.example("industrial_6r"))


def _run(sim, n, t0=0.0, target=None, seq0=0):
    for k in range(n):
        if target is not None:
            sim.command(RobotCommand(seq=seq0 + k + 1, t=t0 + k * sim.period, pose=target(k)))
        sim.update(t0 + k * sim.period)


def test_gravity_is_held_by_the_impedance_law(workcell):
    sim = SimulatedRobot(workcell.robots["puma"], (), settings=SimSettings(ft_noise_force=0, ft_noise_torque=0))
    q0 = sim.q.copy()
    _run(sim, 300)
    assert np.abs(sim.q - q0).max() < 1e-9  # g(q) from RNEA cancels the plant's gravity
    # with gravity compensation removed, the arm sags by g/K per joint (small-motion closed form)
    sim2 = SimulatedRobot(workcell.robots["puma"], (), settings=SimSettings(ft_noise_force=0, ft_noise_torque=0,
                                                                          coulomb=0.0))
    g = pin.computeGeneralizedGravity(sim2.model, sim2.data, q0)
    sim2.effort = np.full(sim2.model.nv, 1e6)
    orig = pin.computeGeneralizedGravity
    try:
        pin.computeGeneralizedGravity = lambda m, d, q: np.zeros(m.nv)
        import cinegen.teleop.net.simrobot as sr
        sr.pin.computeGeneralizedGravity = pin.computeGeneralizedGravity
        _run(sim2, 3000)
    finally:
        pin.computeGeneralizedGravity = orig
    sag = sim2.q - q0
    np.testing.assert_allclose(sag, -g / sim2.K, rtol=0.05, atol=2e-4)


def test_tracks_a_commanded_pose_and_reports_its_limits(workcell):
    sim = SimulatedRobot(workcell.robots["puma"], (), settings=SimSettings(ft_noise_force=0, ft_noise_torque=0))
    p0 = sim.tool_pose()
    goal = p0.copy()
    goal[2] += 0.02
    _run(sim, 1500, target=lambda k: goal)
    assert np.linalg.norm(sim.tool_pose()[:3] - goal[:3]) < 1e-4
    assert sim.status is RobotStatus.TRACKING
    # a far target: the reference moves at the joint speed limit, and says so
    far = p0.copy()
    far[0] -= 0.3
    _run(sim, 50, t0=2.0, target=lambda k: far, seq0=2000)
    assert sim.status is RobotStatus.LIMITED and "speed" in sim.reason
    assert np.abs(sim.dq_d).max() <= sim.settings.max_joint_speed * (1 + 1e-6)


def _sphere_world(center, radius):
    from cinegen.raff.model import Obstacle

    return [Obstacle(name="ball", shape="sphere", size=(radius,), placement=pin.SE3(np.eye(3), np.asarray(center)))]


def test_contact_pushes_back_with_stiffness_times_depth(workcell):
    robot = workcell.robots["puma"]
    s = SimSettings(ft_noise_force=0.0, ft_noise_torque=0.0, max_contact_force=1e9)
    r = 0.05
    probe = SimulatedRobot(robot, _sphere_world([0.0, 0.0, -5.0], r), settings=s)
    flange = [c for c in probe.contact.distances(probe.q, cutoff=np.inf) if c.name_a == "link6_geom"][0]
    # a ball 1 mm under the flange's lowest point; the operator asks for 2 cm further down
    sim = SimulatedRobot(robot, _sphere_world(flange.point_a - np.array([0, 0, r + 1e-3]), r), settings=s)
    goal = sim.tool_pose()
    goal[2] -= 0.02
    _run(sim, 2500, target=lambda k: goal)
    ds = [c for c in sim.contact.distances(sim.q, cutoff=np.inf) if c.distance < 0]
    assert ds and all("ball" in c.name_b for c in ds), "the robot rests on the ball"
    assert np.abs(sim.dq).max() < 1e-3
    # static equilibrium, from the closed form: the impedance spring's torque is balanced by
    # the penalty forces k*depth along each normal through the point Jacobians (gravity is
    # compensated exactly and friction is zero at rest)
    m, d = sim.model, sim.model.createData()
    pin.computeJointJacobians(m, d, sim.q)
    tau_contact = np.zeros(m.nv)
    f_sensor = np.zeros(3)
    for c in ds:
        joint = sim.contact.geom.geometryObjects[sim.contact.geom.collisionPairs[c.pair].first].parentJoint
        j = pin.getJointJacobian(m, d, joint, pin.LOCAL_WORLD_ALIGNED)
        lever = c.point_a - d.oMi[joint].translation
        jp = j[:3] - np.cross(lever, j[3:].T).T
        f = s.contact_stiffness * (-c.distance) * -c.normal
        tau_contact += jp.T @ f
        if joint == sim.tool_joint:
            f_sensor += f
    tau_spring = sim.K * (sim.q_d - sim.q) - sim.D * sim.dq
    np.testing.assert_allclose(tau_spring + tau_contact, 0.0, atol=0.02 * np.abs(tau_spring).max())
    assert 5.0 < np.linalg.norm(f_sensor)  # a real push: several newtons
    # the wrist sensor measures the contact force on the flange (noise off here)
    np.testing.assert_allclose(sim.wrench[:3], f_sensor, rtol=0.02, atol=0.05)


def test_contact_force_limit_stops_the_push(workcell):
    robot = workcell.robots["puma"]
    s = SimSettings(ft_noise_force=0.0, ft_noise_torque=0.0, max_contact_force=5.0)
    r = 0.05
    probe = SimulatedRobot(robot, _sphere_world([0.0, 0.0, -5.0], r), settings=s)
    flange = [c for c in probe.contact.distances(probe.q, cutoff=np.inf) if c.name_a == "link6_geom"][0]
    sim = SimulatedRobot(robot, _sphere_world(flange.point_a - np.array([0, 0, r + 1e-3]), r), settings=s)
    start = sim.tool_pose()
    peak, final, limited = 0.0, 0.0, False
    for k in range(1500):  # the operator pushes down at 5 cm/s, to 5 cm into the ball
        goal = start.copy()
        goal[2] -= min(0.05, 0.05 * k * 1e-3)
        sim.command(RobotCommand(seq=k + 1, t=k * 1e-3, pose=goal))
        sim.update(k * 1e-3)
        peak = max(peak, sim.contact_force)
        limited |= sim.status is RobotStatus.LIMITED and "contact force" in sim.reason
    final = np.linalg.norm(sim.wrench[:3])
    assert limited
    # the reference stops where the force passes the limit: what remains is the one
    # period of overshoot; an unlimited push to 5 cm would rest near 50 N... and more
    assert peak < 2.5 * s.max_contact_force and final < 1.2 * s.max_contact_force  # measured: 10.1 N peak at 5 N


def test_ft_sensor_noise_has_the_set_deviation(workcell):
    sim = SimulatedRobot(workcell.robots["puma"], (), settings=SimSettings(ft_noise_force=0.05, ft_noise_torque=0.005))
    samples = []
    for k in range(2000):
        sim.update(k * 1e-3)
        samples.append(sim.wrench.copy())
    sd = np.std(samples, axis=0)
    np.testing.assert_allclose(sd[:3], 0.05, rtol=0.1)
    np.testing.assert_allclose(sd[3:], 0.005, rtol=0.1)


def test_closed_chains_are_refused_in_one_line():
    from cinegen.teleop.net.simrobot import SimRobotError

    w = raff.load(raff.example("minidelta"))
    with pytest.raises(SimRobotError, match="closed loops"):
        SimulatedRobot(next(iter(w.robots.values())), ())


def test_a_ramp_at_0_2_m_s_is_tracked_within_the_friction_offset_of_the_closed_form(workcell):
    """#19's tracking row in-process: the commanded pose moves the tool at 0.2 m/s along z
    (a straight line, after a 0.2 s speed ramp); once the motion is steady, the tool's error
    against the command equals its closed form: at dq = dq_d the impedance law's spring
    balances the joint friction alone (gravity is compensated, the reference's velocity is
    fed forward through D), q_d - q = K^-1 (b dq + fc tanh(dq / v0)), seen at the tool
    through its Jacobian; plus one period of path, since a state's tool is the plant after
    the tick (t + period) against the command of tick t. A law that drops the velocity
    feedforward lags by D v / K per joint (2 zeta v / omega: 8 mm at the tool here) and
    fails this, as does any lag of the reference itself."""
    sim = SimulatedRobot(workcell.robots["puma"], (), settings=SimSettings(ft_noise_force=0, ft_noise_torque=0))
    s, period = sim.settings, sim.period
    v, ramp, u = 0.2, 0.2, np.array([0.0, 0.0, 1.0])
    p0 = sim.tool_pose()
    d = sim.model.createData()
    worst = 0.0
    for k in range(600):
        t = k * period
        p = p0.copy()
        p[:3] += u * (v * t * t / (2 * ramp) if t < ramp else v * (ramp / 2 + t - ramp))
        sim.command(RobotCommand(seq=k + 1, t=t, pose=p))
        sim.update(t)
        if t < 0.35:  # the speed ramp and the impedance's settling (8 Hz, critically damped)
            continue
        assert sim.status is RobotStatus.TRACKING
        err = sim.tool_pose()[:3] - p[:3]
        pin.computeJointJacobians(sim.model, d, sim.q)
        pin.framesForwardKinematics(sim.model, d, sim.q)
        jac = pin.getFrameJacobian(sim.model, d, sim.frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(jac @ sim.dq, v * u, atol=2e-3)  # the tool moves at the commanded speed
        friction = s.viscous * sim.dq + s.coulomb * np.tanh(sim.dq / s.coulomb_speed)
        expected = -jac @ (friction / sim.K) + v * u * period
        np.testing.assert_allclose(err, expected, atol=2e-5)  # 20 µm: the Coriolis and inertia terms left out
        worst = max(worst, float(np.linalg.norm(err)))
    assert 1e-4 < worst < 0.5e-3  # 0.23 mm: well inside #19's 2 mm
