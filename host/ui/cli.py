"""`cinegen ui ROBOT.raff`: serve the 3-D interface until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from cinegen.errors import CinegenError
from cinegen.pacing import add_realtime_arguments, realtime_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot", type=Path, help="RAFF file (or a URDF) describing the robot")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=None,
                        help="HTTP/websocket port; busy is an error (default: 8080 or the next free one)")
    parser.add_argument("--robot-id", default=None, help="which robot of a multi-robot RAFF world (default: the first)")
    parser.add_argument("--frames", action="store_true", help="show link frames")
    parser.add_argument("--no-watch", action="store_true", help="do not reload when the file changes on disk")
    parser.add_argument("--scene-rate", type=float, default=60.0, help="scene updates per second (default 60)")
    add_realtime_arguments(parser, "the 1 kHz kinematics loops")
    parser.add_argument("--task-dir", type=Path, default=Path("."), help="where exported tasks are written")
    parser.add_argument("--follow", metavar="ENDPOINT", default=None,
                        help="follow the `cinegen robot` at this Zenoh endpoint read-only (a viewer: it draws "
                             "what the robot publishes and commands nothing)")
    parser.add_argument("--robot-name", default=None, help="with --follow: the robot's name in the key expressions "
                        "(its --name; default the robot id)")
    parser.add_argument("--user", default=None, help="with --follow: a user of the robot's access file")
    parser.add_argument("--password-file", default=None, help="with --follow: the user's password (first line)")
    parser.add_argument("--robot-wait", type=float, default=10.0,
                        help="with --follow: how long to wait for the robot's first state (s, default 10)")
    from cinegen.teleop.net.zconfig import add_tls_arguments

    add_tls_arguments(parser, listening=False)


def _stop_on_sigterm(_signum, _frame) -> None:
    raise KeyboardInterrupt  # the same clean shutdown as Ctrl-C


def run(args: argparse.Namespace) -> int:
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    from cinegen.ui.app import UiApp, UiOptions

    port_required = args.port is not None
    args.port = 8080 if args.port is None else args.port
    if not 1 <= args.port <= 65535:
        raise CinegenError(f"--port {args.port}: expected 1..65535")
    if args.scene_rate <= 0:
        raise CinegenError(f"--scene-rate {args.scene_rate}: expected > 0")
    if not args.task_dir.is_dir():
        raise CinegenError(f"--task-dir {args.task_dir}: not a directory")
    realtime, cpu = realtime_options(args)
    options = UiOptions(host=args.host, port=args.port, port_required=port_required, scene_rate=args.scene_rate, watch=not args.no_watch,
                        show_frames=args.frames, task_dir=args.task_dir, robot_id=args.robot_id,
                        realtime=realtime, realtime_cpu=cpu)
    tls = _follow_settings(args)  # checked before anything is served
    try:
        app = UiApp(args.robot, options)
    except OSError as exc:
        raise CinegenError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}") from None
    follow = None
    try:
        if args.follow is not None:
            follow = _follow(app, args, tls)
        # The 1 kHz loop runs in its own process (docs/ui.md); the scene thread still shares
        # this one with viser: a shorter switch interval (CPython default 5 ms) keeps it smooth.
        sys.setswitchinterval(5e-4)
        app.start()
        if follow is not None:
            follow.start()
        following = f", following {follow.remote.keys.robot} at {args.follow}" if follow is not None else ""
        print(f"cinegen ui: {args.robot} at http://{args.host}:{app.port}/{following}  (Ctrl-C to stop)", flush=True)
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0  # Ctrl-C or SIGTERM: a normal way to stop the server
    finally:
        if follow is not None:
            follow.stop()
            follow.remote.close()
        app.stop()


def _follow_settings(args):
    """The --follow options checked (one line each when wrong); the endpoint's Tls or None."""
    if args.follow is None:
        if args.robot_name or args.user or args.password_file or args.tls_ca or args.tls_cert or args.tls_key:
            raise CinegenError("--robot-name, --user, --password-file and --tls-* go with --follow ENDPOINT")
        return None
    from cinegen.teleop.net.zconfig import Tls, check_endpoint

    check_endpoint(args.follow)
    if not args.robot_wait > 0:
        raise CinegenError(f"--robot-wait must be > 0 s, got {args.robot_wait:g}")
    if (args.user is None) != (args.password_file is None):
        raise CinegenError("--user and --password-file go together")
    return Tls.from_args(args, [args.follow], listening=False)


def _follow(app, args, tls=None):
    """The viewer's bridge to the robot at --follow, once its first state is here."""
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.wire import Keys
    from cinegen.teleop.net.zconfig import check_endpoint, open_session
    from cinegen.ui.follow import FollowBridge

    endpoint = check_endpoint(args.follow)
    robot = app.teleop_view.robot
    name = Keys(args.robot_name or app.primary).robot
    session = open_session(endpoint, args.user, args.password_file, tls=tls)
    remote = RemoteRobot(session, name, nq=robot.model.nq, own_session=True,
                         operator=f"viewer-{session.info.zid()}")  # never sends: the id is for the log only
    if not remote.wait_for_state(args.robot_wait, commands=False):
        remote.close()
        raise CinegenError(f"no robot {name!r} answered at {endpoint} within {args.robot_wait:g} s: start "
                           f"`cinegen robot FILE --zenoh {endpoint}` there (or check --robot-name, and --user with "
                           "--password-file: a wrong password is answered by nothing)")
    nq = remote.state().q.size
    if nq != robot.model.nq:
        remote.close()
        raise CinegenError(f"robot {name!r} at {endpoint} has {nq} joints, {app.primary} of the file has "
                           f"{robot.model.nq}: not the same robot")
    return FollowBridge(app, remote, endpoint, rate=min(args.scene_rate, 60.0))
