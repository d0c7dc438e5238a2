"""A simulated robot with dynamics: what `cinegen robot` drives when no real robot is there.

Plant (pinocchio, forward dynamics by ABA each 0.5 ms sub-step, semi-implicit Euler):

    M(q) ddq + C(q, dq) dq + g(q) = clip(tau_ctrl, +-effort) + tau_friction + sum_k J_k^T f_k

- inertia and gravity from the RAFF file's links, plus a rotor inertia (armature) per joint;
- joint friction: viscous b*dq and a smoothed Coulomb fc*tanh(dq/v0);
- contact with the file's obstacles and the robot's own links (coal signed distance on the
  links' convex hulls): a penalty force k*depth + c*depth-rate along the normal at the
  deepest point, which pushes back on the robot through its point Jacobian;
- a wrist force/torque sensor on the driven link: the contact wrench on that link and
  the links after it, about the tool point, world axes, plus Gaussian noise;
- its contact model (model-mediated teleoperation, contact_estimate.py): the contacts of
  those links with the obstacles as planes the tool point meets, with the penalty law's
  stiffness and damping, from `model_margin` before touching.

Controller (1 kHz): the commanded pose goes through one tracking step of the RAFF solver
(the IK of cinegen.raff.solver, joint speed limited there), and a joint impedance
law tracks its answer:

    tau_ctrl = K (q_d - q) + D (dq_d - dq) + g(q)       (gravity by RNEA)

Limits of its own: joint speed (the IK's budget), joint torque (the file's effort
limits), contact force (past `max_contact_force` the reference stops advancing and is
pulled back to where the robot is): status LIMITED says which.
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from cinegen.errors import CinegenError
from cinegen.teleop.net.contact_estimate import contact_planes
from cinegen.teleop.net.server import RobotDriver
from cinegen.teleop.robot_side import RobotCommand, RobotState, RobotStatus, pose7, se3

log = logging.getLogger(__name__)


class SimRobotError(CinegenError):
    """A robot the simulated endpoint cannot run (closed chain, no link to drive)."""


@dataclass
class SimSettings:
    period: float = 1e-3  # s, controller period
    substeps: int = 2  # plant integration steps per controller period
    bandwidth: float = 8.0  # Hz, closed-loop joint bandwidth of the impedance (K = M_ii (2 pi f)^2)
    damping_ratio: float = 1.0
    armature: float = 0.05  # kg·m^2 (kg) rotor inertia added to every joint
    viscous: float = 0.5  # N·m·s/rad joint viscous friction
    coulomb: float = 0.3  # N·m joint Coulomb friction
    coulomb_speed: float = 0.01  # rad/s, smoothing of the Coulomb term
    max_joint_speed: float = 1.0  # rad/s (m/s) of the reference
    default_effort: float = 50.0  # N·m (N) where the file gives no effort limit
    contact_stiffness: float = 1.0e4  # N/m (10 N/mm)
    contact_damping: float = 60.0  # N·s/m
    max_contact_force: float = 40.0  # N, the robot's own limit on pushing into anything
    model_margin: float = 0.01  # m: a contact enters the contact model this far before touching
    ft_noise_force: float = 0.05  # N, standard deviation per axis
    ft_noise_torque: float = 0.005  # N·m
    seed: int = 0


def driven_frame(robot, link: int | None = None) -> tuple[int, pin.SE3 | None]:
    """(frame id, placement or None) of the link the operator drives: `link`, else the
    file's first device constraint, else the robot's last link frame."""
    if link is not None:
        try:
            return robot.frame_of(link), None
        except Exception as exc:
            raise SimRobotError(f"robot has no link {link}: {exc}") from None
    devices = list(getattr(robot, "devices", []) or [])
    if devices:
        dev = devices[0]
        return robot.frame_of(dev.link), getattr(dev, "placement", None)
    names = [f.name for f in robot.model.frames if f.name.startswith("link") and f.name[4:].isdigit()]
    if not names:
        raise SimRobotError("robot has no link frames (link<N>) to drive")
    return robot.model.getFrameId(max(names, key=lambda n: int(n[4:]))), None


class SimulatedRobot(RobotDriver):
    """The simulated robot, as a `RobotDriver` the server runs (see server.py)."""

    def __init__(self, robot, obstacles=(), *, link: int | None = None, settings: SimSettings | None = None):
        from cinegen.haptics.contact import ProxyContact, convexify
        from cinegen.raff.solver import LinkTarget, Solver

        if not robot.is_tree:
            raise SimRobotError("the simulated robot runs open chains only: this robot has closed loops "
                                "(run it in-process with cinegen teleop)")
        s = self.settings = settings or SimSettings()
        self.period = s.period
        self.robot = robot
        m = self.model = pin.Model(robot.model)
        m.armature = np.full(m.nv, s.armature)
        self.data = m.createData()
        self.effort = np.where(np.isfinite(m.effortLimit) & (m.effortLimit > 0), m.effortLimit, s.default_effort)
        self.lo, self.hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
        # IK: the RAFF solver, one tracking step per tick on the driven link
        self.solver = Solver(robot, max_iterations=3, max_speed=s.max_joint_speed)
        for c in self.solver.constraints:
            if c.name.startswith("device"):
                c.active = False
        frame, placement = driven_frame(robot, link)
        axes = "xyz rx ry rz" if m.nv >= 6 else "xyz"
        self.task = self.solver.add(LinkTarget("target", frame, None, axes, placement))
        self.frame = frame
        self.placement = placement if placement is not None else pin.SE3.Identity()
        self.tool_joint = m.frames[frame].parentJoint
        # state
        self.q = np.array(robot.q0, dtype=float)
        self.dq = np.zeros(m.nv)
        self.q_d = self.q.copy()
        self.dq_d = np.zeros(m.nv)
        self.tau = np.zeros(m.nv)
        self.t = 0.0
        self.command_seq = 0
        self.status, self.reason = RobotStatus.HOLDING, "no command yet"
        self._target: pin.SE3 | None = None
        self._holding = True
        self._lock = threading.Lock()
        self._rng = np.random.default_rng(s.seed)
        # impedance gains from the diagonal of M at the start (a fixed diagonal law)
        M = pin.crba(m, self.data, self.q)
        w = 2 * math.pi * s.bandwidth
        self.K = np.diag(M).copy() * w * w
        self.D = 2 * s.damping_ratio * np.diag(M) * w
        # contact: the robot's hulls and the obstacles, as the in-process proxy builds them
        self.contact = None
        gm = self._geometry(obstacles)
        if gm is not None and len(gm.geometryObjects):
            convexify(gm)
            self.contact = ProxyContact(m, gm, q_start=self.q)
            if len(self.contact.geom.collisionPairs) == 0:
                self.contact = None
        self._below_sensor = self._subtree(self.tool_joint)
        self._model_side = self._model_sides()
        self._near: list = []  # the last sub-step's contacts within model_margin
        self._model: tuple = ()  # the contact model of the last tick (robot world frame)
        self.wrench = np.zeros(6)  # measured (noisy) at the tool
        self.true_wrench = np.zeros(6)  # the same without noise
        self.contact_force = 0.0  # N, largest magnitude of the contact forces of the last tick

    def _geometry(self, obstacles):
        from cinegen.haptics.contact import world_geometry

        return world_geometry(self.robot, obstacles)

    def _model_sides(self) -> dict[int, str]:
        """pair -> the side ("a"/"b") that is a sensed link when the other is an obstacle."""
        out = {}
        if self.contact is None:
            return out
        objs = self.contact.geom.geometryObjects
        for k, cp in enumerate(self.contact.geom.collisionPairs):
            ja, jb = objs[cp.first].parentJoint, objs[cp.second].parentJoint
            if jb == 0 and ja in self._below_sensor:
                out[k] = "a"
            elif ja == 0 and jb in self._below_sensor:
                out[k] = "b"
        return out

    def _subtree(self, joint: int) -> set[int]:
        m = self.model
        out = {joint}
        for j in range(1, m.njoints):
            k = j
            while k > 0 and k not in out:
                k = m.parents[k]
            if k in out:
                out.add(j)
        return out

    # --- RobotDriver ------------------------------------------------------------------------
    def command(self, cmd: RobotCommand) -> None:
        with self._lock:
            self.command_seq = cmd.seq
            if cmd.clutched:
                return  # indexing: the last target stays
            self._target = se3(cmd.pose)
            self._holding = False

    def hold(self, reason: str) -> None:
        with self._lock:
            if not self._holding:
                self.q_d = self.q.copy()
            self._holding = True
            self._target = None
            self.status, self.reason = RobotStatus.HOLDING, reason

    def state(self) -> RobotState:
        with self._lock:
            return RobotState(t=self.t, command_seq=self.command_seq, q=self.q.copy(), tool=self.tool_pose(),
                              status=self.status, reason=self.reason, dq=self.dq.copy(), wrench=self.wrench.copy(),
                              contact_model=self._model)

    def contact_model(self) -> tuple:
        with self._lock:
            return self._model

    def effort_now(self) -> np.ndarray:
        return self.tau.copy()

    def update(self, now: float) -> None:
        """One controller period: reference, impedance law, plant sub-steps."""
        s = self.settings
        with self._lock:
            self.t = now
            status, reason = (RobotStatus.HOLDING, self.reason) if self._holding else (RobotStatus.TRACKING, "")
            q_d_prev = self.q_d
            if not self._holding and self._target is not None:
                self.task.set_target(self._target)
                rep = self.solver.step(self.q_d, dt=s.period)
                # the reference moves at most max_joint_speed per joint (the robot's own limit)
                budget = s.max_joint_speed * s.period
                step = np.clip(rep.q - q_d_prev, -budget, budget)
                self.q_d = q_d_prev + step
                if rep.speed_limited or np.any(np.abs(rep.q - q_d_prev) > budget):
                    status, reason = RobotStatus.LIMITED, f"joint speed limited to {s.max_joint_speed:g}"
            if self.contact_force > s.max_contact_force:
                # pushing harder than allowed: the reference goes back to where the robot is
                self.q_d = self.q.copy()
                status, reason = RobotStatus.LIMITED, (f"contact force {self.contact_force:.1f} N over the "
                                                       f"limit {s.max_contact_force:g} N")
            self.dq_d = (self.q_d - q_d_prev) / s.period if not self._holding else np.zeros(self.model.nv)
            m, d = self.model, self.data
            g = pin.computeGeneralizedGravity(m, d, self.q)
            tau = self.K * (self.q_d - self.q) + self.D * (self.dq_d - self.dq) + g
            over = np.abs(tau) > self.effort
            tau = np.clip(tau, -self.effort, self.effort)
            if over.any() and status is RobotStatus.TRACKING:
                status, reason = RobotStatus.LIMITED, f"joint torque limited at joints {np.flatnonzero(over).tolist()}"
            self.tau = tau
            self.status, self.reason = status, reason
            h = s.period / s.substeps
            for _ in range(s.substeps):
                self._integrate(h)
            noise = np.r_[self._rng.normal(0.0, s.ft_noise_force, 3), self._rng.normal(0.0, s.ft_noise_torque, 3)]
            self.wrench = self.true_wrench + noise
            self._model = self._estimate_model()

    def _estimate_model(self) -> tuple:
        if not self._near:
            return ()
        s = self.settings
        return contact_planes(self._near, self._model_side.get, self.tool_pose()[:3], s.contact_stiffness,
                              s.contact_damping, margin=s.model_margin)

    def _integrate(self, h: float) -> None:
        s, m, d = self.settings, self.model, self.data
        tau_f = -s.viscous * self.dq - s.coulomb * np.tanh(self.dq / s.coulomb_speed)
        tau_c = self._contact_torques()
        ddq = pin.aba(m, d, self.q, self.dq, self.tau + tau_f + tau_c)
        self.dq = self.dq + h * ddq
        self.q = pin.integrate(m, self.q, h * self.dq)
        # joint stops: a joint at its limit stays there, its velocity into it is lost
        lo_hit, hi_hit = self.q < self.lo, self.q > self.hi
        if lo_hit.any() or hi_hit.any():
            self.q = np.clip(self.q, self.lo, self.hi)
            self.dq = np.where((lo_hit & (self.dq < 0)) | (hi_hit & (self.dq > 0)), 0.0, self.dq)

    def _contact_torques(self) -> np.ndarray:
        s, m = self.settings, self.model
        tau = np.zeros(m.nv)
        self.true_wrench = np.zeros(6)
        self.contact_force = 0.0
        if self.contact is None:
            return tau
        pc = self.contact
        near = pc.distances(self.q, cutoff=s.model_margin)
        self._near = [c for c in near if c.distance < s.model_margin and c.pair in self._model_side]
        contacts = [c for c in near if c.distance < 0.0]
        if not contacts:
            return tau
        pin.forwardKinematics(m, pc.data, self.q, self.dq)
        pin.computeJointJacobians(m, pc.data, self.q)
        tool = pc.data.oMi[self.tool_joint] * m.frames[self.frame].placement * self.placement
        objs = pc.geom.geometryObjects
        for c in contacts:
            cp = pc.geom.collisionPairs[c.pair]
            ja, jb = objs[cp.first].parentJoint, objs[cp.second].parentJoint
            # relative normal velocity of the two points (penetration rate)
            va = self._point_jacobian(ja, c.point_a) @ self.dq
            vb = self._point_jacobian(jb, c.point_b) @ self.dq
            rate = float(c.normal @ (va - vb))  # > 0: a moves further into b
            mag = max(0.0, s.contact_stiffness * (-c.distance) + s.contact_damping * rate)
            f_a = -mag * c.normal  # pushes a out of b
            self.contact_force = max(self.contact_force, mag)
            for joint, point, f in ((ja, c.point_a, f_a), (jb, c.point_b, -f_a)):
                if joint == 0:
                    continue
                tau += self._point_jacobian(joint, point).T @ f
                if joint in self._below_sensor:
                    self.true_wrench[:3] += f
                    self.true_wrench[3:] += np.cross(point - tool.translation, f)
        return tau

    def _point_jacobian(self, joint: int, point: np.ndarray) -> np.ndarray:
        return self.contact._point_jacobian(joint, point) if joint else np.zeros((3, self.model.nv))

    def tool_pose(self) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return pose7(self.data.oMf[self.frame] * self.placement)
