"""`RemoteRobot`: the operator station's side of a `cinegen robot` endpoint over Zenoh.

`command()` serializes and puts (Zenoh queues it; nothing waits for the robot), naming
this operator (`operator`: the robot obeys one at a time); `release()`, also done by
`close()`, hands control back; `controlled_by_other` names another operator in control;
`state()` returns the newest state, assembled from what has arrived. A state is complete
when its JointState and tool pose of one instant (same header.stamp) are both here; the
wrench of that instant goes with them. `feedback_gain()` is how much of the reaction the
operator should feel: it fades to 0 when the robot falls silent (fade.py), or when
another operator controls it (its states then describe someone else's robot).

The robot's contact model (state/contact_model, model-mediated teleoperation) rides in
`RobotState.contact_model` for `model_validity` s (operator clock) after the newest model
message arrived, then it is () until another comes: a session with `device_contact` then
clears it from the device (which, if the host itself stalls, fades it out by its own
validity, docs/protocol.md). A model of an instant older than the one held is dropped;
while another operator controls the robot no model is given. `tap(key,
payload, t)`, when given, sees every payload sent and received (a recorder).

Nothing runs in Zenoh's own threads: each key's samples wait in a ring channel (the
newest RING_CAPACITY) and the caller's thread takes them when it asks for a state. A
callback would run Python on a Zenoh thread at normal priority, holding the interpreter
lock while the machine preempts it, and the 1 kHz loop (SCHED_FIFO) would wait for that
lock past the device's 50 ms heartbeat timeout (seen beside the test suite on 2 cores).
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time

import numpy as np

from cinegen.teleop.net import wire
from cinegen.teleop.net.fade import DEFAULT_SILENCE, FeedbackFade
from cinegen.teleop.robot_side import SEQ_MOD, RobotCommand, RobotEndpoint, RobotState, RobotStatus

log = logging.getLogger(__name__)

# samples of one key kept until the next pull: ~60 ms of the endpoint's 250 Hz state, a
# loop that pulls at 1 kHz takes them long before; past it the oldest go (newest wins)
RING_CAPACITY = 16
# s on the operator's clock a received contact model stays valid: the feedback fade's
# silence (0.25 s, past a lost TCP segment's 200 ms retransmission, which holds back every
# message behind it): a model goes when the robot is deemed silent, and not before (a
# model that lapsed in a retransmission would let the hand into the obstacle, and the
# next one would find it inside)
MODEL_VALIDITY = DEFAULT_SILENCE


def _session_id(session) -> str:
    """The Zenoh session's id (hex), or a random one for a stand-in session without it."""
    try:
        return str(session.info.zid())
    except AttributeError:
        import uuid

        return uuid.uuid4().hex[:16]


class RemoteRobot(RobotEndpoint):
    def __init__(self, session, robot: str, *, nq: int | None = None, own_session: bool = False,
                 fade: FeedbackFade | None = None, follows_rotation: bool = True, tap=None, clock=time.monotonic,
                 wall_stamps: bool = False, operator: str | None = None, model_validity: float = MODEL_VALIDITY):
        """follows_rotation: whether the robot tracks the target's orientation (the
        reaction's rotational spring, stage 4); fade: the silence rule (default
        FeedbackFade()); clock: the operator's clock of arrivals and the fade;
        wall_stamps: stamp commands with the wall clock when sent instead of their `t`
        (a TeleopSession's t is relative to its start); operator: this operator's id in
        every command (default: the Zenoh session's id, unique per session);
        model_validity: how long a received contact model is used (s, operator clock)."""
        import zenoh

        self.session, self.own_session = session, own_session
        self.operator = wire.check_operator(operator or _session_id(session))  # a bad id fails here, not in the loop
        self.follows_rotation = follows_rotation
        self.fade = fade or FeedbackFade()
        self.clock = clock
        self.tap = tap
        self.wall_stamps = wall_stamps
        # operator clock when the newest state was assembled (taken from its ring: at most
        # one pull period after it arrived)
        self._last_arrival: float | None = None
        # ... and of the newest one while this operator controls the robot (or nobody does):
        # the fade's clock, so that feedback fades out when another operator takes over
        self._last_own_arrival: float | None = None
        self._last_command: RobotCommand | None = None  # the next seq of a release follows it
        if not model_validity > 0:
            raise ValueError(f"model_validity must be > 0 s, got {model_validity!r}")
        self.model_validity = float(model_validity)
        self._model: tuple = ()  # the newest contact model (robot world frame) ...
        self._model_t: float | None = None  # ... its robot stamp
        self._model_at: float | None = None  # ... and the operator clock when it arrived
        self._models = 0
        self.keys = wire.Keys(robot)
        self._lock = threading.Lock()  # threads that ask for a state (the loop, a viewer)
        # the parts of the instants not yet complete, by stamp: the four keys arrive on
        # separate routes and may interleave by tens of ms under load
        self._instants: dict[float, dict] = {}
        self._state = RobotState(t=float("nan"), command_seq=0, q=np.zeros(nq or 0),
                                 tool=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
                                 status=RobotStatus.HOLDING, reason="no state from the robot yet")
        self._states = 0  # states assembled
        self._malformed = 0
        self._status: wire.StatusReport | None = None
        # rosbags builds a type's serializer on its first use (tens of ms, 50+ on a loaded
        # machine): build the commands' now, not on the haptic loop's first ticks, where
        # such a gap trips the device's 50 ms heartbeat timeout
        warm = RobotCommand(0, 0.0, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), joints=np.zeros(nq or 1))
        wire.encode_command_pose(warm)
        wire.encode_command_joints(warm)
        # commands are sent as they are made: a queued command is worth less than a new one
        self._pose = session.declare_publisher(self.keys.cmd_pose, congestion_control=zenoh.CongestionControl.DROP,
                                               express=True)
        self._joints = session.declare_publisher(self.keys.cmd_joints, congestion_control=zenoh.CongestionControl.DROP,
                                                 express=True)
        # status first, joints last: the order the endpoint publishes an instant in
        self._subs = [(n, session.declare_subscriber(getattr(self.keys, f"state_{n}"),
                                                     zenoh.handlers.RingChannel(RING_CAPACITY)))
                      for n in ("contact_model", "status", "wrench", "tool", "joints")]
        self._closed = False

    _DECODE = {"joints": wire.decode_joints, "tool": wire.decode_tool, "wrench": wire.decode_wrench,
               "status": wire.decode_status, "contact_model": wire.decode_contact_model}

    def _pull(self) -> None:
        """Take what has arrived on every key (the caller's thread, under the lock)."""
        if self._closed:
            return
        for name, sub in self._subs:
            while (sample := sub.try_recv()) is not None:
                self._take(name, sample.payload.to_bytes())

    def _take(self, name: str, data: bytes) -> None:
        if self.tap is not None:
            self.tap(getattr(self.keys, f"state_{name}"), data, time.time())
        try:
            part = self._DECODE[name](data)
        except wire.WireError as exc:
            self._malformed += 1
            log.warning("robot %s message dropped: %s", name, exc)
            return
        if name == "contact_model":
            t, _ack, prims = part
            if self._model_t is None or t >= self._model_t:
                self._model, self._model_t, self._model_at = prims, t, self.clock()
                self._models += 1
            return
        if name == "status":
            if self._status is None or part.t >= self._status.t:  # statuses may interleave too
                self._status = part
            return
        if part[0] > self._state.t or self._state.t != self._state.t:  # newer (or the first)
            self._instants.setdefault(part[0], {})[name] = part
            self._assemble(part[0])

    def _assemble(self, t: float) -> None:
        """A new state once the joints and the tool pose of instant `t` are both here
        (with the wrench of that instant if it came first); older instants are dropped."""
        parts = self._instants[t]
        joints, tool = parts.get("joints"), parts.get("tool")
        if joints is None or tool is None:
            if len(self._instants) > 64:  # never completed (a lost part): forget the oldest
                del self._instants[min(self._instants)]
            return
        for old in [k for k in self._instants if k <= t]:
            del self._instants[old]
        _t, ack, q, dq, _eff = joints
        wrench = parts.get("wrench")
        rep = self._status
        self._state = RobotState(
            t=t, command_seq=ack, q=q, tool=tool[2], dq=dq, wrench=None if wrench is None else wrench[2],
            # no status message in yet (the keys' callbacks interleave): not known to track
            status=rep.status if rep is not None else RobotStatus.HOLDING,
            reason=rep.reason if rep is not None else "no status from the robot yet",
            contact_model=self._valid_model())
        self._states += 1
        self._last_arrival = self.clock()
        if self._controller_other() is None:
            self._last_own_arrival = self._last_arrival

    def _valid_model(self) -> tuple:
        """The contact model to render now: the newest, while it is valid and this operator
        (or nobody) controls the robot; else ()."""
        if self._model_at is None or self.clock() - self._model_at > self.model_validity:
            return ()
        return self._model if self._controller_other() is None else ()

    def _controller_other(self) -> str | None:
        """The operator controlling the robot if it is another one (the newest status)."""
        who = self._status.values.get("controller", "") if self._status is not None else ""
        return who if who not in ("", self.operator) else None

    def commands_routed(self) -> bool:
        """Whether the robot's command subscription is known here (Zenoh's matching
        status): before that, commands go nowhere."""
        try:
            return bool(self._pose.matching_status.matching)
        except Exception:  # a closed session
            return False

    def wait_for_state(self, timeout: float, commands: bool = True) -> bool:
        """Wait (up to `timeout` s) for the first state and, with `commands`, for the
        robot's command subscription to be known here; whether they came (a viewer, which
        never commands, waits for the state only)."""
        def ready():
            self.state()
            return bool(self.states and (not commands or self.commands_routed()))

        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if ready():
                return True
            time.sleep(0.01)
        return ready()

    def command(self, cmd: RobotCommand) -> None:
        if self._closed:
            return
        # stamped with the wall clock as it is sent (ROS stamps are epoch time; a session's
        # RobotCommand.t is its own relative clock)
        t = time.time() if self.wall_stamps else None
        if cmd.joints is not None:
            key, data = self.keys.cmd_joints, wire.encode_command_joints(cmd, t=t, operator=self.operator)
            self._joints.put(data)
        else:
            key, data = self.keys.cmd_pose, wire.encode_command_pose(cmd, t=t, operator=self.operator)
            self._pose.put(data)
        self._last_command, self._last_command_at = cmd, self.clock()
        if self.tap is not None:
            self.tap(key, data, time.time())

    def release(self) -> None:
        """Hand control of the robot back: the last command again, marked `;release`, with
        the next seq (the robot holds there and takes the next operator's commands). Once;
        nothing if no command was sent."""
        last, self._last_command = self._last_command, None
        if last is not None and not self._closed:
            # its t on the last command's clock, as much later as it is sent: not stale
            t = last.t + (self.clock() - self._last_command_at)
            self.command(dataclasses.replace(last, seq=(last.seq + 1) % SEQ_MOD, t=t, release=True))
            self._last_command = None

    @property
    def controlled_by_other(self) -> str | None:
        """The id of the operator controlling the robot when it is not this one (None:
        this operator controls it, or nobody does)."""
        with self._lock:
            self._pull()
            return self._controller_other()

    def state(self) -> RobotState:
        """The newest complete state (taking what has arrived first), with the contact
        model valid now."""
        with self._lock:
            self._pull()
            model = self._valid_model()
            if model is not self._state.contact_model:
                self._state = dataclasses.replace(self._state, contact_model=model)
            return self._state

    def _pulled(self, name: str):
        with self._lock:
            self._pull()
            return getattr(self, name)

    states = property(lambda self: self._pulled("_states"), doc="States assembled so far.")
    malformed = property(lambda self: self._pulled("_malformed"), doc="Messages that did not decode.")
    last_arrival = property(lambda self: self._pulled("_last_arrival"),
                            doc="Operator clock when the newest state was assembled (None before one).")

    models = property(lambda self: self._pulled("_models"), doc="Contact model messages taken so far.")
    status = property(lambda self: self._pulled("_status"),
                      doc="The newest status, with the endpoint's counters (None before the first).")

    def feedback_gain(self) -> float:
        """1 while the robot's states come, fading to 0 once they stop (fade.py)."""
        with self._lock:
            self._pull()
        return self.fade.update(self.clock(), self._last_own_arrival)

    def close(self) -> None:
        """Hand control back and stop commanding (the endpoint holds); idempotent."""
        if self._closed:
            return
        try:
            self.release()
        except Exception as exc:  # noqa: BLE001  (a closing session: the robot's lease frees it)
            log.debug("release on close: %s", exc)
        with self._lock:  # not while another thread pulls
            self._closed = True
            for _name, sub in self._subs:
                sub.undeclare()
        self._pose.undeclare()
        self._joints.undeclare()
        if self.own_session:
            self.session.close()
