"""The tracking step's shortcuts give the same answers as the plain computation:
the constant-velocity predictor adds no null-space motion, the split refresh of the
reused inverse (Jacobians at the end of one tick, decomposition at the start of the next)
builds the inverse of the Jacobians at the refresh state, and q ⊕ v on all-1-DOF models
is pinocchio's integrate followed by the limits."""

import numpy as np
import pinocchio as pin
import pytest

from cinegen import raff
from cinegen.raff.solver import LinkTarget, Solver, close_loops, models
from cinegen.raff.solver.robot import loop_constraints


def _raff(name):
    return next(iter(raff.load(raff.example(name)).robots.values()))


def _circle(start, radius, i, dt=1e-3):
    t = i * dt
    return pin.SE3(start.rotation, start.translation + radius * np.array([np.cos(2 * np.pi * t) - 1, np.sin(2 * np.pi * t), 0.0]))


def _panda_tracking(predict, steps=300):
    robot, tool = models.urdf_arm("panda")
    m = robot.model
    q = 0.5 * (m.lowerPositionLimit + m.upperPositionLimit)
    q[3] -= 0.5  # off the mid-range pose, elbow bent
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    start = d.oMf[tool].copy()
    task = LinkTarget("tool", tool, start)
    solver = Solver(robot, [task], predict=predict)
    out = []
    for i in range(1, steps + 1):
        task.set_target(_circle(start, 0.03, i))
        rep = solver.step(q, dt=1e-3)
        out.append((q.copy(), rep))
        q = rep.q
    return robot, tool, out


def test_predictor_keeps_each_redundant_step_in_the_row_space_and_saves_iterations():
    robot, tool, with_pred = _panda_tracking(True)
    _, _, without = _panda_tracking(False)
    m, d = robot.model, robot.model.createData()
    for q_in, rep in with_pred[20:]:
        assert rep.task_reached
        # the independent truth: the null space of pinocchio's 6x7 frame Jacobian at the
        # state the step started from (SVD by numpy); minimum joint speed = no motion in it
        jac = pin.computeFrameJacobian(m, d, q_in, tool, pin.LOCAL)
        null = np.linalg.svd(jac)[2][-1]
        assert abs(null @ rep.dq) < 2e-3 * np.linalg.norm(rep.dq)
    # the same trajectory without the predictor: the same states, within the tolerances
    drift = max(np.abs(a[1].q - b[1].q).max() for a, b in zip(with_pred, without))
    assert drift < 1e-5
    its = [sum(r.iterations for _, r in run[20:]) for run in (with_pred, without)]
    assert its[0] < 0.8 * its[1]


def test_split_refresh_builds_the_hierarchical_inverse_of_the_jacobians_at_the_refresh_state():
    robot = _raff("haptic_device")
    q = close_loops(robot, robot.q0)
    frame = robot.frame_of(5)
    task = LinkTarget("hand", frame, None, "xyz")
    solver = Solver(robot, loop_constraints(robot) + [task])
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, q)
    start = d.oMf[frame].copy()
    refreshed = 0
    for i in range(1, 60):
        task.set_target(_circle(start, 0.01, i))
        pending = solver._pending
        q = solver.step(q, dt=1e-3).q
        cache = solver._cache
        if pending is None or cache is None or cache[4] is not pending[1]:
            continue
        refreshed += 1
        # independent rebuild at the refresh state: every constraint's Jacobian from
        # pinocchio, numpy pseudo-inverses, A = [P1 − P2·J2·P1, P2] with P2 = (J2·N1)⁺
        qr = cache[4]
        pin.computeJointJacobians(solver.model, solver.data, qr)
        j1 = np.vstack([c.compute(solver.model, solver.data, qr)[1] for c in solver._hard])
        j2 = task.compute(solver.model, solver.data, qr)[1]
        p1 = np.linalg.pinv(j1)
        n1 = np.eye(j1.shape[1]) - p1 @ j1
        p2 = np.linalg.pinv(j2 @ n1)
        want = np.hstack([p1 - p2 @ j2 @ p1, p2])
        assert np.abs(cache[1] - want).max() < 1e-8 * max(1.0, np.abs(want).max())
        assert np.abs(cache[5] - want @ np.vstack([j1, j2])).max() < 1e-8
    assert refreshed >= 5


@pytest.mark.parametrize("name", ["haptic_device", "minidelta", "ur5", "planar_3rrr"])
def test_vector_space_integration_equals_pinocchio_integrate_then_the_limits(name):
    robot = _raff(name)
    solver = Solver(robot)
    m = solver.model
    assert solver._vector_space == all(m.nqs[j] == 1 and m.nvs[j] == 1 for j in range(1, m.njoints))
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = solver.random_configuration(rng)
        v = rng.normal(scale=rng.choice([1e-3, 0.5, 4.0]), size=m.nv)
        got, clipped = solver._integrate(q, v)
        want = pin.integrate(m, q, v)
        x = want[solver.lim_q]
        want[solver.lim_q] = np.clip(x, solver.lim_lo, solver.lim_hi)
        want[solver.wrap_q] = solver.wrap_lo + np.mod(want[solver.wrap_q] - solver.wrap_lo, 2 * np.pi)
        assert clipped == bool((x < solver.lim_lo).any() or (x > solver.lim_hi).any())
        # wrapped angles may differ by one turn at the very edge: compare as angles
        diff = got - want
        diff[solver.wrap_q] = (diff[solver.wrap_q] + np.pi) % (2 * np.pi) - np.pi
        assert np.abs(diff).max() < 1e-12


def test_regular_hard_level_shortcut_is_numpys_pseudo_inverse_and_declines_near_singularity():
    from cinegen.raff.solver.dls import Damping, pinv_if_regular

    rng = np.random.default_rng(8)
    damping = Damping()
    for _ in range(20):
        u, _, vt = np.linalg.svd(rng.normal(size=(12, 18)), full_matrices=False)
        sig = rng.uniform(0.02, 3.0, 12)
        jac = (u * sig) @ vt
        got = pinv_if_regular(jac, damping)
        assert np.abs(got.pinv - np.linalg.pinv(jac)).max() < 1e-9
        assert np.allclose(got.s, np.sort(sig)[::-1], rtol=1e-9) and got.rank == 12
        sig[rng.integers(12)] = 0.5 * damping.epsilon  # one σ below ε: damping is needed
        assert pinv_if_regular((u * sig) @ vt, damping) is None


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_a_target_that_stops_is_held_at_a_fixed_point_not_dithered_by_the_predictor(name):
    robot, tool = models.urdf_arm(name)
    m = robot.model
    if name == "panda":
        q = 0.5 * (m.lowerPositionLimit + m.upperPositionLimit)
        q[3] -= 0.5
    else:  # (the UR5's mid-range pose is its stretched-up singularity)
        q = np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.2])
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    start = d.oMf[tool].copy()
    task = LinkTarget("tool", tool, start)
    solver = Solver(robot, [task])
    for i in range(1, 201):  # the target moves, then stops where it is
        task.set_target(_circle(start, 0.03, i))
        q = solver.step(q, dt=1e-3).q
    states = []
    for _ in range(300):
        rep = solver.step(q, dt=1e-3)
        states.append(rep.q)
        q = rep.q
    assert rep.task_reached
    # once converged the answer is the state it was given: no joint moves at all
    last = np.array(states[-50:])
    assert np.abs(np.diff(last, axis=0)).max() == 0.0, np.abs(np.diff(last, axis=0)).max()
