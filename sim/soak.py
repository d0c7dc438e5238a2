"""`make soak` (issue 18): the reference client (docs/examples/minimal_client.py) holds 1 N
for SOAK_S seconds on `cinegen sim` and on the QEMU image, through a loopback proxy that
turns ~10 % of its frames into bad ones (counted by kind), while other clients come and go
on the device's other endpoint: one that reads a while and leaves, one that never reads,
one refused. Checks: no false timeout, no endpoint starved, counters that add up.

    .venv/bin/python -m cinegen.sim.soak [--seconds S] [--target sim|qemu|both] [--doc FILE]
"""

from __future__ import annotations

import argparse
import binascii
import json
import os
import random
import select
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from cinegen.docblock import write_block

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "docs" / "examples" / "minimal_client.py"
DOC = ROOT / "docs" / "sim.md"
BEGIN, END = "<!-- soak:begin -->", "<!-- soak:end -->"
KINDS = ("bad_crc", "bad_cobs", "wrong_length", "unknown_id", "garbage")
BAD_RATE = 0.10
# At most this many client frames in a row are replaced: the reference client holds its
# force with one frame per 10 ms of device time, so the loss alone silences it for at most
# (MAX_BAD_RUN + 1) x 10 ms, below the 50 ms heartbeat timeout. Drawn independently, a run
# of five would come once per 10^5 frames (a 10-minute soak on the simulator sends ~2 x 10^4): the
# timeout would then be the injected loss's, true, and prove nothing about the device.
MAX_BAD_RUN = 2
STALL_MAX_S = 900.0  # a client that never reads and still has nothing dropped after this: stuck
# The simulator at a quarter of real time: the reference client (Python, cantools on every
# state) must answer within the 50 ms heartbeat timeout on the device's clock, and on a
# loaded 2-core machine it is sometimes off the CPU for longer than that (then the
# timeout is true, not false). What the soak checks does not depend on the device's pace.
SIM_SPEED = 0.25
STATE_ID, MODE_CMD_ID = 257, 65      # dev_state_fd, host_mode_cmd (node 1)
UNKNOWN_ID = (50 << 5) | 1           # function 50: no CINEGEN message
PARAM_REQ_ID, PARAM_RESP_ID = 609, 641  # host_param_req, dev_param_resp (node 1, channel 0)
# The device's own counters read over the wire before and after the run (the same on the
# simulator and on QEMU). serial_rx_frames first: each read round's later requests are
# counted by the next round's first one (see wire_counts).
COUNTERS = ("serial_rx_frames", "serial_rx_dropped", "rx_bad", "serial_tx_dropped", "tick_count", "host_gap_max_us")
GAUGES = ("host_gap_max_us",)  # a maximum since power-on, not a count: its value after the run
FORCES = 4


def crc16(data: bytes) -> int:  # CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), as docs/protocol.md
    return binascii.crc_hqx(data, 0xFFFF)


def cobs_encode(raw: bytes) -> bytes:
    out = bytearray()
    for block in raw.split(b"\x00"):
        out += bytes([len(block) + 1]) + block  # packets here are < 254 bytes
    return bytes(out)


def cobs_decode(enc: bytes) -> bytes | None:
    out, i = bytearray(), 0
    while i < len(enc):
        code = enc[i]
        if code == 0 or i + code > len(enc) + (code == 1) or (i + code > len(enc) and code != 1):
            return None
        out += enc[i + 1:i + code]
        i += code
        if i < len(enc) and code < 0xFF:
            out.append(0)
    return bytes(out)


def valid_raw(packet: bytes) -> bytes | None:
    """The decoded frame if `packet` (no delimiter) passes the device's deframer checks."""
    raw = cobs_decode(packet) if packet else None
    if raw is None or len(raw) < 5 or raw[2] != len(raw) - 5 or crc16(raw) != 0:
        return None
    return raw if (raw[0] | raw[1] << 8) <= 0x7FF else None


def frame(fid: int, payload: bytes, length: int | None = None, crc_xor: int = 0) -> bytes:
    raw = bytes([fid & 0xFF, fid >> 8, len(payload) if length is None else length]) + payload
    raw += (crc16(raw) ^ crc_xor).to_bytes(2, "big")
    return cobs_encode(raw) + b"\x00"


def bad_frame(kind: str, raw: bytes, rng: random.Random) -> bytes:
    """One bad packet (with its delimiter) the device's deframer or dispatcher must drop."""
    fid, payload = raw[0] | raw[1] << 8, raw[3:-2]
    if kind == "bad_crc":
        return frame(fid, payload, crc_xor=1 << rng.randrange(16))
    if kind == "bad_cobs":  # a code byte pointing past the end of the packet
        enc = bytearray(frame(fid, payload)[:-1])
        enc[0] = min(0xFF, len(enc) + 1 + rng.randrange(3))
        return bytes(enc) + b"\x00"
    if kind == "wrong_length":  # CRC right, length byte off by one
        return frame(fid, payload, length=len(payload) + rng.choice((-1, 1)))
    if kind == "unknown_id":  # a well-formed frame of no CINEGEN message: the dispatcher's drop
        return frame(UNKNOWN_ID, bytes(rng.randrange(256) for _ in range(8)))
    while True:  # garbage: no zero byte inside, never a valid frame by chance
        junk = bytes(rng.randrange(1, 256) for _ in range(rng.randrange(1, 40)))
        if valid_raw(junk) is None:
            return junk + b"\x00"


def read_counters(url: str, timeout: float = 30.0) -> dict[str, int]:
    """COUNTERS of the device on the serial line at `url` (socket://), asked one at a time
    with host_param_req reads (docs/firmware.md, "Counters"): nothing else is sent, so the
    round adds exactly len(COUNTERS) frames to the device's serial_rx_frames."""
    from cinegen.device.counters import COUNTERS as TABLE  # noqa: PLC0415

    ids = {c.name: c.id for c in TABLE}
    host, port = url[len("socket://"):].rsplit(":", 1)
    out: dict[str, int] = {}
    with socket.create_connection((host, int(port)), timeout=timeout) as sock:
        sock.sendall(b"\x00")  # ends any half packet a previous host left in the device's deframer
        rx = b""
        for name in COUNTERS:
            cid = ids[name]
            sock.sendall(frame(PARAM_REQ_ID, bytes([0, 0]) + cid.to_bytes(2, "little") + bytes(4)))
            deadline = time.monotonic() + timeout
            while name not in out:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"no answer to the read of counter {name} within {timeout:g} s")
                data = sock.recv(65536)
                if not data:
                    raise RuntimeError("the device closed the line while its counters were read")
                *packets, rx = (rx + data).split(b"\x00")
                for p in packets:
                    raw = valid_raw(p)
                    if raw is None or (raw[0] | raw[1] << 8) != PARAM_RESP_ID or raw[2] != 8:
                        continue
                    pl = raw[3:-2]
                    if int.from_bytes(pl[2:4], "little") == cid and pl[0] >> 4 == 0:  # status ok
                        out[name] = int.from_bytes(pl[4:8], "little")
    return out


def wire_counts(before: dict[str, int], after: dict[str, int]) -> dict[str, int]:
    """What the device counted between two read rounds, less the first round's own frames
    after its serial_rx_frames read and the second round's first request."""
    d = {k: after[k] if k in GAUGES else (after[k] - before[k]) & 0xFFFFFFFF for k in COUNTERS}
    d["serial_rx_frames"] -= len(COUNTERS)
    return d


@dataclass
class StreamCheck:
    """dev_state_fd frames on one stream: how many, seq gaps, states seen, device ticks."""

    states: int = 0
    gaps: int = 0            # states missing between two received (seq jumps)
    bad: int = 0             # packets from the device that failed the checks
    forces: int = 0          # states in forces_enabled
    timeout_states: int = 0  # states whose active_faults hold heartbeat_timeout
    left_forces: int = 0     # forces_enabled -> another state (before the release)
    first_ts: int | None = None
    last_ts: int = 0
    left_at: list = field(default_factory=list)  # (device s since the first state, new state)
    _seq: int | None = None
    _state: int | None = None
    _rx: bytes = b""
    _synced: bool = False  # a stream joined while it runs starts mid-frame: from its first delimiter on

    def feed(self, data: bytes) -> None:
        if not self._synced:
            at = data.find(b"\x00")
            if at < 0:
                return
            data, self._synced = data[at + 1:], True
        *packets, self._rx = (self._rx + data).split(b"\x00")
        for p in packets:
            if not p:
                continue
            raw = valid_raw(p)
            if raw is None:
                self.bad += 1
                continue
            if (raw[0] | raw[1] << 8) != STATE_ID or raw[2] != 48:
                continue
            pl = raw[3:-2]
            seq, state = pl[28] | pl[29] << 8, pl[24] & 0x0F
            ts = int.from_bytes(pl[32:36], "little")
            if self._seq is not None:
                self.gaps += (seq - self._seq - 1) & 0xFFFF
            if self._state == FORCES and state != FORCES:
                self.left_forces += 1
                self.left_at.append((round(((ts - self.first_ts) & 0xFFFFFFFF) * 1e-6, 3), state,
                                     pl[26] | pl[27] << 8))
            self._seq, self._state = seq, state
            self.states += 1
            self.forces += state == FORCES
            self.timeout_states += pl[26] & 1  # FaultIndex 0: heartbeat_timeout
            if self.first_ts is None:
                self.first_ts = ts
            self.last_ts = ts

    @property
    def state(self) -> int | None:
        return self._state

    @property
    def ticks(self) -> int:  # device ticks (1 ms) from the first state to the last, both in
        return 0 if self.first_ts is None else ((self.last_ts - self.first_ts) & 0xFFFFFFFF) // 1000 + 1


@dataclass
class Proxy:
    """Loopback TCP between the reference client and the device's serial line (a socket://
    URL or a pty path): passes the device's bytes as they come, and replaces ~10 % of the
    client's frames by bad ones (a mode command passes, its bad frame goes before it)."""

    upstream: str
    seed: int = 18
    valid: int = 0                      # client frames passed unchanged
    max_gap: float = 0.0                # longest wall-clock silence between two of them in forces (s)
    max_gap_dev: int = 0                # ... on the device's clock, as its states show (us)
    client_bad: int = 0                 # client packets that were not valid (must be 0)
    injected: dict = field(default_factory=lambda: dict.fromkeys(KINDS, 0))
    bad_run: int = 0                    # client frames replaced in a row, now
    longest_bad_run: int = 0
    down: StreamCheck = field(default_factory=StreamCheck)

    def __post_init__(self):
        self.rng = random.Random(self.seed)
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.url = "socket://127.0.0.1:%d" % self.sock.getsockname()[1]
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _open_upstream(self) -> int:
        if self.upstream.startswith("socket://"):
            host, port = self.upstream[len("socket://"):].rsplit(":", 1)
            self._up = socket.create_connection((host, int(port)))
            self._up.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return self._up.fileno()
        import tty  # noqa: PLC0415
        fd = os.open(self.upstream, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(fd)
        self._up = fd
        return fd

    def _run(self) -> None:
        client, _ = self.sock.accept()
        client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        up = self._open_upstream()
        pending = b""
        try:
            while True:
                r, _, _ = select.select([client, up], [], [], 0.5)
                if up in r:
                    data = os.read(up, 65536)
                    if not data:
                        break
                    self.down.feed(data)
                    client.sendall(data)
                if client in r:
                    data = client.recv(65536)
                    if not data:
                        break
                    *packets, pending = (pending + data).split(b"\x00")
                    out = bytearray()
                    for p in packets:
                        if not p:
                            continue
                        out += self._pass(p)
                    os.write(up, bytes(out)) if out else None
        except OSError:
            pass
        finally:
            client.close()
            self.sock.close()
            self._up.close() if isinstance(self._up, socket.socket) else os.close(self._up)
            self.done.set()

    def _pass(self, p: bytes) -> bytes:
        raw = valid_raw(p)
        if raw is None:
            self.client_bad += 1
            return p + b"\x00"
        now, dev_now = time.monotonic(), self.down.last_ts
        if self.valid and self.down.state == FORCES:  # (before the forces, the client waits on purpose)
            self.max_gap = max(self.max_gap, now - self._last)
            self.max_gap_dev = max(self.max_gap_dev, (dev_now - self._last_dev) & 0xFFFFFFFF)
        self._last, self._last_dev = now, dev_now
        if self.bad_run >= MAX_BAD_RUN or self.rng.random() >= BAD_RATE:
            self.valid += 1
            self.bad_run = 0
            return p + b"\x00"
        self.bad_run += 1
        self.longest_bad_run = max(self.longest_bad_run, self.bad_run)
        kind = self.rng.choice(KINDS)
        self.injected[kind] += 1
        bad = bad_frame(kind, raw, self.rng)
        if (raw[0] | raw[1] << 8) == MODE_CMD_ID:  # sent once (homing): let it through too
            self.valid += 1
            self.bad_run = 0
            return bad + p + b"\x00"
        return bad


class Visitors:
    """Other clients on another endpoint of the same serial line, in turn until stopped:
    one that reads for a while and leaves (its stream checked like the client's), one that
    connects and never reads, and while each is on, one more that must be refused (on
    QEMU, which has one line: only the refused ones)."""

    def __init__(self, url: str, truth=None) -> None:
        host, port = url[len("socket://"):].rsplit(":", 1)
        self.addr, self.truth, self.readers = (host, int(port)), truth, truth is not None
        self.stalls_dropped = self.stalls_stuck = self.silent_seen = 0
        self.reads = self.stalls = self.attempts = self.refused_seen = self.reader_bytes = 0
        self.reader = StreamCheck()
        self.reader_gaps = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _refused(self) -> None:
        """A second connection: closed at once by the device's server (EOF, no data)."""
        self.attempts += 1
        try:
            with socket.create_connection(self.addr, timeout=2.0) as s:
                s.settimeout(2.0)
                if s.recv(1) == b"":
                    self.refused_seen += 1
        except (TimeoutError, socket.timeout):
            self.silent_seen += 1  # connected, not one byte in 2 s (QEMU: the listen backlog)
        except ConnectionError:
            self.refused_seen += 1

    def _dropped(self) -> int:
        return self.truth.request(op="stats")["serial"]["socket"]["dropped"]

    def _stall(self) -> None:
        """Until the device's server has dropped bytes for the client that never reads (it
        asks the ground truth), the soak ends, or STALL_MAX_S (then counted as a failure)."""
        before, end = self._dropped(), time.monotonic() + STALL_MAX_S
        while not self.stop.wait(0.2):
            if self._dropped() > before:
                self.stalls_dropped += 1
                return
            if time.monotonic() > end:
                self.stalls_stuck += 1
                return

    def _run(self) -> None:
        while not self.stop.is_set():
            if self.readers:
                with socket.create_connection(self.addr) as s:  # reads 2 s, then leaves
                    self.reads += 1
                    check, end = StreamCheck(), time.monotonic() + 2.0
                    self._refused()
                    while time.monotonic() < end:
                        if select.select([s], [], [], 0.1)[0]:
                            data = s.recv(65536)
                            self.reader_bytes += len(data)
                            check.feed(data)
                    self.reader.states += check.states
                    self.reader.gaps += check.gaps
                    self.reader.bad += check.bad
                if self.stop.wait(0.5):
                    break
                s = socket.socket()
                s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
                s.connect(self.addr)                    # never reads: until its bytes are dropped
                self.stalls += 1
                self._refused()
                self._stall()
                s.close()
            else:
                self._refused()
            self.stop.wait(0.5)


def _lower_priority() -> None:
    """The device runs a few nice levels below the host side: on a loaded machine a starved
    simulator falls behind and resyncs (its virtual time stops), while a starved client
    really goes silent, and a heartbeat timeout for it would be right, not false."""
    os.nice(9)


def run_client(url: str, seconds: float) -> tuple[int, str]:
    proc = subprocess.run([sys.executable, str(CLIENT), url, "--hold", str(seconds)],
                          capture_output=True, text=True, timeout=seconds + 600)
    return proc.returncode, (proc.stdout + proc.stderr).strip()


def soak_sim(seconds: float, seed: int = 18, speed: float = SIM_SPEED) -> dict:
    from cinegen.sim.truth_server import TruthClient  # noqa: PLC0415

    sim = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "sim", "--json", "--seed", str(seed), "--speed", str(speed),
                            "--duration", str(seconds + 900)], stdout=subprocess.PIPE,
                           stderr=subprocess.DEVNULL, text=True, preexec_fn=_lower_priority)
    try:
        line = sim.stdout.readline()
        if not line:
            raise RuntimeError("cinegen sim did not start")
        ep = json.loads(line)
        truth = TruthClient(ep["truth"])
        st0, stats0 = truth.status(), truth.request(op="stats")
        wire0 = read_counters(ep["serial_socket"])
        proxy = Proxy(ep["serial_pty"], seed=seed)
        visitors = Visitors(ep["serial_socket"], TruthClient(ep["truth"]))
        visitors.thread.start()
        code, out = run_client(proxy.url, seconds)
        proxy.done.wait(10)
        visitors.stop.set()
        visitors.thread.join(30)
        time.sleep(0.5)  # the last bytes through the pty reach the device
        wire1 = read_counters(ep["serial_socket"])
        st1, stats1 = truth.status(), truth.request(op="stats")
    finally:
        sim.terminate()
        sim.wait(timeout=30)
    faults = st1["fault_names"] if "fault_names" in st1 else st1.get("faults")
    return _result(f"sim x{speed:g}", seconds, code, out, proxy, visitors, wire_counts(wire0, wire1), device={
        # the ground truth, a second account: it also saw both counter read rounds
        "rx_frames": st1["rx_frames"] - st0["rx_frames"] - 2 * len(COUNTERS),
        "rx_dropped": st1["rx_dropped"] - st0["rx_dropped"],
        "tx_dropped": st1["tx_dropped"] - st0["tx_dropped"],
        "ticks": st1["tick_count"] - st0["tick_count"],
        "dropped_full_host": stats1["stats"]["dropped_full_host"] - stats0["stats"]["dropped_full_host"],
        "refused": stats1["serial"]["socket"]["refused"] - stats0["serial"]["socket"]["refused"],
        "dropped_socket": stats1["serial"]["socket"]["dropped"] - stats0["serial"]["socket"]["dropped"],
        "heartbeat_timeout": "heartbeat_timeout" in (faults or []),
    })


def soak_qemu(seconds: float, seed: int = 18) -> dict:
    sys.path.insert(0, str(ROOT / "hil_tests"))
    from serve_qemu import served  # noqa: PLC0415  (hil_tests is not a package)

    with served(preexec_fn=_lower_priority) as board:
        wire0 = read_counters(board["url"])  # (its one serial line is free until the proxy takes it)
        proxy = Proxy(board["url"], seed=seed)
        visitors = Visitors(board["url"])
        visitors.thread.start()
        code, out = run_client(proxy.url, seconds)
        proxy.done.wait(10)
        visitors.stop.set()
        visitors.thread.join(30)
        wire1 = read_counters(board["url"])
    return _result("qemu", seconds, code, out, proxy, visitors, wire_counts(wire0, wire1), device=None)


def _result(target, seconds, code, out, proxy, visitors, wire, device) -> dict:
    return {"target": target, "wire": wire, "seconds": seconds, "client_exit": code, "client_out": out,
            "sent_valid": proxy.valid, "max_gap_ms": round(proxy.max_gap * 1e3, 1),
            "max_gap_dev_ms": round(proxy.max_gap_dev * 1e-3, 1), "longest_bad_run": proxy.longest_bad_run, "left_at": proxy.down.left_at, "client_bad": proxy.client_bad, "injected": dict(proxy.injected),
            "states": proxy.down.states, "state_gaps": proxy.down.gaps, "state_ticks": proxy.down.ticks,
            "states_bad": proxy.down.bad, "forces_states": proxy.down.forces,
            "left_forces": proxy.down.left_forces, "timeout_states": proxy.down.timeout_states,
            "visitor_reads": visitors.reads, "visitor_stalls": visitors.stalls,
            "stalls_dropped": visitors.stalls_dropped, "stalls_stuck": visitors.stalls_stuck,
            "visitor_attempts": visitors.attempts, "visitor_refused_seen": visitors.refused_seen,
            "visitor_silent": visitors.silent_seen,
            "reader_states": visitors.reader.states, "reader_gaps": visitors.reader.gaps,
            "reader_bad": visitors.reader.bad, "device": device}


def problems(r: dict) -> list[str]:
    """What does not add up (empty when the soak passed)."""
    bad, inj = [], sum(r["injected"].values())
    if r["client_exit"] != 0:
        bad.append(f"reference client failed: {r['client_out'][-300:]}")
    if r["client_bad"] or r["states_bad"] or r["reader_bad"]:
        bad.append("invalid packets on a stream that should carry none")
    if r["state_gaps"] or r["reader_gaps"] or r["states"] != r["state_ticks"]:
        bad.append(f"states lost: {r['state_gaps']} + {r['reader_gaps']} gaps, "
                   f"{r['states']} states over {r['state_ticks']} device ticks")
    if r["timeout_states"]:
        bad.append(f"{r['timeout_states']} states show heartbeat_timeout")
    if r["left_forces"] != 1:  # once: the client's own release
        bad.append(f"forces_enabled left {r['left_forces']} times (once expected: the release)")
    if r["device"] is not None and r["visitor_refused_seen"] != r["visitor_attempts"]:
        bad.append(f"{r['visitor_attempts']} second clients, {r['visitor_refused_seen']} refused clearly")
    w, deframer = r["wire"], inj - r["injected"]["unknown_id"]
    if w["serial_rx_frames"] != r["sent_valid"] + r["injected"]["unknown_id"]:
        bad.append(f"device serial_rx_frames {w['serial_rx_frames']} != {r['sent_valid']} valid + "
                   f"{r['injected']['unknown_id']} unknown_id")
    if w["serial_rx_dropped"] != deframer:
        bad.append(f"device serial_rx_dropped {w['serial_rx_dropped']} != {deframer} injected for the deframer")
    if w["rx_bad"] != r["injected"]["unknown_id"]:
        bad.append(f"device rx_bad {w['rx_bad']} != {r['injected']['unknown_id']} unknown_id injected")
    if w["serial_tx_dropped"]:
        bad.append(f"device serial_tx_dropped {w['serial_tx_dropped']}: its output buffer overflowed")
    d = r["device"]
    if d is not None:
        if d["rx_frames"] != r["sent_valid"] + r["injected"]["unknown_id"]:
            bad.append(f"device rx_frames {d['rx_frames']} != {r['sent_valid']} valid + "
                       f"{r['injected']['unknown_id']} unknown_id")
        if d["rx_dropped"] != inj:
            bad.append(f"device rx_dropped {d['rx_dropped']} != {inj} injected")
        if d["refused"] != r["visitor_attempts"]:
            bad.append(f"socket refused {d['refused']} != {r['visitor_attempts']} attempts")
        if d["heartbeat_timeout"]:
            bad.append("heartbeat_timeout latched")
        if d["dropped_full_host"] or d["tx_dropped"]:
            bad.append(f"device buffers overflowed: {d['dropped_full_host']} in, {d['tx_dropped']} out")
        if r["stalls_stuck"] or (r["stalls_dropped"] and not d["dropped_socket"]):
            bad.append(f"{r['stalls_stuck']} clients that never read had no byte dropped in {STALL_MAX_S:g} s")
    return bad


def notes(r: dict) -> list[str]:
    """What the table must say besides pass/fail."""
    out = []
    from cinegen.device.params import ParamTable  # noqa: PLC0415

    gap_dev = r["wire"]["host_gap_max_us"] / 1e3
    if gap_dev >= ParamTable.load()["heartbeat_timeout"].default * 1e3:  # the firmware's default, as both targets run
        out.append(f"the device heard the client fall silent for {gap_dev:.0f} ms of its clock; the proxy replaced "
                   f"at most {r['longest_bad_run']} of its frames in a row (the loss alone: "
                   f"{(r['longest_bad_run'] + 1) * 10} ms at the client's pace); the rest is the client's or "
                   "the link's")
    if r["device"] is None and r["visitor_silent"]:
        out.append(f"{r['visitor_silent']} of {r['visitor_attempts']} second clients connected and got no "
                   "byte, not refused: QEMU's socket chardev leaves them in the listen backlog")
    return out


def table(results: list[dict]) -> str:
    cols = ["", *[f"{r['target']} ({r['seconds']:g} s)" for r in results]]
    rows = []

    def row(name, f):
        rows.append([name, *[f(r) for r in results]])

    row("reference client", lambda r: "held 1 N, released" if r["client_exit"] == 0 else "FAILED")
    row("device time in the run (its states' clock)", lambda r: f"{r['state_ticks'] / 1000:.1f} s")
    row("client frames passed (valid)", lambda r: f"{r['sent_valid']}")
    row("client frames replaced in a row, at most", lambda r: f"{r['longest_bad_run']}")
    row("client's longest silence in forces at the proxy: wall clock / device time of the states passed down",
        lambda r: f"{r['max_gap_ms']} ms / {r['max_gap_dev_ms']} ms")
    for k in KINDS:
        row(f"bad frames injected: {k}", lambda r, k=k: f"{r['injected'][k]}")
    row("bad frames, share of all sent", lambda r: "%.1f %%" % (100 * sum(r["injected"].values()) /
                                                                 max(1, r["sent_valid"] + sum(r["injected"].values()))))
    wire = lambda key: (lambda r: f"{r['wire'][key]}")  # noqa: E731
    row("device counter serial_rx_frames (= valid + unknown_id)", wire("serial_rx_frames"))
    row("device counter serial_rx_dropped (= bad_crc + bad_cobs + wrong_length + garbage)", wire("serial_rx_dropped"))
    row("device counter rx_bad (= unknown_id)", wire("rx_bad"))
    row("device counter serial_tx_dropped", wire("serial_tx_dropped"))
    row("device counter tick_count (ticks in the run)", wire("tick_count"))
    row("device counter host_gap_max_us: the client's longest silence in forces, device clock (timeout 50 ms)",
        lambda r: f"{r['wire']['host_gap_max_us'] / 1e3:.1f} ms")
    row("ground truth rx_frames / rx_dropped (the simulator's own account)",
        lambda r: "n/a (no ground truth)" if r["device"] is None else
        f"{r['device']['rx_frames']} / {r['device']['rx_dropped']}")
    row("heartbeat_timeout: latched / states showing it", lambda r: ("n/a" if r["device"] is None else
        ("YES" if r["device"]["heartbeat_timeout"] else "no")) + f" / {r['timeout_states']}")
    row("forces_enabled left before the release", lambda r: f"{r['left_forces'] - 1}")
    row("client: states / device ticks / seq gaps", lambda r: f"{r['states']} / {r['state_ticks']} / {r['state_gaps']}")
    row("second client: read sessions (states, gaps)", lambda r: f"{r['visitor_reads']} ({r['reader_states']}, "
        f"{r['reader_gaps']})" if r["visitor_reads"] else "none (one serial line)")
    row("client that never reads: sessions / until dropped / bytes dropped",
        lambda r: f"{r['visitor_stalls']} / {r['stalls_dropped']} / {r['device']['dropped_socket']}"
        if r["device"] else "none (one serial line)")
    row("second connections: tried / closed at once / counted refused / no byte in 2 s",
        lambda r: f"{r['visitor_attempts']} / {r['visitor_refused_seen']} / "
        + (f"{r['device']['refused']}" if r["device"] else "n/a") + f" / {r['visitor_silent']}")
    row("device buffer overflows (in / out)", lambda r: "n/a" if r["device"] is None else
        f"{r['device']['dropped_full_host']} / {r['device']['tx_dropped']}")
    row("verdict", lambda r: ("pass" if not problems(r) else "FAIL: " + "; ".join(problems(r)))
        + "".join(f" (note: {n})" for n in notes(r)))
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(x) + " |" for x in rows]
    return "\n".join(lines)


def write_doc(text: str, doc: Path = DOC) -> None:
    write_block(doc, BEGIN, END, f"\n{text}\n", "soak")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="make soak", description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0, help="hold time per target (default 600)")
    ap.add_argument("--target", choices=("sim", "qemu", "both"), default="both")
    ap.add_argument("--doc", default=str(DOC), help="file with the soak markers (default docs/sim.md)")
    ap.add_argument("--no-doc", action="store_true", help="print the table only")
    ap.add_argument("--footer", default="", help="a line under the table")
    ap.add_argument("--save", metavar="FILE.json", help="also write the results there")
    ap.add_argument("--add", metavar="FILE.json", help="put results saved earlier in the table first")
    args = ap.parse_args(argv)
    if args.seconds <= 0:
        print("make soak: SOAK_S must be a positive number of seconds", file=sys.stderr)
        return 2
    results = json.loads(Path(args.add).read_text()) if args.add else []
    if args.target in ("sim", "both"):
        results.append(soak_sim(args.seconds))
    if args.target in ("qemu", "both"):
        try:
            results.append(soak_qemu(args.seconds))
        except RuntimeError as exc:
            print(f"make soak: QEMU skipped: {exc}", file=sys.stderr)
    if args.save:
        Path(args.save).write_text(json.dumps(results))
    text = table(results)
    if args.footer:
        text += "\n\n" + args.footer
    print(text)
    if not args.no_doc:
        write_doc(text, Path(args.doc))
    return 1 if any(problems(r) for r in results) else 0


if __name__ == "__main__":
    raise SystemExit(main())
