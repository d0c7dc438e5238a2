"""`TeleopSession`: the teleop pipeline at 1 kHz, device -> stages -> device.

    session = TeleopSession(robot, device=Device.open("sim:"), obstacles=world.obstacles)
    session.start()                 # runs in the device's reader thread, one tick per state
    snap = session.snapshot()       # thread-safe copy for a 30 Hz UI: q, wrench, contacts, sigma
    session.stop()                  # forces off; the device is closed if the session opened it

Without a device the session runs its own 1 kHz thread on a settable *hand source*
(`set_source(callable)` returning a `HandSample`, e.g. the UI's gizmo); forces are then
computed but go nowhere. `tick(sample)` is the whole loop body as a plain function, so
tests and benchmarks drive it directly.

One tick runs the stages of docs/teleop-stages.md (cinegen.teleop.stages), each reading
only its inputs and the mapping's public frame conversions:
  1. hand: device sample -> velocity, delay-predicted position (stages.hand)
  2. mapping: -> robot target pose (scale, clutch, rate rotation, box), sent to the robot
     side as a RobotCommand (cinegen.haptics.mapping)
  3. robot side: a RobotEndpoint; here the in-process kinematic robot, one solver
     tracking step + speed limit + contact proxy (stages.robot_local)
  4. reaction: coupling spring proxy<->target, singularity resistance, actuator load,
     joint limits, workspace box, robot world axes (stages.reaction)
  5. contact model: the robot's contacts as planes in the device frame (stages.contact_model)
  6. device output: device axes, range, ramp, passivity on the device port, firmware
     limit minus the device's gravity offset (stages.output); then the command is sent
"""

from __future__ import annotations

import copy
import logging
import threading
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from cinegen.haptics.contact import Contact
from cinegen.haptics.mapping import DeviceToRobot
from cinegen.pacing import PacedLoop, RateMeter, settle_heap
from cinegen.stalls import StallTrace
from cinegen.teleop.robot_side import SEQ_MOD, RobotCommand, RobotEndpoint
from cinegen.teleop.settings import _SCALAR_SETTINGS, TeleopError, TeleopSettings, load_settings  # noqa: F401 (the session's API)
from cinegen.teleop.stages.contact_model import ContactModel, device_model, without_rendered
from cinegen.teleop.stages.hand import Hand, HandSample
from cinegen.teleop.stages.output import DeviceOutput
from cinegen.teleop.stages.reaction import Reaction, tool_se3, total
from cinegen.teleop.stages.robot_local import LocalRobot

log = logging.getLogger(__name__)

POSITION_QUANTUM = 1e-5  # m, the resolution of pos_x/y/z in protocol/cinegen.dbc's device states

__all__ = ["HandSample", "TeleopError", "TeleopSession", "TeleopSettings", "TeleopSnapshot", "TickTimes", "load_settings"]


@dataclass
class TickTimes:
    decode: float = 0.0  # s, frame handed over -> state decoded (device client)
    solver: float = 0.0  # mapping + solver + proxy
    forces: float = 0.0  # reaction forces + passivity
    encode: float = 0.0  # encode + send
    total: float = 0.0  # frame handed over -> command sent


@dataclass
class TeleopSnapshot:
    """A consistent copy of the session state (SI, world frame unless said)."""

    t: float
    ticks: int
    q: np.ndarray
    target: pin.SE3
    tool: pin.SE3
    sigma_min: float
    robot_wrench: np.ndarray  # reaction on the robot side (6,)
    device_force: np.ndarray  # N, commanded at the device (after passivity and limits)
    device_torque: np.ndarray
    contacts: list[Contact]
    terms: dict  # name -> robot-side wrench (6,) of each reaction term
    energy: float  # J, passivity observer
    alpha: float
    clutched: bool
    times: TickTimes
    device_position: np.ndarray | None = None
    device_joystick: np.ndarray | None = None
    primitives: tuple = ()  # ContactPrimitives in the device frame (stage 5)
    # the device's own report with the state this tick ran on (None/empty without a device)
    device_state: str | None = None
    faults: tuple = ()  # fault names, active or latched (cinegen.device.state.FAULT_NAMES)
    applied_force: np.ndarray | None = None  # N, what the device applied (its echo)
    device_time: float | None = None  # s, device clock of that state
    halted: str | None = None  # why the robot is not driven now ("fault", "error: ..."); None: driven
    halted_since: float | None = None  # time.perf_counter() when the state that stopped it arrived

    def to_ui_frame(self):
        """The UI helper's TeleopFrame (cinegen.ui.twin), imported lazily."""
        from cinegen.ui.twin import Contact as UiContact, DeviceTwinState, TeleopFrame

        dev = None
        if self.device_position is not None:
            dev = DeviceTwinState(
                platform_position=self.device_position, joystick_angles=self.device_joystick,
                force=self.device_force, torque=self.device_torque, state=self.device_state,
                faults=tuple(self.faults), applied_force=self.applied_force, halted=self.halted,
            )
        contacts = [UiContact(point=c.point_a, normal=-c.normal, depth=max(0.0, -c.distance)) for c in self.contacts]
        return TeleopFrame(
            t=self.t, q=self.q, sigma_min=self.sigma_min, force_point=self.tool.translation,
            force=self.robot_wrench[:3], contacts=contacts, device=dev,
        )


class TeleopSession:
    fault_names: tuple = ()  # the faults that halted it (named at the end, cleared by resume)
    # the longest this host sent nothing (s, wall) from the start until the fault: against
    # a heartbeat timeout it tells a stalled host (> 50 ms) from frames lost on the way
    silence_before_fault: float | None = None

    def __init__(
        self,
        robot,
        device=None,
        *,
        obstacles=(),
        settings: TeleopSettings | None = None,
        geometry: pin.GeometryModel | None = None,
        recorder=None,
        own_device: bool = False,
        robot_side: RobotEndpoint | None = None,
    ):
        """robot_side: the RobotEndpoint to drive (default: the in-process kinematic
        `robot`, stages.robot_local.LocalRobot); a side without `tool_pose` and
        `task_jacobian` (a remote robot) gets no joint-space reaction terms."""
        self.robot = robot
        self.settings = settings or TeleopSettings()
        s = self.settings
        self.device = device
        self.own_device = own_device
        self.recorder = recorder
        self.model = robot.model
        self.robot_side = robot_side or LocalRobot(robot, s, obstacles=obstacles, geometry=geometry)
        side = self.robot_side
        # mapping starts where the robot is, so nothing jumps at start
        self.mapping = DeviceToRobot(s.mapping)
        self.mapping.reset(tool_se3(side.state()))
        self.hand = Hand(s)
        self.reaction = Reaction(self.model, s, follows_rotation=getattr(side, "follows_rotation", True),
                                 jacobian=getattr(side, "task_jacobian", None))
        self.contact_model = ContactModel(s)
        self.output = DeviceOutput(s)
        self._lock = threading.Lock()
        self._model_lock = threading.Lock()  # the device's contact model: set by _drive, cleared by stop
        self._snapshot: TeleopSnapshot | None = None
        self._source: Callable[[], HandSample] | None = None
        self._pacer: PacedLoop | None = None  # the loop when no device drives the ticks
        self.meter = RateMeter(window=20000)  # the device-driven ticks: periods and cost
        self._running = False
        self._contact_off = False  # set by stop(): no tick sends the model after it cleared it
        self._ticks = 0
        self._seq = 0  # of the RobotCommands
        self._t0 = time.perf_counter()
        # the clock of the per-stage times: wall (default) or e.g. time.thread_time for
        # CPU time, which a benchmark on a shared machine uses to leave preemption out
        self.clock = time.perf_counter
        self._forces_off_pending = False
        # the fault gate (see _on_state): why the robot is not driven, None while it is
        self.halted: str | None = None
        self._halted_since: float | None = None
        self.error: str | None = None  # the exception that stopped the session's loop, if any
        self._report: dict = {}  # the device's report of the state being handled (snapshot fields)

    # --- what callers read of the stages ------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.robot_side.state().q

    @property
    def proxy(self):
        """The in-process robot's contact proxy (None: no contact, or another robot side)."""
        return getattr(self.robot_side, "proxy", None)

    @property
    def passivity(self):
        return self.output.passivity

    def _tool_pose(self, q) -> pin.SE3:
        return self.robot_side.tool_pose(q)

    def well_conditioned_near(self, q0, sigma_goal: float, samples: int = 200, seed: int = 0) -> np.ndarray:
        """The in-process robot's (stages.robot_local.LocalRobot.well_conditioned_near)."""
        return self.robot_side.well_conditioned_near(q0, sigma_goal, samples, seed)

    # --- the loop body -----------------------------------------------------------------------
    def tick(self, sample: HandSample, applied=None, in_flight=(), rx_time: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One loop step from a device/hand sample; returns (device force, device torque).

        applied: (force, torque) the device held over the last interval (None: unknown,
        the passivity observer is skipped for this sample); in_flight: commands sent but
        not yet seen applied, oldest first, as (force, torque) pairs.
        """
        s = self.settings
        t_start = self.clock()
        hand = self.hand.update(sample, applied, in_flight)  # 1
        mapping = self.mapping
        target = mapping.update(hand.render_position, hand.joystick, hand.buttons, s.period)  # 2
        clutched = mapping.clutched
        self._seq = (self._seq + 1) % SEQ_MOD
        self.robot_side.command(RobotCommand(self._seq, time.perf_counter() - self._t0, pin.SE3ToXYZQUAT(target), target=target,
                                             clutched=clutched, dt=hand.dt))  # 3
        state = self.robot_side.state()
        t_solved = self.clock()
        tool = tool_se3(state)
        terms = self.reaction.terms(state, tool, target, mapping.velocity_to_robot(hand.velocity),  # 4
                                    mapping.workspace_penetration(hand.render_position), clutched, mapping, hand.dt)
        primitives = self.contact_model.primitives(state, mapping, clutched)  # 5
        rendered = s.device_contact and self.device is not None  # the device renders the primitives (#20)
        w = total(without_rendered(terms, primitives, mapping, whole=s.model_mediated) if rendered else terms)
        cmd = self.output.command(w, hand, mapping, primitives)  # 6
        gain = self.robot_side.feedback_gain()  # < 1: a remote robot gone silent, what the hand feels fading out
        if gain != 1.0:
            cmd = cmd._replace(force=cmd.force * gain, torque=cmd.torque * gain)
        t_forces = self.clock()
        self._ticks += 1
        times = TickTimes(solver=t_solved - t_start, forces=t_forces - t_solved)
        if rx_time and self.clock is time.perf_counter:
            times.decode = t_start - rx_time if rx_time < t_start else 0.0
        self._publish(sample, target, tool, state, terms, w, cmd, times)
        if self.recorder is not None:
            self.recorder.add_sample(time.perf_counter() - self._t0, state.q, target, np.concatenate((cmd.force, cmd.torque)))
        return cmd.force, cmd.torque

    def _publish(self, sample, target, tool, state, terms, w, cmd, times) -> None:
        snap = TeleopSnapshot(
            t=time.perf_counter() - self._t0, ticks=self._ticks, q=state.q.copy(), target=target.copy(), tool=tool,
            sigma_min=float("inf") if state.sigma_min is None else state.sigma_min, robot_wrench=w.copy(),
            device_force=cmd.force.copy(), device_torque=cmd.torque.copy(),
            contacts=list(state.contacts), terms=dict(terms), energy=self.output.passivity.observer.energy, alpha=cmd.alpha,
            clutched=self.mapping.clutched, times=times,
            device_position=np.asarray(sample.position, dtype=float).copy(), device_joystick=np.asarray(sample.joystick, dtype=float).copy(),
            primitives=cmd.primitives, **self._report,
        )
        with self._lock:
            self._snapshot = snap

    def snapshot(self) -> TeleopSnapshot | None:
        """The latest tick's state (a copy; safe from any thread)."""
        with self._lock:
            return copy.copy(self._snapshot)

    def last_times(self) -> TickTimes | None:
        s = self.snapshot()
        return None if s is None else s.times

    # --- driving it -----------------------------------------------------------------------------
    def set_source(self, source: Callable[[], HandSample] | None) -> None:
        """Drive the session from `source()` instead of the device's state (e.g. the UI)."""
        self._source = source

    def _on_state(self, state) -> None:
        """One device state: the fault gate, then a tick. A device in fault (or a session
        stopped by an error) drives nothing: the robot stays, no force is commanded, until
        `resume()`. An exception in the tick stops the session safely instead of leaving
        the device client to drop this listener while the keepalive repeats the last force."""
        from cinegen.device.state import fault_names

        dev = self.device
        faults = tuple(dict.fromkeys(fault_names(state.active_faults) + list(dev.faults.names)))
        if state.state == "fault" and self.halted is None:
            self.halted, self._halted_since = "fault", state.rx_time or time.perf_counter()
            self.fault_names = faults  # what the operator is told at the end (the report may clear)
            self.silence_before_fault = dev.stats.send_gap_max
            log.warning("device in fault (%s): the robot is no longer driven", ", ".join(faults) or "no fault named")
        self._report = {"device_state": state.state, "faults": faults, "applied_force": state.applied_force,
                        "device_time": state.device_time, "halted": self.halted, "halted_since": self._halted_since}
        if self.halted is not None:
            self._hold()
            return
        try:
            self._drive(state)
        except Exception as exc:  # noqa: BLE001  (any failure: forces off, said where it shows)
            self._fail(exc)

    def _hold(self) -> None:
        """Not driving: zero command, no contact model, and the snapshot says why (the
        robot stays put)."""
        self._last_out = (np.zeros(3), np.zeros(3))
        if self.settings.device_contact and self.device is not None:
            self.device.set_contact_model({})  # no longer refreshed: cleared on the device now
        self._report["halted"], self._report["halted_since"] = self.halted, self._halted_since
        with self._lock:
            snap = self._snapshot
            if snap is not None:
                snap = copy.copy(snap)
                snap.device_force, snap.device_torque = np.zeros(3), np.zeros(3)
                snap.__dict__.update(self._report)
                self._snapshot = snap

    def _fail(self, exc: BaseException) -> None:
        """The loop body raised: log it, command zero, let the keepalive thread (not this,
        the device's reader) turn the forces off."""
        log.error("teleop loop failed, forces off: %s", exc, exc_info=exc)
        self.error = f"{type(exc).__name__}: {exc}"
        self.halted, self._halted_since = f"error: {self.error}", time.perf_counter()
        self._forces_off_pending = True
        try:
            self.device.send_wrench(np.zeros(3), np.zeros(3))
        except Exception as send_exc:  # noqa: BLE001  (link gone: the firmware's timeout holds)
            log.warning("could not send the zero wrench: %s", send_exc)
        self._hold()

    def resume(self, timeout: float = 5.0) -> None:
        """Continue after a fault (or an error): clear the device's faults, home it again
        if the fault cost its homing, forces on, the mapping re-anchored where the robot
        and the hand are now (nothing jumps), forces fading in again. A fault whose cause
        is still there stays: TeleopError names it."""
        from cinegen.device.faults import advice

        dev = self.device
        if dev is None:
            self.halted = self.error = None
            return
        deadline = time.monotonic() + 1.0
        while True:  # again until it takes: a cause that has just gone may still be filtered
            dev.clear_faults()
            t_next = time.monotonic() + 0.05
            while dev.device_state == "fault" and time.monotonic() < t_next:
                time.sleep(0.005)
            if dev.device_state != "fault" or time.monotonic() > deadline:
                break
        if dev.device_state == "fault":
            names = list(dev.faults.names)
            raise TeleopError(f"the device is still in fault ({', '.join(names) or 'unnamed'}): "
                              f"{advice(names[0]) if names else 'see its fault report'}")
        self._enable_forces(timeout)
        self.mapping.reset(tool_se3(self.robot_side.state()))
        self.hand.reset()
        self.reaction.reset()
        self.output.start_on_device()  # forces fade in again, the port's energy from zero
        self._last_send = time.perf_counter()
        self.halted = self.error = self._halted_since = None
        self.fault_names, self.silence_before_fault = (), None
        self.device.stats.clear_send_gap()
        self._forces_off_pending = False
        log.info("teleop resumed")

    def _drive(self, state) -> None:
        t_start = time.perf_counter()
        dev = self.device
        # the wrench the device held over the interval that ended with this state: our
        # own command, identified by the echoed seq (the device's applied_force adds its
        # gravity compensation, which is not the host's to observe)
        applied_seq = dev.applied_seq(state)
        applied = dev.command(applied_seq)
        # (no fallback to state.applied_force when the command is not ours, e.g. before the
        # first one lands: it includes the device's gravity compensation, and counting it
        # as host work showed up as tens of mJ of phantom deficit at start)
        if applied is not None and state.applied_force is not None:
            self.output.observe_device(applied[0], state.applied_force)  # its gravity compensation
        flying = []
        seq = applied_seq
        while seq != dev.last_command_seq and len(flying) < 64:
            seq = (seq + 1) % 65536
            c = dev.command(seq)
            if c is not None:
                flying.append(c)
        if self._source is not None:
            sample = self._source()
        else:
            sample = HandSample(state.position, state.joystick, state.buttons, state.velocity, state.device_time)
        f, t = self.tick(sample, applied, flying, rx_time=state.rx_time)
        t_enc = time.perf_counter()
        self._last_out = (f, t)
        dev.send_wrench(f, t)
        if self.settings.device_contact and self._snapshot is not None:
            with self._model_lock:  # stop() clears the model: none may follow it from this thread
                if self._running and not self._contact_off and self.halted is None:
                    dev.set_contact_model(device_model(self._snapshot.primitives))  # sent at the model's period
        t_sent = time.perf_counter()
        self._last_send = t_sent
        self.meter.tick(t_start, t_sent - t_start)
        snap = self._snapshot
        if snap is not None:
            snap.times.encode = t_sent - t_enc
            snap.times.total = t_sent - state.rx_time if state.rx_time else 0.0

    def start(self, enable_forces: bool = True) -> None:
        if self._running:
            return
        self._running = True
        self._contact_off = False
        settle_heap()  # no full collection of the caller's heap in the middle of the session
        if self.device is not None and self.settings.device_contact:
            version = getattr(self.device, "device_protocol", None)
            if version is not None and version < 3:  # it would drop the wall the host no longer renders
                self._running = False
                raise TeleopError(f"device_contact: the device speaks protocol {version}; the local contact "
                                  "model needs protocol 3 firmware (set device_contact = false)")
        if self.device is not None:
            if enable_forces:
                self._enable_forces()
            self.output.start_on_device()
            self._last_out = (np.zeros(3), np.zeros(3))
            self._last_send = time.perf_counter()
            # once before the loop: its first call imports numpy.ma (np.quantile), which
            # a status request in the middle of the session would do holding the lock
            self.device.stats.summary()
            self.device.stats.clear_send_gap()  # forces on: from here a silence drops them
            self.device.add_listener(self._on_state)
            self._keepalive = threading.Thread(target=self._run_keepalive, name="cinegen-teleop-keepalive", daemon=True)
            self._keepalive.start()
        else:
            self._pacer = PacedLoop(self._source_tick, self.settings.period, name="cinegen-teleop").start()

    def _enable_forces(self, timeout: float = 3.0) -> None:
        """Enable forces; an idle (not homed) device is calibrated first, and a refusal
        because the handle is still outside the workspace is retried for `timeout` s."""
        dev = self.device
        if dev.device_state in ("boot", "idle"):
            log.info("%s: device %s, calibrating first", dev.url, dev.device_state)
            dev.calibrate()
        dev.enable_forces(timeout=timeout)
        self._wait_still(dev)

    @staticmethod
    def _wait_still(dev, timeout: float = 2.0, speed: float = 5e-3, hold: float = 0.1) -> None:
        """Wait (up to `timeout` s) until the handle has been still for `hold` s: the
        mapping anchors at the first sample, and a handle still being lifted into the
        workspace would drag the robot along before the operator does anything."""
        deadline = time.monotonic() + timeout
        still_since = None
        while time.monotonic() < deadline:
            st = dev.wait_state(0.05) if hasattr(dev, "wait_state") else dev.state
            v = getattr(st, "velocity", None) if st is not None else None
            if st is not None and v is None:
                return  # a device that reports no velocity: nothing to wait for
            if v is not None and float(np.linalg.norm(v)) < speed:
                still_since = still_since or time.monotonic()
                if time.monotonic() - still_since >= hold:
                    return
            else:
                still_since = None
            time.sleep(0.01)

    def _run_keepalive(self, period: float = 0.01) -> None:
        """Repeat the last command when no tick sent one for `period` s (wall): a tick that
        takes long (contact sub-steps on a loaded machine) must not let the firmware's
        50 ms heartbeat timeout expire. The client's own hold repeat runs in the reader
        thread, i.e. only between ticks; this one does not wait for them."""
        trace = StallTrace.from_env(what="cinegen teleop session")  # where the threads were if this one stalls
        try:
            while self._running:
                if trace is not None:
                    trace.arm()
                time.sleep(period / 2)
                if not self._running or self.device is None:
                    break
                try:
                    self._keepalive_step(period)
                except Exception as exc:  # noqa: BLE001  (this thread must outlive any failure)
                    self._fail(exc)
        finally:
            if trace is not None:
                trace.close()

    def _keepalive_step(self, period: float) -> None:
        if self._forces_off_pending:  # the loop failed: forces off from this thread
            self._forces_off_pending = False
            try:
                if self.device.device_state != "fault":  # in fault its forces are off already
                    self.device.disable_forces()
            except Exception as exc:  # noqa: BLE001
                log.warning("could not disable forces after the loop failed: %s", exc)
            return
        if time.perf_counter() - self._last_send >= period and self.device.device_state == "forces_enabled":
            f, t = self._last_out
            try:
                self.device.send_wrench(f, t)
            except Exception as exc:  # link lost: the reader reconnects; nothing to hold
                log.debug("keepalive: %s", exc)
            self._last_send = time.perf_counter()

    def _source_tick(self) -> None:
        src = self._source
        if src is not None and self.halted is None:
            try:
                self.tick(src())
            except Exception as exc:  # noqa: BLE001  (shown by the snapshot's `halted`, logged)
                log.error("teleop loop failed, stopped: %s", exc, exc_info=exc)
                self.error = f"{type(exc).__name__}: {exc}"
                self.halted, self._halted_since = f"error: {self.error}", time.perf_counter()
                self._report = {"halted": self.halted, "halted_since": self._halted_since}
                self._hold()

    def stop(self) -> None:
        """Forces off, loop stopped; closes the device if the session owns it."""
        if self.device is not None:
            # forces off first, while the keepalive still repeats a (now zero) command:
            # stopping it first left the device without a frame for the heartbeat timeout
            # on a loaded machine, and the next session found it in heartbeat_timeout
            self.device.remove_listener(self._on_state)
            self._last_out = (np.zeros(3), np.zeros(3))
            try:
                if self.device.device_state == "fault":  # its forces are off already, idle is refused
                    log.info("stop: the device is in fault (%s)", ", ".join(self.device.faults.names))
                else:
                    if self.settings.device_contact:
                        with self._model_lock:  # a tick already past remove_listener sends none after this
                            self._contact_off = True
                            self.device.clear_contact()
                    self.device.disable_forces()
            except Exception as exc:
                log.warning("stop: could not disable forces: %s", exc)
        self._running = False
        if self.device is not None:
            ka = getattr(self, "_keepalive", None)
            if ka is not None:
                ka.join(timeout=1.0)
                self._keepalive = None
            if self.own_device:
                self.device.close()
        if self._pacer is not None:
            self._pacer.stop()
            self._pacer = None
        if self.recorder is not None:
            self.recorder.close()

    def __enter__(self) -> "TeleopSession":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
