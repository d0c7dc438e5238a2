"""The robot endpoint's server: Zenoh in, a robot driver, Zenoh out.

`RobotDriver` is `RobotEndpoint`'s server-side twin: the same `command()`, `state()`,
`close()`, plus `hold(reason)` and a periodic `update(now)`. The simulated robot is one
(simrobot.py); a real robot's driver is another: it forwards `command()` to its
controller, answers `state()` from its sensors, and stops on `hold()`. The server keeps
the network's rules so that no driver has to:

- one operator controls the robot at a time: the first command while nobody does claims
  control; another operator's commands are dropped (`not_controller`) until the
  controller hands control back (its last command carries `;release`: `cinegen teleop`
  sends it when it stops) or falls silent for `control_lease` (1 s);
- a command whose sequence number is not newer than the controller's last one applied is
  dropped (`out_of_order`), and one older than `stale_after` is dropped (`stale`); each
  controller's commands are a stream of their own (its sequence numbers and its clock);
- after `silence_timeout` without a valid command the driver is told to hold, and the
  status says why, within one period of the timeout (measured on the robot's clock);
- the state is published every `state_every` periods: JointState, tool PoseStamped,
  WrenchStamped, DiagnosticStatus (wire.py), and the driver's contact model
  (cinegen_msgs/ContactModel, empty without contact) with each of them (`send_model`).

Age across machines: the clocks of the two sides are not synchronised, so a command's age
is judged by its delay above the smallest seen on this link, ``(rx - t) - min(rx - t)``,
i.e. how much later than the link's best it arrived (a constant clock offset cancels).
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from cinegen.teleop.net import wire
from cinegen.teleop.net.zconfig import DEFAULT_CONTROL_LEASE
from cinegen.teleop.robot_side import RobotCommand, RobotEndpoint, RobotState, seq_newer

log = logging.getLogger(__name__)

# commands kept per key until the next period (1 ms): an operator sends one per tick, so
# this is tens of periods of slack; past it the oldest go (the newest command wins anyway)
COMMAND_RING = 64


class RobotDriver(RobotEndpoint):
    """A robot as a `cinegen robot` endpoint serves it (simulated or real).

    `command()` gets only commands that passed the server's checks, `hold(reason)` is
    called when the operator is lost (the driver stops where it is and reports HOLDING
    with that reason from `state()`), `update(now)` once per `period` on the server's
    loop (a simulation steps there; a real driver may read its sensors there or do
    nothing). A real driver keeps its own controller's watchdog as well: the server's
    hold cannot help if the server process itself dies."""

    period: float = 1e-3

    @abc.abstractmethod
    def hold(self, reason: str) -> None:
        """Stop where you are and say why."""

    def update(self, now: float) -> None:
        """One server period (now: the robot's clock, s)."""

    def effort_now(self) -> np.ndarray | None:
        """Joint torques for JointState.effort, if the driver has them."""
        return None

    def contact_model(self) -> tuple:
        """The robot's current contact model: ContactPrimitives in its world frame (a
        plane the tool point meets, with the contact's stiffness and damping), () for no
        contact or a driver that estimates none. The simulated robot knows its contact law
        (contact_estimate.py); a real driver would estimate it from its F/T sensor and the
        penetration. Published on state/contact_model with every state."""
        return ()

    def close(self) -> None:
        self.hold("endpoint closed")


@dataclass
class GateCounters:
    received: int = 0
    applied: int = 0
    out_of_order: int = 0
    stale: int = 0
    malformed: int = 0
    holds: int = 0
    not_controller: int = 0  # commands of an operator while another one controls
    claims: int = 0  # times an operator took control of a free robot


@dataclass
class CommandGate:
    """Who may command (one operator at a time), then the sequence and age checks of that
    operator's commands (robot clock: `now`, s)."""

    stale_after: float = 0.1
    lease: float = DEFAULT_CONTROL_LEASE
    counters: GateCounters = field(default_factory=GateCounters)
    controller: str | None = None  # the operator in control, None: the robot is free
    last_seq: int | None = None
    best_delay: float | None = None  # smallest rx - t seen (includes the clock offset)
    last_rx: float | None = None  # `now` of the controller's last applied command

    def holder(self, now: float) -> str | None:
        """Who controls the robot at `now` as another operator sees it: None once the
        controller has been silent past its lease (anyone may take the robot then)."""
        if self.controller is not None and self.last_rx is not None and now - self.last_rx <= self.lease:
            return self.controller
        return None

    def admit(self, cmd: RobotCommand, now: float) -> bool:
        c = self.counters
        c.received += 1
        if self.controller is not None and cmd.operator != self.controller:
            if self.holder(now) is not None:
                c.not_controller += 1
                return False
            self.controller = None  # silent past its lease: the robot is free
        if self.controller is None:
            # a new controller's stream: its own sequence numbers, its own clock offset
            # (a second operator starting at seq 1 is not "out of order" after the first)
            self.controller, self.last_seq, self.best_delay = cmd.operator, None, None
            c.claims += 1
        delay = now - cmd.t
        if self.best_delay is None or delay < self.best_delay:
            self.best_delay = delay
        if not seq_newer(cmd.seq, self.last_seq):
            c.out_of_order += 1
            return False
        if delay - self.best_delay > self.stale_after:
            c.stale += 1
            return False
        self.last_seq, self.last_rx = cmd.seq, now
        c.applied += 1
        if cmd.release:  # applied (the last target), then the robot is free
            self.controller = None
        return True


class RobotServer:
    """Serves one driver on a Zenoh session under cinegen/v1/<robot>/."""

    def __init__(self, driver: RobotDriver, session, robot: str, *, silence_timeout: float = 0.05,
                 stale_after: float = 0.1, state_every: int = 4, joint_names=None, clock=time.monotonic,
                 realtime: int | None = None, cpu: int | None = None, control_lease: float = DEFAULT_CONTROL_LEASE):
        from cinegen.pacing import PacedLoop

        self.driver, self.session = driver, session
        self.keys = wire.Keys(robot)
        self.robot = robot
        self.silence_timeout = float(silence_timeout)
        self.state_every = max(1, int(state_every))
        self.joint_names = joint_names
        self.clock = clock
        self.gate = CommandGate(stale_after=stale_after, lease=control_lease)
        self._refused: set[str] = set()  # operators already logged as refused (once each, not per command)
        self._lock = threading.Lock()
        self._rx_lock = threading.Lock()  # one thread at a time empties the command rings
        self._pending: RobotCommand | None = None
        self._last_valid_rx: float | None = None  # robot clock of the last admitted command
        self.hold_at: float | None = None  # robot clock when the last hold for silence began
        self.silent_since: float | None = None  # robot clock of the command before that hold
        self._holding = True
        self._ticks = 0
        self._pubs = {name: session.declare_publisher(getattr(self.keys, f"state_{name}"))
                      for name in ("joints", "tool", "wrench", "status", "contact_model")}
        self._bad_model = False
        self.send_model = True  # publish the driver's contact model with each state (False: none at all)
        # commands wait in ring channels that the loop empties each period: no Python runs
        # on Zenoh's threads, which would hold the interpreter lock at normal priority
        # while the SCHED_FIFO loop waits for it (remote.py says more)
        import zenoh

        self._subs = [(self._on_pose, session.declare_subscriber(self.keys.cmd_pose, zenoh.handlers.RingChannel(COMMAND_RING))),
                      (self._on_joints, session.declare_subscriber(self.keys.cmd_joints, zenoh.handlers.RingChannel(COMMAND_RING)))]
        # the loop that holds the robot must run on time whatever else the machine does:
        # SCHED_FIFO when allowed (docs/architecture.md, real time on a small machine)
        self.loop = PacedLoop(self._tick, period=driver.period, name=f"robot-{robot}", clock=clock,
                              realtime=realtime, cpu=cpu)

    # --- network in -----------------------------------------------------------------------
    def _on_pose(self, sample) -> None:
        self._receive(lambda data: wire.decode_command_pose(data), sample)

    def _on_joints(self, sample) -> None:
        self._receive(lambda data: wire.decode_command_joints(data, self.driver.state().tool), sample)

    def _receive(self, decode, sample) -> None:
        now = self.clock()
        try:
            cmd = decode(sample.payload.to_bytes())
        except wire.WireError as exc:
            with self._lock:
                self.gate.counters.malformed += 1
            log.warning("command dropped: %s", exc)
            return
        with self._lock:
            before = self.gate.counters.not_controller
            if self.gate.admit(cmd, self._wall(now)):
                self._pending = cmd
                self._last_valid_rx = now
            refused = self.gate.counters.not_controller > before and cmd.operator not in self._refused
            if refused and len(self._refused) < 64:
                self._refused.add(cmd.operator)
            controller = self.gate.controller
        if refused:
            log.warning("commands of operator %r refused: operator %r controls the robot", cmd.operator, controller)

    def _wall(self, now_monotonic: float) -> float:
        # commands carry the operator's wall clock (ROS stamps are epoch time); the gate
        # only uses differences, so any fixed offset of the robot's clock cancels
        return now_monotonic + self._epoch_offset

    _epoch_offset = time.time() - time.monotonic()

    # --- the loop ---------------------------------------------------------------------------
    def _pull(self) -> None:
        """Admit what has arrived, in order (the loop each period; counters() too)."""
        with self._rx_lock:
            for receive, sub in self._subs:
                while (sample := sub.try_recv()) is not None:
                    receive(sample)

    def _tick(self) -> None:
        self._pull()
        now = self.clock()
        with self._lock:
            cmd, self._pending = self._pending, None
            last = self._last_valid_rx
        if cmd is not None:
            self.driver.command(cmd)
            self._holding = False
            if cmd.release:  # its operator handed control back: hold there until the next one
                self._holding = True
                self.driver.hold(f"operator {cmd.operator or '(anonymous)'} handed control back")
        elif not self._holding and (last is None or now - last > self.silence_timeout):
            self._holding = True
            self.hold_at, self.silent_since = now, last
            with self._lock:
                self.gate.counters.holds += 1
            self.driver.hold(f"operator silent for {now - last:.3f} s (timeout {self.silence_timeout:g} s)")
        self.driver.update(now)
        self._ticks += 1
        if self._ticks % self.state_every == 0:
            self.publish(now)

    def publish(self, now: float) -> None:
        state = self.driver.state()
        with self._lock:
            c = self.gate.counters
            values = {"received": c.received, "applied": c.applied, "out_of_order": c.out_of_order,
                      "stale": c.stale, "malformed": c.malformed, "holds": c.holds,
                      # "" while nobody controls; a sender naming no operator is "(anonymous)"
                      "controller": "" if (who := self.gate.holder(self._wall(now))) is None else (who or "(anonymous)"),
                      "not_controller": c.not_controller,
                      "claims": c.claims,
                      "hold_at": "" if self.hold_at is None else repr(self.hold_at),
                      "silent_since": "" if self.silent_since is None else repr(self.silent_since)}
        parts = wire.encode_state(state, self.robot, names=self.joint_names, effort=self.driver.effort_now(),
                                  values=values)
        if self.send_model:  # before the state it belongs to: the operator has it when that state completes
            try:
                model = wire.encode_contact_model(state.t, state.command_seq, self.driver.contact_model())
            except wire.WireError as exc:  # a driver's bad primitive: "no contact", said once
                if not self._bad_model:
                    log.warning("contact model not sent: %s", exc)
                self._bad_model = True
                model = wire.encode_contact_model(state.t, state.command_seq, ())
            self._pubs["contact_model"].put(model)
        for name in ("status", "wrench", "tool", "joints"):  # joints last: it completes a state
            if name in parts:
                self._pubs[name].put(parts[name])

    def start(self) -> "RobotServer":
        from cinegen.pacing import settle_heap

        settle_heap()
        self.loop.start()
        return self

    def stop(self) -> None:
        self.loop.stop()
        self.driver.hold("endpoint stopped")
        try:
            self.publish(self.clock())
        except Exception:  # the session may be closing already
            pass
        with self._rx_lock:  # nothing pulls from an undeclared subscriber (counters() after stop)
            subs, self._subs = self._subs, []
        for _receive, sub in subs:
            sub.undeclare()
        for p in self._pubs.values():
            p.undeclare()

    def counters(self) -> GateCounters:
        self._pull()
        with self._lock:
            return GateCounters(**vars(self.gate.counters))

    def state(self) -> RobotState:
        return self.driver.state()
