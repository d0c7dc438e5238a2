"""A two-host network lab on one machine, for the tests and `make bench-teleop-net`.

- `NetLab`: two network namespaces joined by a veth pair, made here and removed on close
  (root only; `NetLab.unavailable()` says why not). The addresses are inside the lab's
  own namespaces; nothing outside them is ever a target.
- `TcpRelay` / `Relay`: userspace TCP and UDP relays with delay, jitter and loss (this
  kernel has no netem). UDP: each datagram dropped or delivered at its own due time (so
  jitter reorders). TCP: in order, loss turned into what TCP makes of it, a retransmission
  delay.
- `operator_probe`: the operator side as a process of its own (a RemoteRobot sending
  commands at 1 kHz, then falling silent), printing one JSON line of what it measured.
"""

from __future__ import annotations

import heapq
import json
import os
import random
import select
import shutil
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass


@dataclass
class NetLab:
    """Namespaces `<tag>-op` (10.219.<k>.1) and `<tag>-rb` (10.219.<k>.2) on a veth pair."""

    tag: str
    subnet: int = 0

    @staticmethod
    def unavailable() -> str | None:
        if os.geteuid() != 0:
            return "network namespaces need root"
        if shutil.which("ip") is None:
            return "no 'ip' command (iproute2)"
        probe = f"cgprobe{os.getpid()}"
        r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
        if r.returncode != 0:
            return f"ip netns add is not permitted here: {r.stderr.strip()}"
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
        return None

    @property
    def op_ns(self) -> str:
        return f"{self.tag}-op"

    @property
    def robot_ns(self) -> str:
        return f"{self.tag}-rb"

    @property
    def op_ip(self) -> str:
        return f"10.219.{self.subnet}.1"

    @property
    def robot_ip(self) -> str:
        return f"10.219.{self.subnet}.2"

    def _ip(self, *args, ns: str | None = None) -> None:
        cmd = (["ip", "netns", "exec", ns] if ns else []) + ["ip", *args]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")

    def up(self) -> "NetLab":
        va, vb = f"{self.tag[:8]}o", f"{self.tag[:8]}r"
        self._ip("netns", "add", self.op_ns)
        self._ip("netns", "add", self.robot_ns)
        self._ip("link", "add", va, "type", "veth", "peer", "name", vb)
        self._ip("link", "set", va, "netns", self.op_ns)
        self._ip("link", "set", vb, "netns", self.robot_ns)
        for ns, dev, ip in ((self.op_ns, va, self.op_ip), (self.robot_ns, vb, self.robot_ip)):
            self._ip("addr", "add", f"{ip}/30", "dev", dev, ns=ns)
            self._ip("link", "set", dev, "up", ns=ns)
            self._ip("link", "set", "lo", "up", ns=ns)
        return self

    def down(self) -> None:
        for ns in (self.op_ns, self.robot_ns):  # deleting a namespace removes its veth end
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def exec_args(self, ns: str, argv: list[str]) -> list[str]:
        return ["ip", "netns", "exec", ns, *argv]

    def __enter__(self):
        return self.up()

    def __exit__(self, *exc):
        self.down()


class Relay:
    """UDP relay: listens on `listen` (host, port), forwards to `target`; the replies go
    back to the last client. Each datagram, either way, is dropped with probability
    `loss` or delivered after `delay` + uniform(0, `jitter`) seconds."""

    def __init__(self, listen, target, delay: float = 0.0, jitter: float = 0.0, loss: float = 0.0, seed: int = 0):
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(listen)
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind((listen[0] if listen[0] != "127.0.0.1" else "0.0.0.0", 0))
        self.target = target
        self.delay, self.jitter, self.loss = delay, jitter, loss
        self.rng = random.Random(seed)
        self.client = None
        self.forwarded = self.dropped = 0
        self._queue: list[tuple[float, int, socket.socket, bytes, tuple]] = []
        self._n = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="relay", daemon=True)

    @property
    def port(self) -> int:
        return self.front.getsockname()[1]

    def start(self) -> "Relay":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.front.close()
        self.back.close()

    def _schedule(self, sock, data, addr) -> None:
        if self.loss and self.rng.random() < self.loss:
            self.dropped += 1
            return
        due = time.monotonic() + self.delay + (self.rng.uniform(0.0, self.jitter) if self.jitter else 0.0)
        self._n += 1
        heapq.heappush(self._queue, (due, self._n, sock, data, addr))

    def _run(self) -> None:
        from cinegen.pacing import make_realtime

        make_realtime(30, what="relay")  # the emulated wire keeps its own timing under load
        while not self._stop.is_set():
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, sock, data, addr = heapq.heappop(self._queue)
                if addr is not None:
                    try:
                        sock.sendto(data, addr)
                        self.forwarded += 1
                    except OSError:
                        pass
            timeout = max(0.0, self._queue[0][0] - now) if self._queue else 0.05
            readable, _, _ = select.select([self.front, self.back], [], [], min(timeout, 0.05))
            for sock in readable:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    continue
                if sock is self.front:
                    self.client = addr
                    self._schedule(self.back, data, self.target)
                else:
                    self._schedule(self.front, data, self.client)


class TcpRelay:
    """TCP relay for one connection: each chunk read is forwarded after `delay` +
    uniform(0, `jitter`) s, in order (a stream cannot reorder); a lost segment is what
    TCP turns loss into, a retransmission: with probability `loss` a chunk waits `rto`
    more (the Linux minimum RTO is 200 ms), and what follows it waits behind it."""

    def __init__(self, listen, target, delay=0.0, jitter=0.0, loss=0.0, rto=0.2, seed=0):
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(listen)
        self.server.listen(4)
        self.target = target
        self.delay, self.jitter, self.loss, self.rto = delay, jitter, loss, rto
        self.rng = random.Random(seed)
        self.retransmits = 0
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []

    @property
    def port(self) -> int:
        return self.server.getsockname()[1]

    def start(self) -> "TcpRelay":
        t = threading.Thread(target=self._accept, name="tcp-relay", daemon=True)
        t.start()
        self._threads.append(t)
        return self

    def stop(self) -> None:
        self._stop.set()
        self.server.close()

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                a, _ = self.server.accept()
            except OSError:
                return
            b = socket.create_connection(self.target)
            for s in (a, b):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            for src, dst in ((a, b), (b, a)):
                t = threading.Thread(target=self._pump, args=(src, dst), daemon=True)
                t.start()

    def _pump(self, src, dst) -> None:
        from cinegen.pacing import make_realtime

        make_realtime(30, what="relay")  # the emulated wire keeps its own timing under load
        queue: list[tuple[float, bytes]] = []
        cond = threading.Condition()

        def sender():
            make_realtime(30, what="relay")
            while True:
                with cond:
                    while not queue:
                        cond.wait()
                    due, data = queue[0]
                    now = time.monotonic()
                    if due > now:
                        cond.wait(due - now)
                        continue
                    queue.pop(0)
                if not data:
                    dst.close()
                    return
                try:
                    dst.sendall(data)
                except OSError:
                    return

        threading.Thread(target=sender, daemon=True).start()
        last = 0.0
        while True:
            try:
                data = src.recv(65536)
            except OSError:
                data = b""
            due = time.monotonic() + self.delay + (self.rng.uniform(0.0, self.jitter) if self.jitter else 0.0)
            if data and self.loss and self.rng.random() < self.loss:
                self.retransmits += 1
                due += self.rto
            last = due = max(due, last)  # in order
            with cond:
                queue.append((due, data))
                cond.notify()
            if not data:
                return


def relay_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab relay tcp|udp LISTEN_HOST:PORT TARGET_HOST:PORT DELAY JITTER LOSS"""
    args = list(sys.argv[2:] if argv is None else argv)
    kind = {"tcp": TcpRelay, "udp": Relay}[args.pop(0)]
    (lh, lp), (th, tp) = (a.rsplit(":", 1) for a in args[:2])
    relay = kind((lh, int(lp)), (th, int(tp)), *map(float, args[2:5])).start()
    print(json.dumps({"relay": relay.port}), flush=True)
    try:
        sys.stdin.read()  # until the parent closes our stdin
    finally:
        relay.stop()
    return 0


def udp_echo_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab udpecho HOST:PORT  (the raw-UDP baseline's far end)"""
    args = list(sys.argv[2:] if argv is None else argv)
    host, port = args[0].rsplit(":", 1)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, int(port)))
    print(json.dumps({"udpecho": sock.getsockname()[1]}), flush=True)
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            readable, _, _ = select.select([sock], [], [], 0.1)
            if readable:
                data, addr = sock.recvfrom(65536)
                sock.sendto(data, addr)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    sys.stdin.read()  # until the parent closes our stdin
    stop.set()
    t.join(timeout=2)
    sock.close()
    return 0


def udp_ping_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab udpping HOST:PORT N: N ping-pongs of a command's
    payload, one a millisecond at most; prints {"rtt": [...], "lost": k}."""
    from cinegen.pacing import make_realtime
    from cinegen.teleop.net.bench import payload

    args = list(sys.argv[2:] if argv is None else argv)
    host, port = args[0].rsplit(":", 1)
    n = int(args[1])
    data = payload()
    make_realtime(10, what="udp ping")  # as the operator's loop
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(1.0)
    rtt, lost = [], 0
    for k in range(n):
        msg = k.to_bytes(4, "little") + data
        t0 = time.perf_counter()
        sock.sendto(msg, (host, int(port)))
        try:
            while True:
                back, _ = sock.recvfrom(65536)
                if back[:4] == msg[:4]:
                    break
            rtt.append(time.perf_counter() - t0)
        except socket.timeout:
            lost += 1
        rest = 1e-3 - (time.perf_counter() - t0)
        if rest > 0:
            time.sleep(rest)
    print(json.dumps({"rtt": rtt, "lost": lost}), flush=True)
    return 0


def zenoh_echo_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab zecho LISTEN [USER PASSWORD]: puts back on
    bench/pong what comes on bench/ping (the Zenoh transport alone, no robot)."""
    import zenoh

    from cinegen.teleop.net.zconfig import session_config

    args = list(sys.argv[2:] if argv is None else argv)
    session = zenoh.open(session_config(listen=[args[0]]))
    pub = session.declare_publisher("bench/pong", express=True)
    sub = session.declare_subscriber("bench/ping", lambda s: pub.put(s.payload.to_bytes()))
    print(json.dumps({"zecho": args[0]}), flush=True)
    sys.stdin.read()
    sub.undeclare()
    session.close()
    return 0


def zenoh_ping_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab zping CONNECT N: N ping-pongs of a command's
    payload through a zecho, one a millisecond at most; prints {"rtt": [...], "lost": k}."""
    import zenoh

    from cinegen.pacing import make_realtime
    from cinegen.teleop.net.bench import payload
    from cinegen.teleop.net.zconfig import session_config

    args = list(sys.argv[2:] if argv is None else argv)
    n = int(args[1])
    session = zenoh.open(session_config(connect=[args[0]]))
    got = threading.Event()
    want = [b""]

    def on_pong(sample):
        if sample.payload.to_bytes()[:4] == want[0]:
            got.set()

    sub = session.declare_subscriber("bench/pong", on_pong)
    pub = session.declare_publisher("bench/ping", express=True, congestion_control=zenoh.CongestionControl.DROP)
    t_end = time.monotonic() + 60
    while not pub.matching_status.matching and time.monotonic() < t_end:
        time.sleep(0.01)
    time.sleep(0.5)  # the pong subscription's declaration reaches the echo too
    make_realtime(10, what="zenoh ping")
    data = payload()
    rtt, lost = [], 0
    for k in range(n):
        want[0] = k.to_bytes(4, "little")
        got.clear()
        t0 = time.perf_counter()
        pub.put(want[0] + data)
        if got.wait(1.0):
            rtt.append(time.perf_counter() - t0)
        else:
            lost += 1
        rest = 1e-3 - (time.perf_counter() - t0)
        if rest > 0:
            time.sleep(rest)
    sub.undeclare()
    session.close()
    print(json.dumps({"rtt": rtt, "lost": lost}), flush=True)
    return 0


def operator_probe(argv=None) -> int:
    """python -m cinegen.teleop.net.lab probe CONNECT ROBOT SECONDS [USER PASSWORD]

    Waits for the robot's state, drives the tool 1 cm up and back at 1 kHz for SECONDS,
    then falls silent and watches the robot hold; prints one JSON line: the command ->
    acknowledged-state round trips (operator clock; one-way times need one clock), the
    robot's own hold figures (its clock) and how far the tool moved after the hold."""
    import numpy as np
    import zenoh

    from cinegen.pacing import PacedLoop
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import session_config
    from cinegen.teleop.robot_side import RobotCommand

    args = list(sys.argv[2:] if argv is None else argv)
    connect, robot, seconds = args[0], args[1], float(args[2])
    user, password = (args[3], args[4]) if len(args) >= 5 else (None, None)
    session = zenoh.open(session_config(connect=[connect], user=user, password=password))
    rr = RemoteRobot(session, robot)
    t0 = time.monotonic()
    while rr.states == 0 and time.monotonic() - t0 < 60:
        time.sleep(0.01)
    while not rr.commands_routed() and time.monotonic() - t0 < 60:
        time.sleep(0.01)
    out = {"connected": rr.states > 0, "routed": rr.commands_routed()}
    if rr.states:
        start = rr.state().tool.copy()
        sent: dict[int, float] = {}
        rtt: list[float] = []
        last_ack = [0]
        k = [0]

        def tick():
            now = time.monotonic()
            st = rr.state()
            if st.command_seq != last_ack[0] and st.command_seq in sent:
                rtt.append(now - sent[st.command_seq])
                last_ack[0] = st.command_seq
            k[0] += 1
            p = start.copy()
            p[2] += 0.01 * np.sin(np.pi * k[0] * 1e-3 / seconds)
            sent[k[0]] = now
            rr.command(RobotCommand(seq=k[0], t=time.time(), pose=p))

        loop = PacedLoop(tick, period=1e-3, name="probe", realtime=10).start()  # the operator's loop: SCHED_FIFO 10
        time.sleep(seconds)
        loop.stop()
        history = []
        t_end = time.monotonic() + 0.6
        while time.monotonic() < t_end:
            st = rr.state()
            if not history or st.t != history[-1][0]:
                history.append((st.t, st.tool[:3].copy()))
            time.sleep(0.002)
        st, rep = rr.state(), rr.status
        values = rep.values if rep is not None else {}
        # motion after the hold, on the robot's clock: its first state at or after hold_at
        # against its last one
        moved = None
        if values.get("hold_at"):
            after = [p for t, p in history if t >= float(values["hold_at"])]
            if after:
                moved = float(np.linalg.norm(after[-1] - after[0]))
        late = np.asarray(loop.meter.late) if loop.meter.late else np.zeros(1)
        out.update({"commands": k[0], "rtt": rtt, "status": st.status.value, "reason": st.reason,
                    "moved_after_hold": moved, "robot": values, "loop": loop.scheduling,
                    # the operator's 1 kHz loop: a tick is on time when it starts within one period
                    # of its deadline (ticks skipped to catch up count as late)
                    "ticks": int(late.size), "on_time": int(np.count_nonzero(late <= 1e-3)),
                    "skipped": int(loop.dropped), "late_p99_s": float(np.percentile(late, 99))})
    rr.close()
    session.close()
    print(json.dumps(out), flush=True)
    return 0


def viewers_main(argv=None) -> int:
    """python -m cinegen.teleop.net.lab viewers CONNECT ROBOT N

    N viewers of the robot, each a Zenoh session of its own (as N machines would have),
    each subscribed to the robot's state keys and taking what came at a UI's 60 Hz
    (counted, not decoded: the load a viewer puts on the robot and the network is the
    same). Prints {"ready": N} once every viewer has states, runs until its stdin closes,
    then prints {"received": [...], "seconds": S}."""
    import zenoh

    from cinegen.teleop.net.wire import Keys
    from cinegen.teleop.net.zconfig import session_config

    args = list(sys.argv[2:] if argv is None else argv)
    connect, robot, n = args[0], args[1], int(args[2])
    sessions = [zenoh.open(session_config(connect=[connect])) for _ in range(n)]
    subs = [s.declare_subscriber(Keys(robot).state_all, zenoh.handlers.RingChannel(256)) for s in sessions]
    got = [0] * n
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    ready, t0 = False, None
    while not stop.wait(1 / 60):
        for i, sub in enumerate(subs):
            while sub.try_recv() is not None:
                got[i] += 1
        if not ready and all(got):
            ready, t0 = True, time.monotonic()
            got = [0] * n  # counted from here: every viewer attached
            print(json.dumps({"ready": n}), flush=True)
    seconds = time.monotonic() - t0 if t0 is not None else 0.0
    for s in sessions:
        s.close()
    print(json.dumps({"received": got, "seconds": seconds}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit({"relay": relay_main, "probe": operator_probe, "viewers": viewers_main, "udpecho": udp_echo_main,
              "udpping": udp_ping_main,
              "zecho": zenoh_echo_main, "zping": zenoh_ping_main}[sys.argv[1]]())
