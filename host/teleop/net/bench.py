"""`make bench-teleop-net`: command round trip and jitter, operator -> robot -> operator.

One run, every path measured in it:

- in-process robot (the baseline of the session's own stage 3): `LocalRobot.command()`
  then `state()`, the ack of the command in hand;
- a raw UDP echo of the same payload (a command's PoseStamped in CDR): what the path
  costs with nothing of ours or Zenoh's on it;
- the `cinegen robot` endpoint over Zenoh (TCP): a command until the first state that
  acknowledges it (`ack` >= its seq), which adds the robot's 1 kHz tick and its state
  publication (every 4 ms, `--state-rate 250`) to the transport;
- a Zenoh echo of the same payload (TCP, a peer that puts back what it gets): the
  transport alone, the figure to compare with raw UDP.

Paths: loopback (127.0.0.1), and two network namespaces joined by a veth pair (root
only) without and with a userspace relay of 25 ms +- 5 ms each way (the kernel has no
netem). Round trips on the operator's clock; jitter is p99 - p50. Writes a Markdown
section into docs/teleop-network.md.

And the operator's 1 kHz loop with 1, 4 and 16 viewers attached to the robot (each a
Zenoh session of its own, on loopback): the share of its ticks on time, against the same
loop with none in the same run (`--viewers-only` measures and writes just that table).
Viewers follow the robot, on machines of their own; here the operator runs on one core
and the robot with its viewers on the other (`split_cores`), as two machines' CPUs would
be, so that the row measures what the viewers do to the operator's loop through the
network and the robot, not two processes sharing a core.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cinegen.docblock import write_block

BEGIN, END = "<!-- bench-teleop-net:begin -->", "<!-- bench-teleop-net:end -->"
VIEWERS_BEGIN, VIEWERS_END = "<!-- bench-teleop-net-viewers:begin -->", "<!-- bench-teleop-net-viewers:end -->"
VIEWER_COUNTS = (0, 1, 4, 16)  # 0: the baseline of the same run
ON_TIME_GOAL = 0.995  # #19: 1 kHz held, >= 99.5 % of the ticks on time
ROBOT_FILE_EXAMPLE = "workcell"
CINEGEN = [sys.executable, "-m", "cinegen.cli"]
LAB = [sys.executable, "-m", "cinegen.teleop.net.lab"]
DELAY, JITTER = 0.025, 0.005  # s each way, the relayed path
# the robot's state messages a second: a Python operator decoding 4 messages an instant
# keeps up with 250 on a loaded 2-core machine, not with 1000 (its backlog grows)
STATE_RATE = 250


def payload() -> bytes:
    from cinegen.teleop.net import wire
    from cinegen.teleop.robot_side import RobotCommand

    return wire.encode_command_pose(RobotCommand(seq=1, t=time.time(), pose=np.array([0.4, 0.1, 0.5, 0, 0, 0, 1.0])))


def in_process(n: int = 2000) -> list[float]:
    """Round trips of the in-process robot: command() + state(), one solver step each."""
    import pinocchio as pin

    from cinegen import raff
    from cinegen.teleop.robot_side import RobotCommand
    from cinegen.teleop.settings import TeleopSettings
    from cinegen.teleop.stages.robot_local import LocalRobot

    world = raff.load(raff.example(ROBOT_FILE_EXAMPLE))
    robot = next(iter(world.robots.values()))
    side = LocalRobot(robot, TeleopSettings(), obstacles=world.obstacles)
    start = side.state().tool_se3
    out = []
    for k in range(1, n + 1):
        target = start.copy()
        target.translation = start.translation + np.array([0.0, 0.0, 0.01 * np.sin(2 * np.pi * k / 1000)])
        cmd = RobotCommand(k, k * 1e-3, pin.SE3ToXYZQUAT(target), target=target, dt=1e-3)
        t0 = time.perf_counter()
        side.command(cmd)
        st = side.state()
        out.append(time.perf_counter() - t0)
        assert st.command_seq == k
    return out


def free_port(kind=socket.SOCK_STREAM, host="127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def json_line(proc) -> dict:
    line = proc.stdout.readline()
    try:
        return json.loads(line)
    except json.JSONDecodeError:
        raise RuntimeError(f"{proc.args}: {line!r} {proc.stderr.read() if proc.stderr else ''}") from None


def start_relay(kind: str, target: str, one_way: float, jitter: float = 0.0, loss: float = 0.0,
                argv=lambda a: a) -> tuple[subprocess.Popen, str]:
    """The lab's delaying relay (`kind` tcp or udp, a process) in front of `target`
    (HOST:PORT): (the process, the 127.0.0.1:PORT that reaches target through it). Closing
    its stdin stops it. argv: wraps the command (e.g. into a network namespace)."""
    rel = subprocess.Popen(argv([*LAB, "relay", kind, "127.0.0.1:0", target, str(one_way), str(jitter), str(loss)]),
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        return rel, f"127.0.0.1:{json_line(rel)['relay']}"
    except BaseException:
        rel.kill()
        rel.wait(timeout=10)
        raise


def _run_json(argv, timeout=180, preexec_fn=None) -> dict:
    r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, preexec_fn=preexec_fn)
    if r.returncode != 0:
        raise RuntimeError(f"{argv}: {r.stderr[-800:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def udp_path(echo_ns, client_ns, host: str, n: int, lab=None, relay=False) -> list[float]:
    """Raw UDP ping-pong through an echo in `echo_ns` (None: this namespace), from a
    client in `client_ns`, optionally through a UDP relay beside the client."""
    wrap = (lambda ns, argv: lab.exec_args(ns, argv) if ns else argv)
    echo = subprocess.Popen(wrap(echo_ns, [*LAB, "udpecho", f"{host}:0"]), stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rel = None
    try:
        port = json_line(echo)["udpecho"]
        target = f"{host}:{port}"
        if relay:
            rel, target = start_relay("udp", target, DELAY, JITTER, argv=lambda a: wrap(client_ns, a))
        return _run_json(wrap(client_ns, [*LAB, "udpping", target, str(n)]))["rtt"]
    finally:
        for p in (rel, echo):
            if p is not None:
                p.stdin.close()
                p.wait(timeout=10)


def zenoh_echo_path(echo_ns, client_ns, host: str, n: int, lab=None, relay=False) -> list[float]:
    """Zenoh ping-pong of the same payload (no robot, no auth): the transport alone."""
    wrap = (lambda ns, argv: lab.exec_args(ns, argv) if ns else argv)
    port = free_port() if echo_ns is None else 7448
    echo = subprocess.Popen(wrap(echo_ns, [*LAB, "zecho", f"tcp/{host}:{port}"]), stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rel = None
    try:
        json_line(echo)
        connect = f"tcp/{host}:{port}"
        if relay:
            rel, via = start_relay("tcp", f"{host}:{port}", DELAY, JITTER, argv=lambda a: wrap(client_ns, a))
            connect = f"tcp/{via}"
        return _run_json(wrap(client_ns, [*LAB, "zping", connect, str(n)]))["rtt"]
    finally:
        for p in (rel, echo):
            if p is not None:
                p.stdin.close()
                p.wait(timeout=10)


def zenoh_path(robot_ns, client_ns, host: str, seconds: float, lab=None, relay=False) -> dict:
    """The operator probe against a `cinegen robot` listening on host (in robot_ns)."""
    wrap = (lambda ns, argv: lab.exec_args(ns, argv) if ns else argv)
    import tempfile

    port = free_port() if robot_ns is None else 7447
    endpoint = f"tcp/{host}:{port}"
    access, login = [], []
    if robot_ns is not None:  # off loopback: the endpoint asks for an operator's password
        fd, path = tempfile.mkstemp(suffix=".toml")
        with os.fdopen(fd, "w") as fh:
            fh.write('operators = ["bench"]\n[users]\nbench = "bench-secret"\n')
        access, login = ["--access", path], ["bench", "bench-secret"]
    robot = rel = None
    try:
        robot = start_robot(wrap(robot_ns, robot_argv(endpoint, *access)))
        connect = endpoint
        if relay:
            rel, via = start_relay("tcp", f"{host}:{port}", DELAY, JITTER, argv=lambda a: wrap(client_ns, a))
            connect = f"tcp/{via}"
        return _run_json(wrap(client_ns, [*LAB, "probe", connect, "puma", str(seconds), *login]))
    finally:
        if access:
            os.unlink(access[1])
        if rel is not None:
            rel.stdin.close()
            rel.wait(timeout=10)
        if robot is not None:
            robot.terminate()
            robot.communicate(timeout=30)


def robot_argv(endpoint: str, *extra: str) -> list[str]:
    return [*CINEGEN, "robot", _robot_file(), "--zenoh", endpoint, "--state-rate", str(STATE_RATE),
            "--stale-after", "0.5", *extra]


def start_robot(argv: list[str], preexec_fn=None) -> subprocess.Popen:
    """A `cinegen robot` once it says it serves (its first line), else RuntimeError."""
    robot = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
    line = robot.stdout.readline()
    if not line.startswith("robot "):
        robot.kill()
        raise RuntimeError(f"robot endpoint did not start: {line!r} {robot.stderr.read()}")
    return robot


def split_cores() -> tuple[set[int], set[int]] | None:
    """(the operator's cores, the robot side's cores): the first core this process may use
    and the others, or None on a single core (then every process shares it)."""
    if not hasattr(os, "sched_getaffinity"):
        return None
    cores = sorted(os.sched_getaffinity(0))
    return ({cores[0]}, set(cores[1:])) if len(cores) > 1 else None


def _on(cores: set[int] | None):
    """A preexec_fn that runs the child on `cores` (None: anywhere)."""
    return None if cores is None else (lambda: os.sched_setaffinity(0, cores))


def viewers_path(n: int, seconds: float) -> dict:
    """The operator probe's 1 kHz loop on loopback with `n` viewers attached to the robot
    (the operator on a core of its own when there are two: `split_cores`)."""
    operator_cores, robot_cores = split_cores() or (None, None)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    robot = start_robot(robot_argv(endpoint), preexec_fn=_on(robot_cores))
    viewers = None
    try:
        if n:
            viewers = subprocess.Popen([*LAB, "viewers", endpoint, "puma", str(n)], stdin=subprocess.PIPE,
                                       stdout=subprocess.PIPE, text=True, preexec_fn=_on(robot_cores))
            json_line(viewers)  # every viewer has states
        probe = _run_json([*LAB, "probe", endpoint, "puma", str(seconds)], preexec_fn=_on(operator_cores))
        seen = None
        if viewers is not None:
            viewers.stdin.close()
            seen = json_line(viewers)
        return {"viewers": n, "ticks": probe.get("ticks", 0), "on_time": probe.get("on_time", 0),
                "skipped": probe.get("skipped", 0), "late_p99": probe.get("late_p99_s", float("nan")),
                "viewer_rate": (float(np.median(seen["received"])) / seen["seconds"]
                                if seen and seen["seconds"] > 0 else None),
                "loop": probe.get("loop", "")}
    finally:
        if viewers is not None:
            viewers.kill()
            viewers.wait(timeout=10)
        robot.terminate()
        robot.communicate(timeout=30)


def measure_viewers(quick: bool = False) -> list[dict]:
    return [viewers_path(n, 1.0 if quick else 4.0) for n in VIEWER_COUNTS]


def render_viewers(rows: list[dict], meta: str) -> str:
    """The viewer table, without its markers."""
    out = ["", f"_Generated by `make bench-teleop-net` ({meta})._", "",
           "The operator's 1 kHz loop (the probe, SCHED_FIFO 10) driving the robot on loopback while viewers "
           "follow it (each a Zenoh session of its own, taking the state keys at 60 Hz). The operator runs on one "
           "core, the robot and the viewers on the other (two machines' CPUs; on one core all share it). A tick "
           f"is on time when it starts within one period of its deadline; goal ≥ {ON_TIME_GOAL * 100:.1f} % (#19).",
           "",
           "| viewers attached | ticks | on time | late p99 (ms) | states a viewer received a second | goal met |",
           "| ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in rows:
        share = r["on_time"] / r["ticks"] if r["ticks"] else float("nan")
        skipped = r["skipped"]
        ticks = f"{r['ticks']}" + (f" (+{skipped} skipped)" if skipped else "")
        rate = "–" if r["viewer_rate"] is None else f"{r['viewer_rate']:.0f}"
        met = "baseline" if r["viewers"] == 0 else ("yes" if share >= ON_TIME_GOAL and not skipped else "no")
        out.append(f"| {r['viewers']} | {ticks} | {share * 100:.2f} % | {_ms(r['late_p99'])} | {rate} | {met} |")
    return "\n".join(out) + "\n"


def _robot_file() -> str:
    from cinegen import raff

    return raff.example(ROBOT_FILE_EXAMPLE)


def _stats(xs) -> dict:
    a = np.asarray(xs, dtype=float)
    if a.size == 0:
        return {"n": 0, "p50": float("nan"), "p99": float("nan"), "jitter": float("nan")}
    p50, p99 = float(np.percentile(a, 50)), float(np.percentile(a, 99))
    return {"n": int(a.size), "p50": p50, "p99": p99, "jitter": p99 - p50}


def measure(quick: bool = False) -> list[dict]:
    from cinegen.teleop.net.lab import NetLab

    n, seconds = (300, 1.0) if quick else (2000, 4.0)
    rows = []

    def add(path, what, rtt, extra=""):
        rows.append({"path": path, "what": what, **_stats(rtt), "note": extra})

    def hold(path, z):  # the probe's silence after its commands: the robot's own hold figures
        v = z.get("robot", {})
        rows.append({"path": path, "what": "hold", "status": z.get("status"), "moved": z.get("moved_after_hold"),
                     "hold_after": (float(v["hold_at"]) - float(v["silent_since"])) if v.get("hold_at") else None,
                     "applied": v.get("applied"), "received": v.get("received"), "commands": z.get("commands")})

    add("in-process", "LocalRobot command() + state()", in_process(n))
    add("loopback", "raw UDP echo, same payload", udp_path(None, None, "127.0.0.1", n))
    add("loopback", "Zenoh echo, same payload", zenoh_echo_path(None, None, "127.0.0.1", n))
    z = zenoh_path(None, None, "127.0.0.1", seconds)
    add("loopback", "cinegen robot over Zenoh: command -> ack", z["rtt"], f"{z['commands']} commands")
    hold("loopback", z)
    why = NetLab.unavailable()
    if why:
        rows.append({"path": "veth", "what": f"not measured: {why}", "n": 0, "p50": float("nan"), "p99": float("nan"),
                     "jitter": float("nan"), "note": ""})
        return rows
    lab = NetLab(tag=f"cgb{os.getpid() % 10000}", subnet=200 + os.getpid() % 50).up()
    try:
        for relay, label in ((False, "veth"), (True, f"veth + relay {DELAY * 1e3:.0f} ± {JITTER * 1e3:.0f} ms each way")):
            add(label, "raw UDP echo, same payload", udp_path(lab.robot_ns, lab.op_ns, lab.robot_ip, n, lab, relay))
            add(label, "Zenoh echo, same payload", zenoh_echo_path(lab.robot_ns, lab.op_ns, lab.robot_ip, n, lab, relay))
            z = zenoh_path(lab.robot_ns, lab.op_ns, lab.robot_ip, seconds, lab, relay)
            add(label, "cinegen robot over Zenoh: command -> ack", z["rtt"], f"{z['commands']} commands")
            hold(label, z)
    finally:
        lab.down()
    return rows


def _ms(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x * 1e3:.3f}"


def render(rows: list[dict], meta: str) -> str:
    out = [BEGIN, "", f"_Generated by `make bench-teleop-net` ({meta})._", "",
           "| path | what | round trips | p50 (ms) | p99 (ms) | jitter p99−p50 (ms) | p50 / raw UDP p50 |",
           "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    holds = [r for r in rows if r["what"] == "hold"]
    rows = [r for r in rows if r["what"] != "hold"]
    base = {r["path"]: r["p50"] for r in rows if r["what"].startswith("raw UDP")}
    for r in rows:
        b = base.get(r["path"])
        ratio = "" if b is None or r["what"].startswith("raw UDP") or not np.isfinite(r["p50"]) else f"{r['p50'] / b:.1f}×"
        out.append(f"| {r['path']} | {r['what']} | {r['n']} | {_ms(r['p50'])} | {_ms(r['p99'])} | {_ms(r['jitter'])} | {ratio} |")
    if holds:
        out += ["", "The robot's hold once the probe's commands stop (its own clock: `hold_at` − `silent_since`, "
                "goal ≤ 100 ms; tool motion from the first state at or after the hold to the last, goal < 1 mm), "
                "and how many of the probe's 1 kHz commands the robot received and applied:", "",
                "| path | status after | hold after the last command (ms) | motion after the hold (mm) | "
                "commands sent / received / applied |",
                "| --- | --- | ---: | ---: | ---: |"]
        for r in holds:
            h = "–" if r["hold_after"] is None else f"{r['hold_after'] * 1e3:.1f}"
            m = "–" if r["moved"] is None else f"{r['moved'] * 1e3:.4f}"
            out.append(f"| {r['path']} | {r['status']} | {h} | {m} | {r['commands']} / {r['received']} / {r['applied']} |")
    out += ["", END]
    return "\n".join(out)


def write_section(doc: Path, section: str) -> None:
    """``section`` is render()'s block, its markers included."""
    write_block(doc, BEGIN, END, section.removeprefix(BEGIN).removesuffix(END), "bench-teleop-net")


def meta() -> str:
    """What a table says of its run (no date: a generated file carries none)."""
    return f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end"


def table_main(argv, description: str, measure, render, begin: str, end: str, quick_help: str) -> int:
    """The main of a bench module with one table: `--doc FILE` (the block between begin
    and end), `--quick`; measure(quick) -> rows, render(rows, meta) -> the block's text."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--doc", help="write the table into this Markdown file")
    ap.add_argument("--quick", action="store_true", help=quick_help)
    args = ap.parse_args(argv)
    text = render(measure(args.quick), meta())
    print(text)
    if args.doc:
        write_block(Path(args.doc), begin, end, text, "bench-teleop-net")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--doc", help="write the table into this Markdown file")
    ap.add_argument("--quick", action="store_true", help="fewer samples (a smoke run)")
    ap.add_argument("--viewers-only", action="store_true", help="measure and write only the viewers table")
    args = ap.parse_args(argv)

    if not args.viewers_only:
        section = render(measure(args.quick), meta())
        print(section)
        if args.doc:
            write_section(Path(args.doc), section)
    viewers = render_viewers(measure_viewers(args.quick), meta())
    print(viewers)
    if args.doc:
        write_block(Path(args.doc), VIEWERS_BEGIN, VIEWERS_END, viewers, "bench-teleop-net")
    return 0


if __name__ == "__main__":
    sys.exit(main())
