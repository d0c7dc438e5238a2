"""The UI's 1 kHz kinematics loop: gizmo target -> tracking step -> robot state.

Runs on its own thread so the solver keeps its rate whatever the browser does; the scene
thread reads `snapshot()` (a copy taken under the lock) at its own, slower rate.
Joint load (RNEA torque / effort limit) is computed here too, so the colour the user sees
is the load at the state the solver just produced. A loop whose solver has stopped moving
the robot (no new target, nothing driven) *settles*: it skips the solver until the next
command, so an idle robot costs its 1 kHz loop almost nothing.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np
import pinocchio as pin

from cinegen.pacing import PacedLoop, RateMeter  # noqa: F401  (re-exported: the UI's loops)
from cinegen.ui.recording import TaskRecorder, Trajectory
from cinegen.ui.robot import UiRobot
from cinegen.ui.tracking import StepInfo, Tracker, make_tracker


@dataclasses.dataclass
class Snapshot:
    """The robot state the scene draws (SI)."""

    t: float
    q: np.ndarray
    qdot: np.ndarray  # per q index (one-dof joints), rad/s or m/s
    tau: np.ndarray  # RNEA joint torque, per v index
    load: np.ndarray  # |tau| / effort limit, per v index (0 when no limit)
    info: StepInfo
    tick: int


def joint_load(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gravity + velocity torques (RNEA, zero acceleration) and their ratio to the limits."""
    tau = pin.rnea(model, data, q, v, np.zeros(model.nv))
    limit = np.asarray(model.effortLimit, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        load = np.where(limit > 0, np.abs(tau) / limit, 0.0)
    return tau.copy(), load


# a step that moves no joint by more than this (rad or m) moved nothing; after SETTLE_STEPS
# such steps in a row (the solver's velocity predictor needs a step to see a still target)
# the loop stops calling the solver until a command changes its inputs
SETTLED_MOTION = 1e-12
SETTLE_STEPS = 3


class KinematicsLoop:
    """1 kHz tracking loop on a background thread."""

    def __init__(self, robot: UiRobot, tracker: Tracker | None = None, period: float = 1e-3):
        self.period = period
        self.meter = RateMeter()
        self.recorder = TaskRecorder()
        self._lock = threading.Lock()
        self._runner: PacedLoop | None = None  # who paces tick(), for its lateness
        self._playback: tuple[Trajectory, float] | None = None
        self._paused = threading.Event()
        self._set_robot(robot, tracker, robot.q0.copy())

    # --- commands (any thread) ----------------------------------------------------------
    def _set_robot(self, robot: UiRobot, tracker: Tracker | None, q: np.ndarray) -> None:
        self.robot = robot
        self.tracker = tracker or make_tracker(robot)
        self._data = robot.model.createData()
        self._q = q
        self._qdot = np.zeros(robot.model.nq)
        self._tick = 0
        self._still = 0  # solver steps in a row that moved nothing (settled at SETTLE_STEPS)
        self.solver_steps = 0
        tau, load = joint_load(robot.model, self._data, q, np.zeros(robot.model.nv))
        self._snap = Snapshot(time.monotonic(), q.copy(), self._qdot.copy(), tau, load, StepInfo(), 0)

    def replace_robot(self, robot: UiRobot, q: np.ndarray | None = None) -> None:
        """Swap in a rebuilt robot (parameter edit, reload), keeping the joint values."""
        with self._lock:
            driven, mode = dict(self.tracker.driven), self.tracker.mode
            q = robot.q0.copy() if q is None or len(q) != robot.model.nq else q.copy()
            self._set_robot(robot, None, q)
            self.tracker.mode = mode
            for qi, val in driven.items():
                if qi < robot.model.nq:
                    self.tracker.drive(qi, val)

    def set_target(self, link_key: str | None, pose: pin.SE3 | None) -> None:
        with self._lock:
            self.tracker.set_target(link_key, pose)
            self._still = 0

    def drive(self, q_index: int, value: float | None) -> None:
        with self._lock:
            self.tracker.drive(q_index, value)
            self._still = 0

    @property
    def settled(self) -> bool:
        """The solver has stopped moving the robot; it is skipped until the next command."""
        return self._still >= SETTLE_STEPS and self._playback is None

    def set_mode(self, mode: str) -> None:
        """What the gizmo link follows: "pose" or "position"."""
        if mode not in ("pose", "position"):
            raise ValueError(f"gizmo mode {mode!r}: expected 'pose' or 'position'")
        with self._lock:
            self.tracker.mode = mode
            self._still = 0

    def set_q(self, q: np.ndarray) -> None:
        with self._lock:
            self._q = np.asarray(q, dtype=float).copy()
            self._still = 0

    def play(self, trajectory: Trajectory) -> None:
        with self._lock:
            self._playback = (trajectory, time.monotonic())

    def pause(self, paused: bool) -> None:
        """Stop stepping (a teleop session's solver is in charge) or resume."""
        if paused:
            self._paused.set()
        else:
            self._paused.clear()

    @property
    def playing(self) -> bool:
        return self._playback is not None

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snap

    # --- the loop -----------------------------------------------------------------------
    def start(self) -> None:
        """Step on a thread of its own (`UiApp` instead paces every robot's loop on one)."""
        self._runner = PacedLoop(self.tick, self.period, "ui-kinematics-1kHz").start()

    def stop(self) -> None:
        if self._runner is not None:
            self._runner.stop()

    def step_once(self, dt: float | None = None) -> Snapshot:
        """One tick (the thread calls this; tests may call it directly)."""
        dt = self.period if dt is None else dt
        with self._lock:
            model = self.robot.model
            now = time.monotonic()
            if self.settled:
                # nothing to solve: the same state, its speeds decaying as the filter does
                self._qdot *= 0.9
                self._tick += 1
                snap = self._snap
                self._snap = Snapshot(now, snap.q, self._qdot.copy(), snap.tau, snap.load, snap.info, self._tick)
                self.recorder.sample(now, snap.q)
                return self._snap
            if self._playback is not None:
                traj, t0 = self._playback
                q_new, done = traj.sample(now - t0)
                info = StepInfo(closure=self.robot.closure_error(q_new))
                if done:
                    self._playback = None
            else:
                q_new, info = self.tracker.step(self._q, dt)
                self.solver_steps += 1
            v = pin.difference(model, self._q, q_new) / dt
            moved = float(np.max(np.abs(v))) * dt if v.size else 0.0
            self._still = self._still + 1 if moved <= SETTLED_MOTION and self._playback is None else 0
            qdot = np.zeros(model.nq)
            for joint in self.robot.joints:
                qdot[joint.q_index] = v[joint.v_index]
            # Low-pass so the speed spheres do not flicker with the solver's steps.
            self._qdot = 0.9 * self._qdot + 0.1 * qdot
            self._q = q_new
            self._tick += 1
            tau, load = joint_load(model, self._data, q_new, v)
            self._snap = Snapshot(now, q_new.copy(), self._qdot.copy(), tau, load, info, self._tick)
            self.recorder.sample(now, q_new)
            return self._snap

    def tick(self) -> None:
        """The paced body: one step unless paused (a teleop session's solver is in charge)."""
        if self._paused.is_set():
            self.meter._last = None  # a pause is not a period
            return
        start = time.perf_counter()
        self.step_once()
        self.meter.tick(start, time.perf_counter() - start, self._late())

    def _late(self) -> float:
        runner = self._runner
        return runner.meter.late[-1] if runner is not None and runner.meter.late else 0.0
