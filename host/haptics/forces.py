"""Reaction forces felt by the operator, computed every 1 kHz tick in the robot task space.

Each term is a small class with one `wrench(...)` method returning a 6-vector
[force (N); torque (N·m)] at the robot's device-attached frame, in world axes. Terms that
depend on the configuration are potentials V(q) (barriers that start at a margin and
grow smoothly), so they are conservative: the operator gets back no more energy than
he put in, and the passivity controller has nothing to fix in them. The joint-space
gradient maps to the task through the transposed pseudo-inverse of the task Jacobian
(F = -J^{+T} dV/dq), the least-squares wrench whose virtual work matches dV.

- SingularityResistance: damping along the solver's singular direction as sigma_min
  falls below a threshold (viscous, so passive by construction).
- ActuatorLoad: joint torques from pinocchio's RNEA with the RAFF masses against the
  effort limits; barrier on |tau_i|/tau_max_i beyond a margin.
- JointLimitBarrier: barrier on the distance to position limits.
- WorkspaceBarrier: barrier on the mapped target outside the workspace box.
- saturate(): the sum limited to the device's force and torque range, direction kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin


def smoothstep(s: np.ndarray | float) -> np.ndarray | float:
    """C1 ramp 0 -> 1 on [0, 1] (3s^2 - 2s^3), clamped outside."""
    s = np.minimum(np.maximum(s, 0.0), 1.0)  # (np.clip costs ~10 us on small inputs)
    return s * s * (3.0 - 2.0 * s)


def barrier(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """V(p) = p^3/3 for p >= 0 (p = normalised penetration into a margin), and dV/dp.

    Zero value, slope and curvature at the margin: the force grows smoothly from 0."""
    p = np.maximum(p, 0.0)
    return p**3 / 3.0, p**2


def task_pinv(jacobian: np.ndarray, damping: float = 1e-4) -> np.ndarray:
    """Damped pseudo-inverse J^+ (nv x 6) of a task Jacobian (6 x nv)."""
    j = np.asarray(jacobian)
    return j.T @ np.linalg.inv(j @ j.T + damping * np.eye(j.shape[0]))


def joint_gradient_to_wrench(grad_q: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """-J^{+T} grad: the task wrench of a joint-space potential gradient."""
    return -task_pinv(jacobian).T @ grad_q


def limit_with_offset(force: np.ndarray, offset: np.ndarray, limit: float) -> np.ndarray:
    """The largest s*force (0 <= s <= 1, direction kept) with |s*force + offset| <= limit.

    The device adds its own gravity compensation (`offset`) to the host's command and
    clips the sum at its force limit; a command kept inside the remaining budget is
    never clipped (a clipped one is work the passivity observer counts but never done)."""
    f = np.asarray(force, dtype=float)
    g = np.asarray(offset, dtype=float)
    if float((f + g) @ (f + g)) <= limit * limit:
        return f.copy()
    a, b, c = float(f @ f), 2.0 * float(f @ g), float(g @ g) - limit * limit
    if a == 0.0 or c >= 0.0:  # nothing to scale, or the offset alone is at the limit
        return np.zeros_like(f)
    s = (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)  # c < 0: one positive root
    return f * min(max(s, 0.0), 1.0)


def saturate(wrench: np.ndarray, max_force: float, max_torque: float) -> np.ndarray:
    """Scale force and torque parts separately into the device range, keeping direction."""
    w = np.asarray(wrench, dtype=float).copy()
    for sl, lim in ((slice(0, 3), max_force), (slice(3, 6), max_torque)):
        n = math.sqrt(float(w[sl] @ w[sl]))
        if n > lim > 0:
            w[sl] *= lim / n
    return w


@dataclass
class SingularityResistance:
    """F = -b_max * smoothstep((sigma0 - sigma)/sigma0) * (u . v) u along the singular direction u."""

    sigma_threshold: float = 0.05
    max_damping: float = 40.0  # N·s/m at sigma = 0 (robot side)
    rotation_damping: float = 0.5  # N·m·s/rad

    def gain(self, sigma_min: float) -> float:
        s = min(max((self.sigma_threshold - float(sigma_min)) / self.sigma_threshold, 0.0), 1.0)
        return s * s * (3.0 - 2.0 * s)  # smoothstep, in plain floats (called every tick)

    def wrench(self, sigma_min: float, direction: np.ndarray, task_velocity: np.ndarray,
               damping_cap: float | None = None, force_cap: float | None = None) -> np.ndarray:
        """Damping on the velocity component along u only: zero at rest and for motion
        across u, whatever sigma is. damping_cap (N·s/m) and force_cap (N) bound it
        (the session sets them from what the device port tolerates)."""
        u = np.zeros(6)
        d = np.asarray(direction, dtype=float)
        u[: d.size] = d
        n = math.sqrt(float(u @ u))
        if n == 0.0 or sigma_min >= self.sigma_threshold:
            return np.zeros(6)
        u /= n
        bt = self.max_damping if damping_cap is None else min(self.max_damping, damping_cap)
        b = np.array([bt] * 3 + [self.rotation_damping] * 3)
        v = np.zeros(6)
        tv = np.asarray(task_velocity, dtype=float)
        v[: tv.size] = tv
        w = -self.gain(sigma_min) * float(np.dot(u * b, v)) * u
        if force_cap is not None:
            n = math.sqrt(float(w[:3] @ w[:3]))
            if n > force_cap:
                w *= force_cap / n
        return w


@dataclass
class ActuatorLoad:
    """Barrier on joint effort: V = k sum barrier((|tau_i|/tau_max_i - r0)/(1 - r0)).

    tau from pinocchio's RNEA at (q, v, a) with the model's inertias (RAFF masses); its
    derivative dtau/dq from pinocchio's RNEA derivatives, so the felt force pushes away
    from configurations that overload an actuator.
    """

    model: pin.Model
    margin_ratio: float = 0.7  # resistance starts at 70 % of the torque limit
    stiffness: float = 2.0  # J per unit of barrier

    def __post_init__(self) -> None:
        self.data = self.model.createData()
        self._zero_v = np.zeros(self.model.nv)  # v = a = 0 (pinocchio only reads them)
        eff = np.asarray(self.model.effortLimit, dtype=float)
        self.limit = np.where((eff > 0) & np.isfinite(eff), eff, np.inf)

    def torques(self, q, v=None, a=None) -> np.ndarray:
        v = np.zeros(self.model.nv) if v is None else v
        a = np.zeros(self.model.nv) if a is None else a
        return pin.rnea(self.model, self.data, q, v, a).copy()

    def energy_and_gradient(self, q, v=None, a=None) -> tuple[float, np.ndarray, np.ndarray]:
        if v is None or a is None:
            zero = self._zero_v if self._zero_v.size == self.model.nv else np.zeros(self.model.nv)
            v = zero if v is None else v
            a = zero if a is None else a
        dtau_dq, _, _ = pin.computeRNEADerivatives(self.model, self.data, q, v, a)
        tau = self.data.tau.copy()
        r = np.abs(tau) / self.limit
        p = (r - self.margin_ratio) / (1.0 - self.margin_ratio)
        if (p <= 0.0).all():  # every actuator below the margin (the usual tick): V = 0, dV = 0 (nan: not here)
            return 0.0, np.zeros(self.model.nv), r
        val, dval = barrier(p)
        # d p_i / dq = sign(tau_i) dtau_i/dq / (tau_max_i (1 - r0))
        coeff = dval * np.sign(tau) / (self.limit * (1.0 - self.margin_ratio))
        coeff[~np.isfinite(coeff)] = 0.0
        return self.stiffness * float(val.sum()), self.stiffness * (coeff @ dtau_dq), r

    def wrench(self, q, jacobian, v=None, a=None) -> np.ndarray:
        _, g, _ = self.energy_and_gradient(q, v, a)
        return joint_gradient_to_wrench(g, jacobian)


@dataclass
class JointLimitBarrier:
    """V = k sum barrier(penetration into the last `margin` fraction of each joint range)."""

    model: pin.Model
    margin: float = 0.1
    stiffness: float = 1.0

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.model.lowerPositionLimit), np.asarray(self.model.upperPositionLimit)
        # revolute/prismatic joints with finite limits: nq index == nv index for those
        self.idx_q, self.idx_v = [], []
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            if jm.nq == 1 and jm.nv == 1 and np.isfinite(lo[jm.idx_q]) and np.isfinite(hi[jm.idx_q]) and hi[jm.idx_q] > lo[jm.idx_q]:
                self.idx_q.append(jm.idx_q)
                self.idx_v.append(jm.idx_v)
        self.lo, self.hi = lo[self.idx_q], hi[self.idx_q]

    def energy_and_gradient(self, q) -> tuple[float, np.ndarray]:
        g = np.zeros(self.model.nv)
        if not self.idx_q:
            return 0.0, g
        width = self.margin * (self.hi - self.lo)
        x = np.asarray(q)[self.idx_q]
        p_lo, p_hi = (self.lo + width - x) / width, (x - (self.hi - width)) / width
        if (p_lo <= 0.0).all() and (p_hi <= 0.0).all():  # no joint in its margin: exactly 0 (nan: not here)
            return 0.0, g
        v_lo, d_lo = barrier(p_lo)
        v_hi, d_hi = barrier(p_hi)
        g[self.idx_v] = self.stiffness * (d_hi - d_lo) / width
        return self.stiffness * float(v_lo.sum() + v_hi.sum()), g

    def wrench(self, q, jacobian) -> np.ndarray:
        return joint_gradient_to_wrench(self.energy_and_gradient(q)[1], jacobian)


@dataclass
class WorkspaceBarrier:
    """Spring pushing the unclamped target back into the workspace box (robot side).

    penetration: per-axis distance outside the box (m), from DeviceToRobot."""

    stiffness: float = 2000.0  # N/m
    damping: float = 5.0  # N·s/m, only while outside

    def wrench(self, penetration, task_velocity=None) -> np.ndarray:
        p = np.asarray(penetration, dtype=float)
        f = -self.stiffness * p
        if task_velocity is not None:
            v = np.asarray(task_velocity, dtype=float)[:3]
            f -= self.damping * np.where(p != 0.0, v, 0.0)
        return np.concatenate((f, np.zeros(3)))
