"""`cinegen teleop`: teleoperate a RAFF robot with force feedback, record, replay, export.

    cinegen teleop ROBOT.raff --device sim: --record task.csv --bus-log bus.log
    cinegen teleop ROBOT.raff --device sim: --robot-endpoint tcp/127.0.0.1:7447   # a `cinegen robot`
    cinegen teleop --replay task.csv [--export robot.csv --rate 125]

Ctrl-C (or SIGTERM) stops the loop: forces off, the device idled and its port closed.
"""

from __future__ import annotations

import argparse
import re
import signal
import threading
import time

from cinegen.errors import CinegenError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot_file", nargs="?", help="RAFF file of the robot")
    parser.add_argument("--device", default="sim:", help="device URL (serial://, socket://, a pty, can:..., sim:)")
    parser.add_argument("--robot", help="robot id in the file (default: the first)")
    parser.add_argument("--link", type=int, help="RAFF link the device drives (default: the file's device constraint)")
    parser.add_argument("--settings", "--mapping", dest="settings",
                        help="per-robot settings file (.toml or .json): [mapping] and [teleop] tables "
                             "(default: ROBOT.teleop.toml beside the RAFF file, if present)")
    parser.add_argument("--no-passivity", action="store_true", help="disable the passivity controller (for experiments)")
    parser.add_argument("--device-contact", action="store_true",
                        help="the device renders the contact model itself (settings: device_contact = true; protocol 3 "
                             "firmware): the proxy's planes in process, the robot's own model with --robot-endpoint "
                             "(model-mediated teleoperation, docs/teleop-network.md)")
    parser.add_argument("--model-mediated", action="store_true",
                        help="with --robot-endpoint: model-mediated teleoperation, the hand feels the robot's contact "
                             "model rendered by the device and no delayed coupling to the robot's measured tool "
                             "(settings: device_contact = true, model_mediated = true)")
    parser.add_argument("--duration", type=float,
                        help="stop after this many seconds of the device's clock (of the wall clock while it sends no state)")
    parser.add_argument("--record", help="write the task (cinegen-task/2: joints, velocities, target, force) "
                                         "to this .csv, .json or .npz file; with --robot-endpoint, NAME.mcap "
                                         "writes the wire as a ROS 2 bag (folder NAME/)")
    parser.add_argument("--record-rate", type=float, default=None,
                        help="samples per second in the task file (default 250)")
    parser.add_argument("--bus-log", help="write the bus traffic to this python-can log (.log candump, .blf, .asc)")
    parser.add_argument("--replay", help="play back a recorded task file instead of teleoperating")
    parser.add_argument("--export", help="with --replay: resample the task and write it for a robot controller "
                                         "(.csv, .json or .npz)")
    parser.add_argument("--rate", type=float, default=125.0, help="export rate in Hz (default 125)")
    from cinegen.pacing import add_realtime_arguments

    add_realtime_arguments(parser, "the teleop loop (the device client's reader and the keepalive)")
    net = parser.add_argument_group("a remote robot (docs/teleop-network.md)")
    net.add_argument("--robot-endpoint", metavar="ENDPOINT",
                     help="drive the robot of a `cinegen robot` endpoint there (Zenoh, e.g. tcp/127.0.0.1:7447) "
                          "instead of in this process")
    net.add_argument("--robot-name", help="its name in the key expressions (`cinegen robot --name`; default the robot id)")
    net.add_argument("--user", help="operator's user name, when the endpoint asks for one (--access there)")
    net.add_argument("--password-file", help="file whose first line is that user's password")
    net.add_argument("--robot-silence", type=float, default=None,
                     help="fade the robot's forces out after this long without its state (s, default 0.25)")
    net.add_argument("--robot-wait", type=float, default=10.0, help="wait this long for the endpoint at start (s, default 10)")
    from cinegen.teleop.net.zconfig import add_tls_arguments

    add_tls_arguments(net, listening=False)


def _replay(args) -> int:
    from cinegen.teleop.recording import export, load_task, replay

    task = load_task(args.replay)
    if args.export:
        out = export(task, args.export, rate=args.rate)
        print(f"exported {len(out.t)} samples at {args.rate:g} Hz ({out.duration:.3f} s, from t = 0, "
              f"with velocities) to {args.export}")
        return 0
    last = [0.0]

    def show(t, q):
        if t - last[0] >= 0.5:
            last[0] = t
            print(f"t={t:8.3f} s  q=" + " ".join(f"{v:+.4f}" for v in q), flush=True)

    n = replay(task, show)
    print(f"replayed {n} samples ({task.duration:.3f} s)")
    return 0


def run(args) -> int:
    if args.replay:
        return _replay(args)
    if not args.robot_file:
        raise CinegenError("a RAFF robot file is needed (or --replay TASK)")
    from cinegen import raff
    from cinegen.device import Device
    from cinegen.teleop.process import device_status, session_outcome
    from cinegen.teleop.recording import TaskRecorder
    from cinegen.teleop.session import TeleopSession, TeleopSettings, load_settings

    world = raff.load(args.robot_file)
    if not world.robots:
        raise CinegenError(f"{args.robot_file}: no robot in the file")
    rid = args.robot or next(iter(world.robots))
    if rid not in world.robots:
        raise CinegenError(f"{args.robot_file}: no robot {rid!r}; robots: {', '.join(world.robots)}")
    robot = world.robots[rid]
    from pathlib import Path

    beside = Path(args.robot_file).with_suffix(".teleop.toml")  # per-robot settings next to the file
    settings_file = args.settings or (beside if beside.exists() else None)
    settings = load_settings(settings_file) if settings_file else TeleopSettings()
    if args.link is not None:
        settings.link = args.link
    if args.no_passivity:
        settings.passivity = False
    if args.device_contact or args.model_mediated:
        settings.device_contact = True
    if args.model_mediated:
        settings.model_mediated = True
    recorder = bag = None
    if args.record and args.record.endswith(".mcap"):  # a ROS 2 bag of the wire: remote robots only
        if not args.robot_endpoint:
            raise CinegenError("--record NAME.mcap records the wire to a remote robot: give --robot-endpoint "
                               "(or record a task file: .csv, .json, .npz)")
        from cinegen.teleop.net.bag import BagRecorder

        BagRecorder.check(args.record)  # the bag itself once the robot answers: a refusal leaves nothing
    wants_bag = bool(args.record and args.record.endswith(".mcap"))
    remote = connect_remote(args, rid, robot) if args.robot_endpoint else None
    try:
        if (args.record and not wants_bag) or args.bus_log:  # a bus log alone writes no task file
            from cinegen.teleop.recording import DEFAULT_RECORD_RATE

            names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
            recorder = TaskRecorder(None if wants_bag else args.record, names, bus_log=args.bus_log,
                                    rate=args.record_rate or DEFAULT_RECORD_RATE, robot=rid)
        if wants_bag:
            bag = BagRecorder(args.record, remote.keys.robot)
            remote.tap = bag.tap
    except BaseException:
        if remote is not None:
            remote.close()
        raise
    try:
        device = Device.open(args.device)
    except BaseException:
        if remote is not None:
            remote.close()
        if bag is not None:
            bag.close()
        raise
    if recorder is not None:
        device.raw_listeners.append(recorder.on_frame)
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()

    old = signal.signal(signal.SIGTERM, on_signal)
    session = None
    try:
        session = TeleopSession(robot, device, obstacles=world.obstacles, settings=settings, recorder=recorder, own_device=True,
                                robot_side=remote)
        # real time from here on, as `make demo`'s teleop process: this thread (the keepalive
        # the session starts inherits it) and the device client's reader (the 1 kHz loop);
        # at normal priority a loaded machine stalled them past the 50 ms heartbeat timeout
        from cinegen.pacing import make_realtime, realtime_options

        priority, cpu = realtime_options(args)
        make_realtime(priority, cpu, "teleop")
        reader = getattr(device, "_thread", None)
        if reader is not None:
            make_realtime(priority, cpu, "teleop device client", tid=reader.native_id)
        session.start()
        where = f" at {args.robot_endpoint}" if remote is not None else ""
        print(f"teleoperating {rid}{where} from {args.device} (Ctrl-C to stop)", flush=True)
        elapsed = DeviceClock(device)
        next_status = time.perf_counter() + 1.0
        while not stop.is_set():
            if args.duration is not None and elapsed() >= args.duration:
                break
            stop.wait(0.05)
            if time.perf_counter() >= next_status:
                next_status += 1.0
                snap = session.snapshot()
                if snap is not None:
                    print(status_line(snap, device.stats) + (remote_status(remote) if remote is not None else ""), flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        # what to say, read before the forces go off and nothing more: this thread runs
        # SCHED_FIFO, and work here (statistics, imports) kept the device's reader from the
        # interpreter past the 50 ms heartbeat timeout at the end of a session
        why = session_outcome(device_status(device, session, stats=False)) if session is not None else None
        signal.signal(signal.SIGTERM, old)
        if session is not None:
            session.stop()  # forces off, device closed (own_device)
        else:
            device.close()
            if recorder is not None:
                recorder.close()
        if remote is not None:
            remote.close()  # the robot holds by its own silence timeout
        if bag is not None:
            bag.close()
    if bag is not None:
        print(f"ROS 2 bag written to {bag.folder}/ ({bag.written} messages, {bag.path.name})")
    elif args.record:
        print(f"task written to {args.record}")
    if args.bus_log:
        print(f"bus log written to {args.bus_log}")
    if why is not None:
        print(f"cinegen teleop: {why}", flush=True)
        return 1
    return 0


def connect_remote(args, rid: str, robot):
    """The RemoteRobot of --robot-endpoint, once its first state is here; bad settings
    and an endpoint that does not answer are one line each."""
    from cinegen.teleop.net.fade import DEFAULT_SILENCE, FeedbackFade
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.wire import OPERATOR, Keys
    from cinegen.teleop.net.zconfig import Tls, check_endpoint, open_session

    endpoint = check_endpoint(args.robot_endpoint)
    name = Keys(args.robot_name or rid).robot
    silence = DEFAULT_SILENCE if args.robot_silence is None else args.robot_silence
    for label, v in (("--robot-silence", silence), ("--robot-wait", args.robot_wait)):
        if not v > 0:
            raise CinegenError(f"{label} must be > 0 s, got {v:g}")
    tls = Tls.from_args(args, [endpoint], listening=False)
    session = open_session(endpoint, args.user, args.password_file, tls=tls)
    zid = str(session.info.zid())
    operator = f"{args.user}@{zid}" if args.user and re.fullmatch(OPERATOR, f"{args.user}@{zid}") else zid
    remote = RemoteRobot(session, name, nq=robot.model.nq, own_session=True, fade=FeedbackFade(silence=silence),
                         follows_rotation=robot.model.nv >= 6, wall_stamps=True, operator=operator)
    if not remote.wait_for_state(args.robot_wait):
        watching = remote.states > 0  # its state came, its command subscription did not: access control
        remote.close()
        if watching:
            who = f"user {args.user!r}" if args.user else "a session without --user"
            raise CinegenError(f"robot {name!r} at {endpoint} answers but takes no commands from {who}: only an "
                               "operator of its access file may command it (give an operator's --user and --password-file)")
        raise CinegenError(f"no robot {name!r} answered at {endpoint} within {args.robot_wait:g} s: start "
                           f"`cinegen robot FILE --zenoh {endpoint}` there (or check --robot-name, and --user with "
                           "--password-file: a wrong password is answered by nothing)")
    other = remote.controlled_by_other
    if other is not None:
        remote.close()
        raise CinegenError(f"robot {name!r} at {endpoint} is controlled by operator {other!r}: one operator at a "
                           "time; it hands control back when its `cinegen teleop` stops (or once it has been "
                           "silent for the robot's --control-lease)")
    nq = remote.state().q.size
    if nq != robot.model.nq:
        remote.close()
        raise CinegenError(f"robot {name!r} at {endpoint} has {nq} joints, {rid} of the file has {robot.model.nq}: "
                           "not the same robot")
    return remote


def remote_status(remote) -> str:
    """The remote robot's part of the status line: what it says it does, and the fade."""
    st = remote.state()
    why = f" ({st.reason})" if st.reason else ""
    other = remote.controlled_by_other
    taken = f"  CONTROLLED BY {other}: this operator's commands are refused" if other is not None else ""
    return f"  robot {st.status.value}{why} feedback {remote.fade.gain:.2f}{taken}"


class DeviceClock:
    """Seconds since creation on the device's own clock (a simulator on a virtual clock,
    or a loaded host reading late, make wall time the wrong measure of a run); the wall
    clock while the device has sent no state."""

    def __init__(self, device):
        self.device = device
        self.t0 = time.perf_counter()
        st = self._state()
        self.dev0 = st.device_time if st is not None else None

    def _state(self):
        from cinegen.device import DeviceError

        try:
            return self.device.state
        except DeviceError:  # no state received yet
            return None

    def __call__(self) -> float:
        st = self._state()
        if st is None:
            return time.perf_counter() - self.t0
        if self.dev0 is None:  # the first state came after the start: count from it
            self.dev0, self.t0 = st.device_time, time.perf_counter()
        from cinegen.device.state import DEVICE_CLOCK_WRAP_S  # noqa: PLC0415

        return (st.device_time - self.dev0) % DEVICE_CLOCK_WRAP_S


def status_line(snap, stats) -> str:
    """One line a second: the device's state and faults, the force commanded and the one
    the device applied (its echo), link health (the longest arrival gap; the longest this
    host sent nothing, against the firmware's 50 ms heartbeat timeout; contact-model
    refreshes held back by a link that is behind), and the robot side."""
    def f3(v):
        return "  ?    ?    ?  " if v is None else " ".join(f"{x:+5.2f}" for x in v)

    state = (snap.device_state or "?").upper() if snap.halted is None else f"{(snap.device_state or '?').upper()} (robot stopped)"
    faults = ",".join(snap.faults) or "-"
    return (f"{state:<16} faults {faults}  F cmd {f3(snap.device_force)} N  applied {f3(snap.applied_force)} N  "
            f"link {stats.rate:5.0f} Hz gap {stats.arrival_gap_max * 1e3:5.1f} ms lost {stats.lost} "
            f"host silent {stats.send_gap_max * 1e3:5.1f} ms  "
            f"sigma {snap.sigma_min:6.3f}  contacts {len(snap.contacts)}  E {snap.energy * 1e3:+.2f} mJ"
            + link_behind(getattr(stats, "refresh_deferred", 0)))


def link_behind(deferred: int) -> str:
    """What the operator should know when the device's contact model was refreshed late:
    the link carries fewer frames than the host sends (a slow UART, QEMU's), so the wall
    the device renders lags the robot's (each refresh still comes within half its validity)."""
    return f"  LINK BEHIND: {deferred} contact refreshes deferred" if deferred else ""
