"""The extended-Jacobian solver (paper, "Solver", eqs. (1)–(2), Fig. 4).

J′ stacks the Jacobians of the active constraints: [ẋ; 0] = J′·θ̇. The rows are solved in
two priority levels with the SVD damped least squares of ``dls``:

1. hard rows (loop closures, actuator holds): θ̇₁ = J₁⁺·(−e₁). Driving their error
   e₁ to zero is the paper's ε term that re-closes loops after numerical drift;
2. task rows (a link following the input device), in the null space of level 1:
   θ̇₂ = (J₂N₁)⁺·(−e₂ − J₂θ̇₁), so an unreachable or under-actuated request never
   opens a loop: it gets the best least-squares motion and reports its residual;
3. optional null-space objectives (joint-limit avoidance, posture) in the null space of
   both, which with the minimum-norm pseudo-inverse resolves redundancy.

A step iterates this Newton update from the current state until the residuals are below
tolerance (tracking: a few iterations per 1 ms tick, each limited to ``max_step`` so the
solution stays on its branch / assembly mode). Joint limits: a joint the step would push
past a limit is clamped there and its column removed for that iteration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .constraints import HARD, Constraint, LinkTarget
from .dls import Damping, dls, pinv_if_regular
from .errors import SolverError


@dataclass
class StepReport:
    """What one solver step did. Residuals are Euclidean norms of each constraint error
    (m for positions, rad for rotations); singular data describe the task level (the
    hard level when no task is active), at the last linearisation of the step."""

    q: np.ndarray
    converged: bool  # hard rows within tolerance and the task reached or stationary
    task_reached: bool  # task rows within tolerance
    iterations: int  # Newton updates taken
    residuals: dict[str, float]
    hard_residual: float  # largest |e| over hard constraints
    task_residual: float  # largest |e| over task constraints
    sigma_min: float
    singular_values: np.ndarray
    singular_directions: np.ndarray  # rows: unit task-space vectors with σ < ε, smallest σ first
    min_direction: np.ndarray  # task-space direction of σ_min (always given when rows exist)
    task_rows: dict[str, slice]  # where each constraint's rows sit in a direction vector
    rank: int  # rank of J′ (both levels)
    hard_rank: int
    dq: np.ndarray  # total tangent change of the step (sum of the Newton updates)
    limited: list[int] = field(default_factory=list)  # velocity indices clamped at a limit
    speed_limited: bool = False  # the joint-speed budget of the tick (dt given) stopped the task
    joint_speed: np.ndarray | None = None  # dq / dt when dt was given


@dataclass
class GlobalResult:
    q: np.ndarray
    success: bool
    error: float  # largest component of the remaining errors
    time: float  # s
    iterations: int
    restarts: int


class NullSpaceObjective:
    """A cost H(q) whose gradient (nv,) is followed in the null space of every constraint."""

    gain: float = 1.0

    def gradient(self, solver: "Solver", q: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class JointLimitAvoidance(NullSpaceObjective):
    """Pushes joints away from their limits once within ``margin`` (fraction of range)."""

    def __init__(self, margin: float = 0.1, gain: float = 0.1):
        self.margin, self.gain = margin, gain

    def gradient(self, solver, q):
        g = np.zeros(solver.model.nv)
        if solver.lim_q.size == 0:
            return g
        lo, hi = solver.lim_lo, solver.lim_hi
        width = self.margin * (hi - lo)
        x = q[solver.lim_q]
        below = np.clip((lo + width - x) / width, 0.0, None)
        above = np.clip((x - (hi - width)) / width, 0.0, None)
        g[solver.lim_v] = (above - below) * width  # gradient of ½Σ(penetration·width)² / width
        return g


class Posture(NullSpaceObjective):
    """Pulls toward a reference configuration (e.g. a comfortable pose)."""

    def __init__(self, q_ref: np.ndarray, gain: float = 0.05):
        self.q_ref, self.gain = np.asarray(q_ref, dtype=float).copy(), gain

    def gradient(self, solver, q):
        return -pin.difference(solver.model, q, self.q_ref)


class Solver:
    """Extended-Jacobian solver on a pinocchio model (or a RAFF ``Robot``: ``.model``).

    ``constraints`` are ``Constraint`` objects; with ``constraints=None`` and a RAFF robot,
    its loops become hard constraints and its devices inactive ``LinkTarget`` tasks
    (see ``from_robot``). The solver owns a copy of the model (operational frames for
    constraint offsets are added to it).
    """

    def __init__(
        self,
        robot,
        constraints=None,
        *,
        damping: Damping | None = None,
        max_iterations: int = 10,
        tolerance: float = 1e-10,
        task_tolerance: float = 1e-8,
        max_step: float = 0.2,
        max_speed: float = 20.0,
        reuse_ticks: int = 8,
        limits: bool = True,
        null_space=(),
        predict: bool = True,
    ):
        source = robot.model if hasattr(robot, "model") else robot
        if not isinstance(source, pin.Model):
            raise SolverError(f"Solver needs a pinocchio Model or an object with .model, got {type(robot).__name__}")
        self.robot = robot
        self.model = pin.Model(source)
        self.data = self.model.createData()
        self.damping = damping or Damping()
        self.max_iterations = int(max_iterations)
        self.tolerance = float(tolerance)
        self.task_tolerance = float(task_tolerance)
        self.max_step = float(max_step)
        self.max_speed = float(max_speed)
        self.reuse_ticks = int(reuse_ticks)
        self.reuse_distance = 0.02  # rad or m from the linearisation point
        self._cache = None  # (layout generation, inverse A, hard DlsResult, task DlsResult, q, A·J′)
        self._pending = None  # (layout generation, q): Jacobians of a refresh in _j1/_j2
        self._last = None  # (layout generation, returned q, its step dq): the predictor
        self.predict = bool(predict)  # start a step from the last one's constant-velocity prediction
        self._cache_age = 0
        self.null_space = list(null_space)
        self.constraints: list[Constraint] = []
        self._signature = None
        self._setup_limits(limits)
        vel = np.array(self.model.velocityLimit, dtype=float)
        vel[~np.isfinite(vel) | (vel <= 0) | (vel > 1e10)] = self.max_speed
        self._velocity = vel  # per-joint speed for the tick budget (model limits or max_speed)
        self._velocity_min = float(vel.min()) if vel.size else np.inf
        if constraints is None:
            from .robot import constraints_from_robot

            constraints = constraints_from_robot(robot)
        for c in constraints:
            self.add(c)

    # --- constraints, activated / deactivated at run time -------------------------------
    def add(self, constraint: Constraint) -> Constraint:
        if any(c.name == constraint.name for c in self.constraints):
            raise SolverError(f"a constraint named {constraint.name!r} already exists")
        constraint.bind(self.model)
        self.constraints.append(constraint)
        self.data = self.model.createData()  # frames may have been added
        self._signature = None
        Constraint.generation += 1
        return constraint

    def remove(self, name: str) -> None:
        self.constraints.remove(self[name])
        self._signature = None
        Constraint.generation += 1

    def __getitem__(self, name: str) -> Constraint:
        for c in self.constraints:
            if c.name == name:
                return c
        raise SolverError(f"no constraint named {name!r} (have: {', '.join(c.name for c in self.constraints)})")

    def activate(self, name: str, active: bool = True) -> None:
        self[name].active = active

    def deactivate(self, name: str) -> None:
        self[name].active = False

    def _layout(self) -> None:
        """Row layout of J′ for the active set; rebuilt only when the set changes."""
        if self._signature == Constraint.generation:
            return
        self._signature = Constraint.generation
        act = [c for c in self.constraints if c.active]
        self._hard = [c for c in act if c.priority == HARD]
        self._task = [c for c in act if c.priority != HARD]
        nv = self.model.nv

        def rows(cs):
            out, k = [], 0
            for c in cs:
                out.append(slice(k, k + c.dim))
                k += c.dim
            return out, k

        self._hard_rows, m1 = rows(self._hard)
        self._task_rows, m2 = rows(self._task)
        self._m1 = m1
        self._names = [c.name for c in self._hard + self._task]
        self._starts = np.array([r.start for r in self._hard_rows] + [m1 + r.start for r in self._task_rows], dtype=int)
        # one stacked error [e1; e2] with views, so a reused inverse applies in one product
        self._e = np.zeros(m1 + m2)
        self._level_starts = np.array([0, m1], dtype=int)
        self._e1, self._e2 = self._e[:m1], self._e[m1:]
        # (constraint, rows in the stacked error) for one loop over every active constraint
        self._rows = [(c, r) for c, r in zip(self._hard, self._hard_rows)]
        self._rows += [(c, slice(m1 + r.start, m1 + r.stop)) for c, r in zip(self._task, self._task_rows)]
        self._j = np.zeros((m1 + m2, nv))  # J′, with the two levels as views
        self._j1, self._j2 = self._j[:m1], self._j[m1:]

    def _setup_limits(self, enabled: bool) -> None:
        """Limited 1-DOF joints (clamped) and full-turn revolute joints (range = 2π: a
        passive joint with no stop, wrapped back into its range instead of clamped)."""
        m = self.model
        lq, lv, wq = [], [], []
        passive = self._passive_q()
        if enabled:
            for j in range(1, m.njoints):
                if m.nqs[j] == 1 and m.nvs[j] == 1:
                    iq = m.idx_qs[j]
                    lo, hi = m.lowerPositionLimit[iq], m.upperPositionLimit[iq]
                    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                        continue
                    revolute = m.joints[j].shortname().startswith("JointModelR")
                    if revolute and iq in passive and abs((hi - lo) - 2 * np.pi) < 1e-6:
                        wq.append(iq)
                    else:
                        lq.append(iq)
                        lv.append(m.idx_vs[j])
        self.lim_q, self.lim_v = np.array(lq, dtype=int), np.array(lv, dtype=int)
        self.lim_lo = m.lowerPositionLimit[self.lim_q].copy()
        self.lim_hi = m.upperPositionLimit[self.lim_q].copy()
        self.wrap_q = np.array(wq, dtype=int)
        self.wrap_lo = m.lowerPositionLimit[self.wrap_q].copy()
        # limited revolute joints spanning at least a full turn (UR5: ±2π): the global
        # mode shifts them by 2π at a limit instead of clamping (same pose, joint freed)
        turns = [m.joints[j].shortname().startswith("JointModelR") for j in range(1, m.njoints)
                 if m.nqs[j] == 1 and m.nvs[j] == 1 and m.idx_qs[j] in set(lq)]
        self.lim_turn = 2 * np.pi * (np.array(turns, dtype=bool)
                                     & (self.lim_hi - self.lim_lo >= 2 * np.pi - 1e-9))
        # every joint 1-DOF (revolute, prismatic: q ⊕ v = q + v, no pinocchio call needed)
        self._vector_space = all(m.nqs[j] == 1 and m.nvs[j] == 1 for j in range(1, m.njoints)) and m.nq == m.nv
        # one range check over the whole q: the clamp ranges, the wrap ranges [lo, lo + 2π)
        if self.lim_q.size or self.wrap_q.size:
            lo_all, hi_all = np.full(m.nq, -np.inf), np.full(m.nq, np.inf)
            lo_all[self.lim_q], hi_all[self.lim_q] = self.lim_lo, self.lim_hi
            lo_all[self.wrap_q] = self.wrap_lo
            hi_all[self.wrap_q] = np.nextafter(self.wrap_lo + 2 * np.pi, -np.inf)
            self._bounds = (lo_all, hi_all)
        else:
            self._bounds = None

    def _passive_q(self) -> set[int]:
        """q indices of passive joints (from the RAFF robot's ``actuated``; none for a bare model)."""
        act = getattr(self.robot, "actuated", None)
        if act is None:
            return set()
        act = np.asarray(act, dtype=bool)
        m = self.model
        if act.size == m.nq:
            return {i for i in range(m.nq) if not act[i]}
        if act.size == m.njoints - 1:
            return {m.idx_qs[j] for j in range(1, m.njoints) if not act[j - 1] and m.nqs[j] == 1}
        return set()

    # --- one Newton iteration ---------------------------------------------------------
    def _fill_errors(self, q) -> None:
        """The stacked error [e1; e2] at q (forward kinematics + each constraint's error)."""
        m, d, e = self.model, self.data, self._e
        pin.forwardKinematics(m, d, q)
        for c, r in self._rows:
            e[r] = c.error(m, d, q)

    def _errors(self, q) -> tuple[float, float]:
        self._fill_errors(q)
        h = float(_max(np.abs(self._e1))) if self._e1.size else 0.0
        t = float(_max(np.abs(self._e2))) if self._e2.size else 0.0
        return h, t

    def _linearise(self, q) -> None:
        self._pending = None  # _j1/_j2 no longer hold a refresh's Jacobians
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        for c, r in zip(self._hard, self._hard_rows):
            self._e1[r], self._j1[r] = c.compute(m, d, q)
        for c, r in zip(self._task, self._task_rows):
            self._e2[r], self._j2[r] = c.compute(m, d, q)

    def _levels(self, e, colmask, damping):
        """Hierarchical DLS. Returns (A, r1, r2) with the step dq = −A·e for the stacked
        error e = [e1; e2]: A = [P1 − P2·J2·P1, P2], P1 = J1⁺, P2 = (J2·N1)⁺ (damped)."""
        m1 = self._m1
        j1 = self._j1 if colmask is None else self._j1 * colmask
        j2 = self._j2 if colmask is None else self._j2 * colmask
        a = np.empty((self.model.nv, e.size))
        r1 = r2 = None
        if m1:
            if e.size > m1 and not self.null_space:
                # under a task nobody reads the hard level's singular vectors: when it is
                # regular (every σ ≥ ε) its exact pseudo-inverse is cheaper to get
                r1 = pinv_if_regular(j1, damping)
            if r1 is None:
                r1 = dls(j1, damping)
            a[:, :m1] = r1.pinv
        if e.size > m1:
            if r1 is not None and r1.vt is None:  # J2·N1 with N1 = I − J1⁺J1
                r2 = dls(j2 - (j2 @ r1.pinv) @ j1, damping)
                a[:, m1:] = r2.pinv
                a[:, :m1] -= r2.pinv @ (j2 @ r1.pinv)
            elif r1 is not None and r1.rank:
                v1 = r1.vt[: r1.rank]
                r2 = dls(j2 - (j2 @ v1.T) @ v1, damping)
                a[:, m1:] = r2.pinv
                a[:, :m1] -= r2.pinv @ (j2 @ r1.pinv)
            else:
                r2 = dls(j2, damping)
                a[:, m1:] = r2.pinv
        return a, r1, r2

    def _project_null(self, z, r1, r2):
        for r in (r1, r2):
            if r is not None and r.rank:
                v = r.vt[: r.rank]
                z = z - v.T @ (v @ z)
        return z

    def _update(self, q, first: bool, damping=None):
        """One Newton update from the current linearisation.

        Returns (dq, A or None, r1, r2, limited); A (the inverse used) is returned
        only when the step was a plain −A·e (no clamping, no scaling), so it can be reused.
        """
        damping = damping or self.damping
        e = self._e
        a, r1, r2 = self._levels(e, None, damping)
        dq = -(a @ e)
        reusable = True
        limited: list[int] = []
        if first and self.null_space:
            z = np.zeros(self.model.nv)
            for obj in self.null_space:
                z -= obj.gain * obj.gradient(self, q)
            dq = dq + self._project_null(z, r1, r2)
            reusable = False
        if self.lim_q.size:
            qn = q[self.lim_q] + dq[self.lim_v]
            over = (qn > self.lim_hi) | (qn < self.lim_lo)
            if over.any():
                lv = self.lim_v[over]
                dl = np.clip(qn[over], self.lim_lo[over], self.lim_hi[over]) - q[self.lim_q[over]]
                colmask = np.ones(self.model.nv)
                colmask[lv] = 0.0
                e_adj = e.copy()
                e_adj[: self._m1] += self._j1[:, lv] @ dl
                e_adj[self._m1 :] += self._j2[:, lv] @ dl
                # the clamped solve moves the free joints; the report keeps the SVD of the
                # unclamped J′ (the mechanism's singularity, not the limit's)
                a, _, _ = self._levels(e_adj, colmask, damping)
                dq = -(a @ e_adj)
                dq[lv] = dl
                limited = lv.tolist()
                reusable = False
        peak = float(np.abs(dq).max()) if dq.size else 0.0
        if peak > self.max_step:
            dq *= self.max_step / peak
            peak = self.max_step
            reusable = False
        return dq, (a if reusable else None), r1, r2, limited, peak

    def _integrate(self, q, dq):
        """q ⊕ dq, clamped to the limits (and full-turn passive joints wrapped);
        returns (q_new, whether a limit clamped it)."""
        qn = q + dq if self._vector_space else pin.integrate(self.model, q, dq)
        if self._bounds is None:
            return qn, False
        lo, hi = self._bounds
        if not _any(np.maximum(qn, lo) != np.minimum(qn, hi)):
            return qn, False  # inside every range (the usual case): nothing to clamp or wrap
        clipped = False
        if self.lim_q.size:
            x = qn[self.lim_q]
            c = np.minimum(np.maximum(x, self.lim_lo), self.lim_hi)
            if (c != x).any():
                qn[self.lim_q] = c
                clipped = True
        if self.wrap_q.size:
            w = qn[self.wrap_q]
            qn[self.wrap_q] = self.wrap_lo + np.mod(w - self.wrap_lo, 2 * np.pi)
        return qn, clipped

    # --- tracking mode --------------------------------------------------------------
    def step(self, q, dt: float | None = None, max_iterations: int | None = None) -> StepReport:
        """Tracking step from the current state q: Newton iterations until the residuals
        are within tolerance (or ``max_iterations``). Returns the new state in a report."""
        q_in = np.asarray(q, dtype=float)
        if q_in.shape != (self.model.nq,):
            raise SolverError(f"state has {q_in.size} coordinates, the model has nq={self.model.nq}")
        self._layout()
        iters = self.max_iterations if max_iterations is None else int(max_iterations)
        qc = q_in.copy()
        r1 = r2 = None
        limited: list[int] = []
        taken = 0
        stationary = False
        a = None  # inverse of the last linearisation, reused while the error contracts fast
        err_prev = task_prev = np.inf
        e, e2 = self._e, self._e2
        m1 = self._m1
        has_task = e2.size > 0
        both = has_task and m1 > 0
        tol, ttol = self.tolerance, self.task_tolerance
        budget = None if dt is None else self._velocity * float(dt)
        spent = 0.0  # Σ of per-update peaks: exact budget check only when it could bind
        bmin = self._velocity_min * float(dt) if budget is not None else np.inf
        # Σ tangent steps (a wrapped joint does not jump); also what the budget has spent,
        # since every step before the budget freezes the task is counted in it
        total = np.zeros(self.model.nv)
        frozen = False  # joint-speed budget spent: only the hard rows are still corrected
        task_true = 0.0
        last, self._last = self._last, None
        pending = self._pending
        if pending is not None:
            # second half of a refresh: the Jacobians were computed at the end of the last
            # tick (still in _j1/_j2), the decomposition is done now, so no tick pays both
            self._pending = None
            if pending[0] == self._signature and float(_max(np.abs(qc - pending[1]))) < self.reuse_distance:
                pa, p1, p2 = self._levels(self._e, None, self.damping)
                smin = min((r.s[-1] for r in (p1, p2) if r is not None and r.s.size), default=np.inf)
                if smin >= 2.0 * self.damping.epsilon:
                    self._cache, self._cache_age = (self._signature, pa, p1, p2, pending[1], pa @ self._j), 0
        cache = self._cache
        if (cache is not None and cache[0] == self._signature and self._cache_age < self.reuse_ticks
                and not self.null_space and float(_max(np.abs(qc - cache[4]))) < self.reuse_distance):
            # the inverse of a recent tick (the state moved little since): chord steps
            # from the start, a fresh linearisation only if they stop contracting
            _, a, r1, r2, _, proj = cache
            self._cache_age += 1
            if last is not None and last[0] == self._signature and np.array_equal(q_in, last[1]):
                # called again from the state it returned: start from the constant-velocity
                # prediction, the last step projected on the row space of J′ (P = A·J′, so
                # no null-space motion is added: redundancy stays resolved by minimum joint
                # speed); the iterations then correct O(dt²) instead of O(dt). In the budget.
                pred = proj @ last[2]
                peak = float(_max(np.abs(pred)))
                if budget is None or peak <= bmin or not _any(np.abs(pred) > budget):
                    total += pred
                    spent = peak
                    qc, _ = self._integrate(qc, pred)
            self._fill_errors(qc)
            fresh = False
        else:
            # the first pass linearises directly: at 1 kHz the target has moved since last tick
            self._linearise(qc)
            fresh = True
        while True:
            if both:  # largest |e| of each level in one call
                hard, task = np.maximum.reduceat(np.abs(e), self._level_starts).tolist()
            else:
                ae = np.abs(e)
                hard = float(_max(ae[:m1])) if m1 else 0.0
                task = float(_max(ae[m1:])) if has_task else 0.0
            if frozen:
                task_true, task = task, 0.0
                e2[:] = 0.0  # keep the task where the budget left it (first order)
            if hard <= tol and task <= ttol and not (taken == 0 and self.null_space):
                break
            if taken >= iters:
                break
            if not frozen and taken >= 2 and hard <= tol and task > 0.999 * task_prev:
                # an unreachable task (limit, singularity, under-actuation): the loops are
                # closed and the task error has stopped falling: this tick is done
                stationary = True
                break
            if not frozen and taken >= iters - 3 and hard > tol and has_task:
                # the last iterations of the tick close the loops only: an unfinished task
                # must never leave a loop open
                frozen = True
                task_true, task = task, 0.0
                e2[:] = 0.0
                a = None
            err = hard if hard > task else task
            if not fresh and a is not None and err <= 0.1 * err_prev:
                # chord (simplified Newton) step: same inverse, fresh error; converges
                # linearly with a ratio ~|Δq| of the previous step, at a fraction of the cost
                dq = -(a @ e)
                peak = -1.0  # unknown, computed only if the budget needs it
            else:
                if not fresh:
                    self._linearise(qc)
                    if frozen:
                        e2[:] = 0.0
                dq, a, r1, r2, lim, peak = self._update(qc, taken == 0)
                if a is not None and not frozen and self.reuse_ticks:
                    # reusable only away from singularity (there σ and J change fast)
                    smin = min((r.s[-1] for r in (r1, r2) if r is not None and r.s.size), default=np.inf)
                    if smin >= 2.0 * self.damping.epsilon:
                        self._cache, self._cache_age = (self._signature, a, r1, r2, qc.copy(), a @ self._j), 0
                    else:
                        self._cache = None
                if lim:
                    limited.extend(v for v in lim if v not in limited)
                if peak < 1e-14:
                    stationary = True
                    break
            if budget is not None and not frozen:
                if peak < 0:
                    peak = float(_max(np.abs(dq)))
                spent += peak
                if spent > bmin:
                    # largest α ≤ 1 with |total + α·dq| ≤ budget for every joint
                    over = np.abs(total + dq) > budget
                    if _any(over):
                        room = np.where(dq > 0, budget - total, budget + total)
                        with np.errstate(divide="ignore", invalid="ignore"):
                            alpha = float(np.min(np.where(over, np.clip(room / np.abs(dq), 0.0, 1.0), 1.0)))
                        dq = dq * alpha
                        frozen = True
                        a = None
            fresh = False
            taken += 1
            err_prev = err
            task_prev = task
            total += dq
            qc, clipped = self._integrate(qc, dq)
            if clipped:
                a = None  # stopped at a limit: the next update re-linearises
            self._fill_errors(qc)
        if frozen:  # e2 was zeroed for the last corrections: the true residuals for the report
            hard, task = self._errors(qc)
        if r1 is None and r2 is None and self._e.size:
            # converged without a step: the SVD of the linearisation, for the report
            _, r1, r2 = self._levels(self._e, None, self.damping)
        rep = self._report(q_in, qc, taken, hard, task, stationary, r1, r2, sorted(limited), dt, total)
        rep.speed_limited = frozen
        if (self.predict and rep.task_reached and hard <= tol and not frozen and not limited
                and not self.null_space and rep.sigma_min >= 2.0 * self.damping.epsilon
                and float(_max(np.abs(total))) > 10.0 * ttol):
            # a clean step of a moving target: the next may extrapolate it (a step at the
            # tolerance's scale is a still target: extrapolating it dithered the state
            # by ±2e-8 rad every tick, each answer inside the tolerance)
            self._last = (self._signature, qc.copy(), total.copy())
        if (self._cache is not None and self._cache_age >= self.reuse_ticks - 1 and rep.converged
                and not frozen and not limited and not self.null_space):
            # the cached inverse expires next tick: first half of its refresh now (the
            # Jacobians at this converged state; the errors are recomputed, unchanged)
            self._linearise(qc)
            self._pending = (self._signature, qc.copy())
        return rep

    def _singular_parts(self, top, on_task):
        """What a report shows of one linearisation's decomposition (computed once per
        decomposition, which a reused inverse keeps for several ticks): (layout, σ,
        directions with σ < ε smallest first, σ_min, its direction, rows per constraint)."""
        m = top.u.shape[0]
        s = top.s
        u = top.u
        if s.size < m:  # more rows than joints: complete the basis (σ = 0 directions)
            s = np.concatenate([s, np.zeros(m - s.size)])
            u = np.linalg.svd(self._j2 if on_task else self._j1, full_matrices=True)[0]
        n_small = int(np.count_nonzero(s < self.damping.epsilon))
        # s is descending: the smallest σ are the last columns; report smallest first
        dirs = u[:, m - n_small :][:, ::-1].T.copy()
        rows = self._task_rows if on_task else self._hard_rows
        names = self._task if on_task else self._hard
        return self._rows, s, dirs, float(s[-1]), u[:, -1].copy(), {c.name: r for c, r in zip(names, rows)}

    def _report(self, q_in, qc, taken, hard, task, stationary, r1, r2, limited, dt, dq):
        e = self._e
        if e.size:
            norms = np.sqrt(np.add.reduceat(e * e, self._starts)).tolist()
        else:
            norms = []
        residuals = dict(zip(self._names, norms))
        top = r2 if r2 is not None else r1
        if top is not None:
            parts = getattr(top, "report_parts", None)
            if parts is None or parts[0] is not self._rows:
                parts = top.report_parts = self._singular_parts(top, r2 is not None)
            _, s, dirs, sigma_min, min_dir, task_rows = parts
            dirs, min_dir = dirs.copy(), min_dir.copy()  # each report owns its arrays
        else:
            s = np.zeros(0)
            dirs = np.zeros((0, 0))
            sigma_min = float("inf")
            min_dir = np.zeros(0)
            task_rows = {}
        task_reached = task <= self.task_tolerance
        return StepReport(
            q=qc,
            converged=hard <= self.tolerance and (task_reached or stationary),
            task_reached=task_reached,
            iterations=taken,
            residuals=residuals,
            hard_residual=hard,
            task_residual=task,
            sigma_min=sigma_min,
            singular_values=s,
            singular_directions=dirs,
            min_direction=min_dir,
            task_rows=task_rows,
            rank=(r1.rank if r1 else 0) + (r2.rank if r2 else 0),
            hard_rank=r1.rank if r1 else 0,
            dq=dq,
            limited=limited,
            joint_speed=None if dt is None else dq / dt,
        )

    # --- global mode ----------------------------------------------------------------
    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform within the limits for limited joints, random elsewhere (unlimited revolute: ±π)."""
        q = pin.neutral(self.model)
        v = rng.uniform(-np.pi, np.pi, self.model.nv)
        v[self.lim_v] = 0.0
        q = pin.integrate(self.model, q, v)
        q[self.lim_q] = rng.uniform(self.lim_lo, self.lim_hi)
        return q

    def solve_global(
        self,
        seed,
        tolerance: float = 1e-5,
        timeout: float = 5e-3,
        rng: np.random.Generator | None = None,
        max_restarts: int | None = None,
        clock=time.perf_counter,
    ) -> GlobalResult:
        """Solve the active constraints from ``seed`` with restarts ("move to").

        Levenberg–Marquardt iterations (damping λ² = |e|² + 1e-9, Sugihara 2011,
        "Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt method")
        through the same two-level SVD; when progress stalls the search restarts from a
        random configuration within the limits. Success: every error component ≤ tolerance.
        ``clock`` measures the timeout (wall clock by default; the bench passes
        ``time.thread_time`` to measure the solver's own CPU time on a shared machine).
        """
        rng = rng or np.random.default_rng()
        self._layout()
        if not self._hard and len(self._task) == 1 and isinstance(self._task[0], LinkTarget) and self._task[0].mask.all():
            return self._global_pose(self._task[0], seed, tolerance, timeout, rng, max_restarts, clock)
        t0 = clock()
        q = np.asarray(seed, dtype=float).copy()
        best_q, best_err = q, np.inf
        iters = restarts = since = 0
        window = np.inf
        saved_step = self.max_step
        self.max_step = max(self.max_step, 0.5)
        try:
            while True:
                h, t = self._errors(q)
                err = max(h, t)
                if err < best_err:
                    best_q, best_err = q.copy(), err
                if err <= tolerance:
                    if h > self.tolerance:  # polish: loops closed to the tracking tolerance
                        rep = self.step(q)
                        if rep.hard_residual <= h and max(rep.task_residual, rep.hard_residual) <= tolerance:
                            q, err = rep.q, max(rep.hard_residual, rep.task_residual)
                    return GlobalResult(q, True, err, clock() - t0, iters, restarts)
                if clock() - t0 > timeout:
                    break
                since += 1
                if since % 8 == 0:
                    stalled = err > 0.5 * window
                    window = err
                    if stalled or since > 60:
                        if max_restarts is not None and restarts >= max_restarts:
                            break
                        q = self.random_configuration(rng)
                        restarts += 1
                        since, window = 0, np.inf
                        continue
                self._linearise(q)
                lam2 = float(self._e @ self._e) + 1e-9
                q = self._integrate(q, self._update(q, False, _Uniform(lam2, self.damping.rank_tol))[0])[0]
                iters += 1
        finally:
            self.max_step = saved_step
        return GlobalResult(best_q, False, best_err, clock() - t0, iters, restarts)

    # tuning of the global pose loop (bench: docs/solver.md)
    global_window = 4
    global_progress = 0.5
    global_lm = 0.01
    global_step = 1.0
    global_lock = True
    global_restart_margin = 0.15  # restarts uniform in the middle 70 % of each range
    global_lanes = 8  # restart attempts advanced side by side (numpy batched over lanes)
    global_lanes_after = 1  # single restarts before the lanes start (most targets need none)

    def _global_pose(self, task, seed, tol, timeout, rng, max_restarts, clock=time.perf_counter) -> GlobalResult:
        """Lean global loop for the common "move one link to a pose" request: Newton on
        the SE(3) geodesic error log6(T⁻¹·M) with Levenberg–Marquardt damping
        λ = 1e-9 + 0.01·|e|², steps limited to 1 rad, restart when the error has not
        halved over 4 iterations, from a random configuration in the middle 70 % of
        each joint range. Joints spanning a full turn or more are shifted by 2π
        at a limit instead of clamped (same pose); the others are clamped, and a joint
        sitting on a limit that the step pushes through has its column dropped (active
        set). Success is judged on the task's own error."""
        m, d, fid = self.model, self.data, task.fid
        t_inv = task.target.inverse()
        lq, lo, hi, lv = self.lim_q, self.lim_lo, self.lim_hi, self.lim_v
        turn = self.lim_turn if self.lim_turn.any() else None
        # the common arm case: every coordinate a limited 1-DOF joint (no fancy indexing)
        full = lq.size == m.nq == m.nv and (lq == np.arange(m.nq)).all() and (lv == lq).all()
        q = np.asarray(seed, dtype=float).copy()
        t0 = clock()
        best_q, best_err = q, np.inf
        iters = restarts = since = 0
        window = np.inf
        lm, step, lock = self.global_lm, self.global_step, self.global_lock
        progress, period = self.global_progress ** 2, self.global_window
        near = (10.0 * tol) ** 2 * 6  # |e|² below which the per-component check is worth it
        solve = _solve6
        diag = np.arange(6) * 7
        inner = 1.0 - 2.0 * self.global_restart_margin
        inner_lo = lo + self.global_restart_margin * (hi - lo)
        at_limit = True  # the seed may sit on a limit
        while True:
            pin.computeJointJacobians(m, d, q)
            rel = t_inv * pin.updateFramePlacement(m, d, fid)
            e = pin.log6(rel).vector
            ee = float(e.dot(e))
            if ee <= near:
                true_err = float(np.abs(task.error(m, d, q)).max())
                if true_err < best_err:
                    best_q, best_err = q.copy(), true_err
                if true_err <= tol:
                    return GlobalResult(q, True, true_err, clock() - t0, iters, restarts)
            if (iters & 3) == 0 and clock() - t0 > timeout:
                break
            since += 1
            if since % period == 0:
                if ee > progress * window:  # |e| has not fallen by global_progress
                    if max_restarts is not None and restarts >= max_restarts:
                        break
                    if full and self.global_lanes > 1 and restarts >= self.global_lanes_after:
                        return self._pose_lanes(task, t_inv, tol, timeout, rng, max_restarts, clock, t0,
                                                iters, restarts, best_q, best_err)
                    q = self.random_configuration(rng)
                    if lq.size:  # from the inner part of each range: a seed near a limit
                        q[lq] = inner_lo + inner * (q[lq] - lo)  # soon has that joint locked
                    restarts += 1
                    since, window, at_limit = 0, np.inf, True
                    continue
                window = ee
            jac = pin.Jlog6(rel) @ pin.getFrameJacobian(m, d, fid, pin.LOCAL)
            a = jac @ jac.T
            damp = 1e-9 + lm * ee
            a.ravel()[diag] += damp
            dq = jac.T @ solve(a, e)
            if lock and at_limit and lq.size:
                # joints the step would push through a limit they sit on: drop their
                # columns and re-solve (active set), instead of losing the step to clamping
                x, dv = (q, dq) if full else (q[lq], dq[lv])
                out = ((x <= lo) & (dv > 0)) | ((x >= hi) & (dv < 0))
                at_limit = bool(out.any())
                if at_limit:
                    jac[:, lv[out]] = 0.0
                    a = jac @ jac.T
                    a.ravel()[diag] += damp
                    dq = jac.T @ solve(a, e)
            peak = float(np.abs(dq).max())
            if peak > step:
                dq *= step / peak
            if full:  # 1-DOF joints only: q ⊕ v is q + v
                x = q - dq
            else:
                q = pin.integrate(m, q, -dq)
                x = q[lq] if lq.size else None
            if x is not None:
                c = np.minimum(np.maximum(x, lo), hi)
                if (c != x).any():
                    if turn is not None:  # a full-turn joint past a limit: the same angle 2π inside
                        x = np.where(x > hi, x - turn, np.where(x < lo, x + turn, x))
                        c = np.minimum(np.maximum(x, lo), hi)
                        at_limit = bool((c != x).any()) or at_limit
                    else:
                        at_limit = True
                if full:
                    q = c
                else:
                    q[lq] = c
            iters += 1
        if best_err == np.inf:
            pin.forwardKinematics(m, d, q)
            best_q, best_err = q, float(np.abs(task.error(m, d, q)).max())
        return GlobalResult(best_q, False, best_err, clock() - t0, iters, restarts)

    @staticmethod
    def _lm_lanes(jac, err, damp, jjt, jjt_diag):
        """Batched LM steps Jᵀ(J·Jᵀ + λI)⁻¹e: (K, 6, n) Jacobians, (K, 6) errors, (K,) λ."""
        np.matmul(jac, jac.transpose(0, 2, 1), out=jjt)
        jjt_diag += damp[:, None]
        return np.matmul(_solve6(jjt, err)[:, None, :], jac)[:, 0, :]

    def _pose_lanes(self, task, t_inv, tol, timeout, rng, max_restarts, clock, t0, iters, restarts,
                    best_q, best_err) -> GlobalResult:
        """The restarts of ``_global_pose`` once the seed's own attempt has stalled: K
        attempts (``global_lanes``) advance together, the pinocchio kinematics per lane and
        every numpy step (LM solve, active set, clamping, stall test) batched over the
        lanes, so one attempt-iteration costs a fraction of a lone one (the Python and
        numpy call overhead, not the arithmetic, is most of an iteration). Same iteration,
        stall rule and seeds as the single loop; a stalled lane restarts on its own.
        Only for the "every coordinate is a limited 1-DOF joint" case (q ⊕ v = q + v)."""
        m, d, fid = self.model, self.data, task.fid
        k_n, nv = self.global_lanes, m.nv
        lo, hi = self.lim_lo, self.lim_hi
        turn = self.lim_turn if self.lim_turn.any() else None
        lm, step = self.global_lm, self.global_step
        progress, period = self.global_progress ** 2, self.global_window
        near = (10.0 * tol) ** 2 * 6
        # restart seeds uniform in the middle of each range, as in the single loop
        mg = self.global_restart_margin
        seed_lo, seed_w = lo + mg * (hi - lo), (1.0 - 2.0 * mg) * (hi - lo)
        qs = seed_lo + seed_w * rng.random((k_n, m.nq))
        restarts += k_n
        jacobians, placement, log6, jlog6, frame_jacobian = (
            pin.computeJointJacobians, pin.updateFramePlacement, pin.log6, pin.Jlog6, pin.getFrameJacobian)
        local = pin.LOCAL
        err = np.empty((k_n, 6))
        jlog = np.empty((k_n, 6, 6))
        jframe = np.empty((k_n, 6, nv))
        jjt = np.empty((k_n, 6, 6))
        jjt_diag = jjt.reshape(k_n, 36)[:, ::7]  # a view: the damping goes on the diagonal
        since = [0] * k_n
        window = [np.inf] * k_n
        side = np.zeros((k_n, nv))  # +1 on an upper limit, −1 on a lower one (after a clamp)
        locked = False  # some lane has a joint on a limit
        while True:
            for k, qk in enumerate(qs):
                jacobians(m, d, qk)
                rel = t_inv * placement(m, d, fid)
                err[k] = log6(rel).vector
                jlog[k] = jlog6(rel)
                jframe[k] = frame_jacobian(m, d, fid, local)
            ee = _sum_rows(err * err)
            if _min(ee) <= near:
                for k in np.flatnonzero(ee <= near):
                    pin.forwardKinematics(m, d, qs[k])
                    true_err = float(np.abs(task.error(m, d, qs[k])).max())
                    if true_err < best_err:
                        best_q, best_err = qs[k].copy(), true_err
                    if true_err <= tol:
                        return GlobalResult(qs[k].copy(), True, true_err, clock() - t0, iters, restarts)
            if clock() - t0 > timeout:
                break
            eel = ee.tolist()
            stalled = []
            for k in range(k_n):
                since[k] += 1
                if since[k] % period == 0:
                    if eel[k] > progress * window[k]:
                        stalled.append(k)
                    window[k] = eel[k]
            jac = jlog @ jframe
            damp = ee * lm
            damp += 1e-9
            dq = self._lm_lanes(jac, err, damp, jjt, jjt_diag)
            if locked:
                # active set per lane, as in the single loop: joints the step pushes
                # through the limit they sit on lose their column
                out = side * dq < 0.0
                if _any(out):
                    jac *= ~out[:, None, :]
                    dq = self._lm_lanes(jac, err, damp, jjt, jjt_diag)
            peak = _max(np.abs(dq))
            if peak > step:  # per lane: steps ≤ global_step (1 rad)
                scale = step / np.abs(dq).max(axis=1)
                np.minimum(scale, 1.0, out=scale)
                dq *= scale[:, None]
            x = qs - dq
            if turn is not None:  # a full-turn joint past a limit: the same angle 2π inside
                x = np.where(x > hi, x - turn, np.where(x < lo, x + turn, x))
            qs = np.minimum(np.maximum(x, lo), hi)
            if locked or _any(qs != x):
                side = (qs >= hi).astype(float)
                side -= qs <= lo
                locked = bool(_any(side))
            iters += k_n
            if stalled:
                if max_restarts is not None and restarts + len(stalled) > max_restarts:
                    break
                for k in stalled:
                    qs[k] = seed_lo + seed_w * rng.random(m.nq)
                    since[k], window[k] = 0, np.inf
                    side[k] = 0.0
                restarts += len(stalled)
                locked = bool(_any(side))
        return GlobalResult(best_q, False, best_err, clock() - t0, iters, restarts)


# reductions without the Python wrappers of the ndarray methods (~0.5 µs each, per iteration)
def _any(x):
    return np.logical_or.reduce(x, axis=None)


def _max(x):
    return np.maximum.reduce(x, axis=None)


def _min(x):
    return np.minimum.reduce(x, axis=None)


def _sum(x):
    return np.add.reduce(x, axis=None)


def _sum_rows(x):
    return np.add.reduce(x, axis=1)


try:  # the gufunc behind np.linalg.solve (a 6x6 solve is mostly wrapper otherwise)
    from numpy.linalg import _umath_linalg as _ul

    def _solve6(a, b):
        """a⁻¹b for one (6, 6) system or a stack (K, 6, 6); least squares if singular."""
        x = _ul.solve1(a, b)
        if x.ndim == 1:
            return x if x[0] == x[0] else np.linalg.lstsq(a, b, rcond=None)[0]
        total = _sum(x)
        if total != total:  # NaN: a singular lane (λ ≈ 0 exactly at a singularity)
            for k in np.flatnonzero(np.isnan(x).any(axis=1)):
                x[k] = np.linalg.lstsq(a[k], b[k], rcond=None)[0]
        return x
except (ImportError, AttributeError):  # pragma: no cover
    def _solve6(a, b):
        return np.linalg.solve(a, b)


@dataclass(frozen=True)
class _Uniform:
    """Uniform Levenberg–Marquardt damping λ² for the global mode."""

    lam2: float
    rank_tol: float
    undamped_above = float("inf")  # every σ is damped

    def gains(self, s):
        return s / (s * s + self.lam2)

    def inverse_squares(self, s):
        return 1.0 / (s * s + self.lam2)
