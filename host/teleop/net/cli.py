"""`cinegen robot`: one RAFF robot as a network endpoint of its own (docs/teleop-network.md).

    cinegen robot workcell.raff                                 # loopback, tcp/127.0.0.1:7447
    cinegen robot workcell.raff --zenoh tcp/10.0.0.2:7447 --access robot-access.toml

Runs the simulated robot with dynamics (simrobot.py) at 1 kHz, takes commands on
cinegen/v1/<name>/cmd/*, publishes cinegen/v1/<name>/state/*. Off loopback it needs an
access file (users, passwords, who commands, who watches). Ctrl-C or SIGTERM: the robot
holds, the endpoint says so, and the process exits.
"""

from __future__ import annotations

import argparse
import os
import signal
import tempfile
import threading
import time

from cinegen.errors import CinegenError
from cinegen.teleop.net.zconfig import (DEFAULT_CONTROL_LEASE, DEFAULT_ENDPOINT, Access, NetConfigError, Tls,
                                        add_tls_arguments, check_endpoint, is_loopback, zenoh_reason)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot_file", help="RAFF file of the robot (its obstacles are the robot's world)")
    parser.add_argument("--robot", help="robot id in the file (default: the first)")
    parser.add_argument("--name", help="robot name in the key expressions (default: the robot id)")
    parser.add_argument("--link", type=int, help="RAFF link the operator drives (default: the file's device constraint)")
    parser.add_argument("--zenoh", default=DEFAULT_ENDPOINT, help=f"endpoint to listen on (default {DEFAULT_ENDPOINT})")
    parser.add_argument("--connect", action="append", default=[], help="endpoint to connect to as well (repeatable)")
    parser.add_argument("--access", help="access file (.toml): [users] name = password, operators = [...], viewers = [...]; "
                                         "required off loopback")
    parser.add_argument("--silence-timeout", type=float, default=0.05, help="hold after this long without a command (s)")
    parser.add_argument("--stale-after", type=float, default=0.1, help="drop commands this much later than the link's best (s)")
    parser.add_argument("--state-rate", type=float, default=250.0, help="state messages per second (default 250)")
    parser.add_argument("--control-lease", type=float, default=DEFAULT_CONTROL_LEASE,
                        help="an operator silent this long may be replaced: another operator's command then "
                             f"takes control of the robot (s, default {DEFAULT_CONTROL_LEASE:g})")
    parser.add_argument("--duration", type=float, help="stop after this many seconds")
    add_tls_arguments(parser, listening=True)
    from cinegen.pacing import add_realtime_arguments

    add_realtime_arguments(parser, "the robot's 1 kHz loop")


def load_access(path: str) -> Access:
    import tomllib

    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except OSError as exc:
        raise NetConfigError(f"{path}: cannot read the access file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise NetConfigError(f"{path}: {exc}") from None
    unknown = sorted(set(raw) - {"users", "operators", "viewers"})
    if unknown:
        raise NetConfigError(f"{path}: unknown keys {unknown}; expected [users], operators, viewers")
    users = raw.get("users", {})
    if not isinstance(users, dict) or not all(isinstance(v, str) for v in users.values()):
        raise NetConfigError(f"{path}: [users] must map each user name to a password string")
    ops, views = raw.get("operators", []), raw.get("viewers", [])
    for label, names in (("operators", ops), ("viewers", views)):
        if not isinstance(names, list) or any(n not in users for n in names):
            raise NetConfigError(f"{path}: {label} must be a list of names from [users]")
    if not ops:
        raise NetConfigError(f"{path}: no operators: nobody could command the robot")
    access = Access(users=dict(users), operators=tuple(ops), viewers=tuple(views))
    access.dictionary()  # checks the names
    return access


def require_access(listen: str, connect=(), access: Access | None = None) -> None:
    """Off loopback, commanding the robot needs authentication: an access file."""
    if access is None and not (is_loopback(check_endpoint(listen)) and all(is_loopback(check_endpoint(c)) for c in connect)):
        raise NetConfigError(f"listening on {listen} is off loopback: commanding the robot needs authentication, "
                             "give --access FILE (users, operators, viewers)")


def open_endpoint_session(listen: str, connect=(), access: Access | None = None, base_key: str = "",
                          tls: Tls | None = None):
    """The robot endpoint's Zenoh session: loopback needs nothing, anything else an
    access file (authentication + access control on the command keys); a tls/ endpoint
    its certificate files (`tls`)."""
    import zenoh

    from cinegen.teleop.net.zconfig import session_config

    require_access(listen, connect, access)
    if access is None:
        try:
            return zenoh.open(session_config(listen=[listen], connect=list(connect), tls=tls))
        except zenoh.ZError as exc:
            raise NetConfigError(f"cannot listen on {listen}: {zenoh_reason(exc)}") from None
    fd, dict_path = tempfile.mkstemp(prefix="cinegen-users-", suffix=".txt")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(access.dictionary())
        conf = session_config(listen=[listen], connect=list(connect), dictionary_file=dict_path,
                              acl=access.acl(base_key), tls=tls)
        try:
            return zenoh.open(conf)
        except zenoh.ZError as exc:
            raise NetConfigError(f"cannot open the endpoint on {listen}: {zenoh_reason(exc)}") from None
    finally:
        os.unlink(dict_path)


def run(args) -> int:
    from cinegen import raff
    from cinegen.teleop.net.server import RobotServer
    from cinegen.teleop.net.simrobot import SimulatedRobot
    from cinegen.teleop.net.wire import Keys

    # the network settings first: a refused endpoint costs no robot build
    check_endpoint(args.zenoh)
    for c in args.connect:
        check_endpoint(c)
    access = load_access(args.access) if args.access else None
    tls = Tls.from_args(args, [args.zenoh, *args.connect], listening=True)
    require_access(args.zenoh, args.connect, access)
    world = raff.load(args.robot_file)
    if not world.robots:
        raise CinegenError(f"{args.robot_file}: no robot in the file")
    rid = args.robot or next(iter(world.robots))
    if rid not in world.robots:
        raise CinegenError(f"{args.robot_file}: no robot {rid!r}; robots: {', '.join(world.robots)}")
    name = args.name or rid
    keys = Keys(name)
    for label, v in (("--silence-timeout", args.silence_timeout), ("--stale-after", args.stale_after),
                     ("--state-rate", args.state_rate), ("--control-lease", args.control_lease)):
        if not v > 0:
            raise CinegenError(f"{label} must be > 0, got {v:g}")
    robot = world.robots[rid]
    from cinegen.pacing import realtime_options

    priority, cpu = realtime_options(args)
    sim = SimulatedRobot(robot, world.obstacles, link=args.link)
    session = open_endpoint_session(args.zenoh, args.connect, access, keys.base, tls=tls)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    every = max(1, round(1.0 / (args.state_rate * sim.period)))
    server = RobotServer(sim, session, name, silence_timeout=args.silence_timeout, stale_after=args.stale_after,
                         state_every=every, joint_names=[f"q{i}" for i in range(robot.model.nq)], realtime=priority,
                         cpu=cpu, control_lease=args.control_lease).start()
    print(f"robot {name} ({rid}, {robot.model.nq} joints) on {args.zenoh}: commands {keys.cmd_all}, "
          f"state {keys.state_all}, loop {server.loop.scheduling}", flush=True)
    t_end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not stop.is_set() and (t_end is None or time.monotonic() < t_end):
            stop.wait(0.1)
    finally:
        server.stop()
        c = server.counters()
        session.close()
        print(f"robot {name} stopped, holding: {c.applied} commands applied, {c.stale} stale, "
              f"{c.out_of_order} out of order, {c.malformed} malformed, {c.holds} holds, "
              f"{c.claims} operators in control, {c.not_controller} refused (another operator controlled)", flush=True)
    return 0
