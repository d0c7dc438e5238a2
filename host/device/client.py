"""The device client: open a device by URL, handshake, stream its state, command wrenches.

    dev = Device.open("sim:")            # or socket://127.0.0.1:PORT, a pty, can:...
    dev.enable_forces()
    dev.set_force([0, 0, 1.0])           # N, held until the next command
    p = dev.get_position()               # m
    dev.close()                          # forces off, link closed

One reader thread per device receives every frame (the device streams at 1 kHz),
assembles state samples, answers nothing by itself except the host heartbeat it sends
every 50 ms, and calls the listeners with each new state *in that thread*, so a haptic
loop run as a listener has the lowest latency (sample decoded -> command sent without a
thread hand-off). Commands may be sent from any thread (one send lock).

Handshake: the client first listens for the device heartbeat and compares protocol
versions; on a mismatch it closes the link and raises, having sent nothing (docs/protocol.md
versioning rule). On a link error or when the device goes silent the reader reopens the
link (back-off 0.2 s -> 2 s) and handshakes again; forces are not re-enabled
automatically (that is the caller's decision after a loss of contact).
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Callable, Sequence

import numpy as np

from cinegen.errors import CinegenError
from cinegen.device.sdk import SdkApi
from cinegen.device.state import DEVICE_CLOCK_WRAP_S, DEVICE_STATES, FAULT_NAMES, DeviceState, Faults, LinkStatistics

log = logging.getLogger(__name__)

MODE = {"idle": 0, "enable_forces": 1, "calibrate": 2, "enter_bootloader": 3, "reset": 4, "calibration_drive": 5}
MODE_FUNC = 2  # function code of host_mode_cmd (dev_cmd_status.request_func)
CONFIRM_KEY = 0x5AFE
PARAM_TYPES = {"u32": 0, "i32": 1, "f32": 2}
PARAM_OPS = {"read": 0, "write": 1, "persist": 2, "load_defaults": 3, "reload": 4}
PARAM_STATUS = ("ok", "unknown_id", "bad_type", "out_of_range", "read_only", "locked", "store_failed", "busy")
CMD_RESULT = ("ok", "rejected_state", "bad_value", "bad_key", "busy", "version_mismatch", "not_calibrated", "unknown_command",
              "not_owner", "not_docked")
PID_MOVING_MASS = 400  # firmware parameter: calibrated mass for gravity compensation (kg)
HEARTBEAT_PERIOD = 0.1  # s, the DBC's 10 Hz
HEARTBEAT_TICKS = 100  # the same in device ticks (1 kHz state seq)
REQUEST_WALL_FACTOR = 20  # a request whose device clock stands still (silent link) fails after this x its timeout
HOLD_TICKS = 10  # device ticks: re-send the held wrench when the caller sent none for this long
# listeners that take longer than this (s) leave the core LISTENER_YIELD s before the next state
LISTENER_BUDGET = 1e-3
LISTENER_YIELD = 1e-4
# The firmware drops forces after 50 ms without commands (its heartbeat timeout). A
# caller of set_force() expects the force held (SDK semantics), so the reader thread
# repeats the last command every 10 device ticks while forces are enabled: a live host
# keeps its force, a killed or hung one (reader included) loses it within 50 ms + ramp.
# Counting device ticks rather than host seconds keeps this right when the device runs
# at another pace than the host's clock (a simulator in virtual time, a loaded machine).


class DeviceError(CinegenError):
    """The device refused, answered badly, or could not be reached."""


class ProtocolMismatch(DeviceError):
    """The device speaks another protocol version; nothing was sent to it."""


class NoStateStream(DeviceError):
    """The device sends heartbeats but no state: no host drives it (it streams to an
    active host only), or it is in its bootloader."""


def _num(v):
    """cantools returns NamedSignalValue for enum signals: its number."""
    return v.value if hasattr(v, "value") else v


class Device(SdkApi):
    """A haptic device behind a link (see module docstring)."""

    def __init__(self, url: str, *, node_id: int = 1, handshake_timeout: float = 1.0, stale_timeout: float = 0.25,
                 listen_only: bool = False):
        from cinegen import protocol
        from cinegen.protocol import codec

        self.url = url
        self.node_id = int(node_id)
        # listen-only (a monitor beside another host): never a frame out, not even the
        # heartbeat or the forces-off on close; every command raises DeviceError
        self.listen_only = bool(listen_only)
        self._codec = codec
        self.protocol_version = int(protocol.PROTOCOL_VERSION)
        self.handshake_timeout = handshake_timeout
        self.stale_timeout = stale_timeout
        self.stats = LinkStatistics()
        self.faults = Faults()
        self.device_state = "boot"
        self.device_protocol: int | None = None
        self._state: DeviceState | None = None
        self._cond = threading.Condition()
        self._send_lock = threading.Lock()
        # one wrench at a time: the held-command repeat (reader thread) and a caller's
        # set_force must not interleave, or the old command is re-sent and kept as held
        self._wrench_lock = threading.RLock()
        self._listeners: list[Callable[[DeviceState], None]] = []
        self._responses: dict[tuple, dict] = {}
        # one request in flight per answer key: two threads asking the same thing (a
        # keepalive's forces-off, the caller's enable) would take each other's answer
        self._request_locks: dict[tuple, threading.Lock] = {}
        self._seq = 0  # host command sequence
        self._sent: dict[int, float] = {}  # command seq -> send time, for the echo
        self._commands: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # seq -> (force, torque)
        self._last_wrench_seq: int | None = None
        self._fd: bool | None = None  # None until the first state tells which bus kind
        self._force = np.zeros(3)
        self._torque = np.zeros(3)
        self._t0 = time.perf_counter()
        self._last_heartbeat = 0.0
        self._last_rx = time.perf_counter()
        self._running = False
        self._link = None
        self._thread: threading.Thread | None = None
        self._saved_mass: float | None = None
        self._last_command = 0.0
        self._cmd_tick: int | None = None  # device seq when the last command was sent
        self._hb_tick: int | None = None
        self._rx_time = 0.0
        self._pending_state: DeviceState | None = None
        self._last_state_t = 0.0
        self.repeat_held = True  # repeat the held wrench (see HOLD_TICKS)
        self.raw_listeners: list[Callable[[int, bytes, float, bool], None]] = []  # (id, data, t, sent)

    # --- opening and closing ----------------------------------------------------------
    @classmethod
    def open(cls, url: str | None = None, **kwargs) -> "Device":
        """Open `url`; without one, the first device found (cinegen.device.discovery:
        running simulators, then USB serial ports, then CAN channels)."""
        if url is None:
            from cinegen.device.open import open_first  # noqa: PLC0415

            return open_first(cls, **kwargs)
        dev = cls(url, **kwargs)
        dev.connect()
        return dev

    def connect(self) -> None:
        self._link = self._open_and_handshake()
        self._running = True
        self._thread = threading.Thread(target=self._reader, name=f"cinegen-device {self.url}", daemon=True)
        self._thread.start()
        if not self.wait_state(timeout=self.handshake_timeout):
            self.close()
            if self.device_state == "bootloader":
                raise NoStateStream(f"{self.url}: the device is in its bootloader (a flash was cut "
                                    f"short?): rerun `cinegen flash IMAGE --device {self.url}`")
            why = ("no other host drives it (it streams its state to an active host only); "
                   "open it actively" if self.listen_only else "check the node id and the link")
            raise NoStateStream(f"{self.url}: device answered the handshake but streams no state: {why}")

    def _open_and_handshake(self):
        from cinegen.protocol import links

        link = links.open_link(self.url)
        try:
            deadline = time.perf_counter() + self.handshake_timeout
            while time.perf_counter() < deadline:
                got = link.recv(timeout=max(0.0, deadline - time.perf_counter()))
                if got is None:
                    continue
                frame_id, data, _t = got
                msg = self._decode(frame_id, data)
                if msg is None or msg.name != "dev_heartbeat" or msg.node_id != self.node_id:
                    continue
                version = int(_num(msg.signals["protocol_version"]))
                self.device_protocol = version
                self.device_state = DEVICE_STATES[int(_num(msg.signals["state"]))]
                if version != self.protocol_version:
                    raise ProtocolMismatch(
                        f"{self.url}: device speaks protocol version {version}, this host speaks "
                        f"{self.protocol_version}; update the firmware or the host (nothing was sent)"
                    )
                return link
            raise DeviceError(f"{self.url}: no device heartbeat from node {self.node_id} within {self.handshake_timeout:.2f} s")
        except BaseException:
            link.close()
            raise

    def close(self) -> None:
        """Forces off (best effort), stop the reader, close the link. Idempotent."""
        if self._link is not None and self._running and not self.listen_only:
            try:
                self.set_force_and_torque(np.zeros(3), np.zeros(3))
                self._send("host_mode_cmd", {"mode": MODE["idle"], "confirm_key": 0})
            except Exception as exc:  # the link may be gone already
                log.debug("close: could not send forces off: %s", exc)
        self._running = False
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        if self._link is not None:
            try:
                self._link.close()
            finally:
                self._link = None

    def __enter__(self) -> "Device":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- the reader thread -------------------------------------------------------------
    def _decode(self, frame_id: int, data: bytes):
        try:
            return self._codec.decode(frame_id, data)
        except self._codec.DecodeError as exc:
            self.stats.decode_errors += 1
            log.debug("dropped frame 0x%x: %s", frame_id, exc)
            return None

    def _reader(self) -> None:
        backoff = 0.2
        while self._running:
            try:
                now = time.perf_counter()
                # heartbeats follow the device's ticks (see _publish); the wall clock
                # takes over only while no state arrives (device silent or booting)
                if not self.listen_only and now - self._last_heartbeat >= HEARTBEAT_PERIOD and now - self._last_state_t > 0.05:
                    self._send_heartbeat(now)
                    if self._state is not None:
                        self._hb_tick = self._state.seq
                got = self._link.recv(timeout=0.005)
                if got is None:
                    if time.perf_counter() - self._last_rx > self.stale_timeout * 8:
                        raise DeviceError(f"{self.url}: device silent for {time.perf_counter() - self._last_rx:.2f} s")
                    continue
                # take everything already waiting, then hand only the newest state to
                # the listeners: a late loop catches up instead of working on a backlog
                n = 0
                while got is not None:
                    self._handle_frame(got)
                    n += 1
                    got = self._link.recv(timeout=0.0) if n < 64 else None
                state, self._pending_state = self._pending_state, None
                if state is not None:
                    t_notify = time.perf_counter()
                    self._notify(state)
                    if time.perf_counter() - t_notify > LISTENER_BUDGET:
                        # the listeners took longer than a state period: this thread would
                        # never sleep. Leave the core for a moment, so that a real-time
                        # reader never holds it for good (the kernel would throttle every
                        # real-time task on that core for ~50 ms of each second).
                        time.sleep(LISTENER_YIELD)
                backoff = 0.2
            except Exception as exc:
                if not self._running:
                    break
                log.warning("%s: link lost (%s); reconnecting", self.url, exc)
                self._reconnect(backoff)
                backoff = min(2.0, backoff * 2)

    def _handle_frame(self, got) -> None:
        frame_id, data, _t = got
        t_rx = time.perf_counter()
        self._last_rx = t_rx
        for cb in self.raw_listeners:
            cb(frame_id, data, t_rx, False)
        msg = self._decode(frame_id, data)
        if msg is not None and msg.node_id == self.node_id:
            self._rx_time = t_rx
            self._dispatch(msg, time.perf_counter())

    def _notify(self, state: DeviceState) -> None:
        for cb in list(self._listeners):
            try:
                cb(state)
            except Exception:
                log.exception("device listener failed; removed")
                self._listeners.remove(cb)

    def _reconnect(self, backoff: float) -> None:
        try:
            if self._link is not None:
                self._link.close()
        except Exception:
            pass
        while self._running:
            time.sleep(backoff)
            try:
                self._link = self._open_and_handshake()
                self.stats.reconnects += 1
                self.stats.reset_sequence()
                self._last_rx = time.perf_counter()
                self._fd = None
                log.warning("%s: reconnected", self.url)
                return
            except ProtocolMismatch:
                self._running = False
                raise
            except Exception as exc:
                log.debug("reconnect failed: %s", exc)
                backoff = min(2.0, backoff * 2)

    def _dispatch(self, msg, t: float) -> None:
        s = msg.signals
        name = msg.name
        if name == "dev_state_fd":
            self._fd = True
            state = DeviceState(
                seq=int(s["seq"]),
                device_time=float(s["timestamp"]),
                host_time=t,
                position=np.array([s["pos_x"], s["pos_y"], s["pos_z"]], dtype=float),
                joystick=np.array([s["joy_roll"], s["joy_pitch"], s["joy_yaw"]], dtype=float),
                velocity=np.array([s["vel_x"], s["vel_y"], s["vel_z"]], dtype=float),
                angular_velocity=np.array([s["joy_roll_rate"], s["joy_pitch_rate"], s["joy_yaw_rate"]], dtype=float),
                buttons=int(s["buttons"]),
                state=DEVICE_STATES[int(_num(s["state"]))],
                active_faults=int(s["active_faults"]),
                wrench_seq=int(s["wrench_seq"]),
                applied_force=np.array([s["applied_force_x"], s["applied_force_y"], s["applied_force_z"]], dtype=float),
                applied_torque=np.array([s["applied_torque_x"], s["applied_torque_y"], s["applied_torque_z"]], dtype=float),
                rx_time=self._rx_time,
            )
            self._publish(state, t)
        elif name in ("dev_position", "dev_joystick", "dev_velocity", "dev_ang_velocity", "dev_timing"):
            # a link that carries both sets (a CAN bus with a classic and an FD
            # device view): the one-frame FD state wins once seen on this link
            if self._fd:
                return
            self._fd = False
            self._classic(name, s, t)
        elif name == "dev_heartbeat":
            self.device_state = DEVICE_STATES[int(_num(s["state"]))]
            self.device_protocol = int(_num(s["protocol_version"]))
        elif name == "dev_fault_report":
            self.faults = Faults(
                active=int(s["active_faults"]),
                latched=int(s["latched_faults"]),
                first=FAULT_NAMES[int(_num(s["first_fault"]))] if int(_num(s["first_fault"])) < len(FAULT_NAMES) else "none",
                motor=int(_num(s["fault_motor"])),
                count=int(s["fault_count"]),
            )
        elif name in ("dev_cmd_status", "dev_param_resp", "dev_time_sync_resp"):
            key = (name, int(_num(s.get("request_func", s.get("param_id", 0)))))
            with self._cond:
                self._responses[key] = dict(s)
                self._cond.notify_all()

    # classic CAN: position + joystick (1 kHz) make a sample; velocity 50 Hz, timing 100 Hz
    def _classic(self, name: str, s: dict, t: float) -> None:
        p = self.__dict__.setdefault("_classic_parts", {"vel": np.zeros(3), "ang": np.zeros(3), "time": 0.0, "wseq": 0})
        if name == "dev_position":
            p["pos"] = (int(s["seq"]), np.array([s["pos_x"], s["pos_y"], s["pos_z"]], dtype=float))
        elif name == "dev_velocity":
            p["vel"] = np.array([s["vel_x"], s["vel_y"], s["vel_z"]], dtype=float)
        elif name == "dev_ang_velocity":
            p["ang"] = np.array([s["joy_roll_rate"], s["joy_pitch_rate"], s["joy_yaw_rate"]], dtype=float)
        elif name == "dev_timing":
            p["time"] = float(s["timestamp"])
            p["wseq"] = int(s["wrench_seq"])
        elif name == "dev_joystick" and "pos" in p:
            seq, pos = p["pos"]
            if (seq & 0xFF) != int(s["seq"]):
                return  # joystick of another tick: wait for a matching pair
            wseq8 = p["wseq"]
            # widen the 8-bit echo to the 16-bit command seq space
            wseq = (self._seq & ~0xFF) | wseq8
            if wseq > self._seq:
                wseq -= 256
            state = DeviceState(
                seq=seq, device_time=p["time"], host_time=t, position=pos,
                joystick=np.array([s["joy_roll"], s["joy_pitch"], s["joy_yaw"]], dtype=float),
                velocity=p["vel"], angular_velocity=p["ang"], buttons=int(s["buttons"]),
                state=DEVICE_STATES[int(_num(s["state"]))], active_faults=self.faults.active,
                wrench_seq=wseq % 65536, rx_time=self._rx_time,
            )
            self._publish(state, t)

    def _publish(self, state: DeviceState, t: float) -> None:
        self._last_state_t = t
        self.stats.on_state(state.seq, t, state.device_time if state.device_time else None)
        w = state.wrench_seq
        if w != self._last_wrench_seq:
            sent = self._sent.get(w)
            if sent is not None:
                self.stats.on_round_trip(t - sent)
            self._last_wrench_seq = w
        self.device_state = state.state
        with self._cond:
            self._state = state
            self._cond.notify_all()
        if self.listen_only:
            pass
        elif self._hb_tick is None:
            self._hb_tick = state.seq  # the reader's first heartbeat went out before any state
        elif (state.seq - self._hb_tick) % 65536 >= HEARTBEAT_TICKS:
            self._hb_tick = state.seq
            self._send_heartbeat(time.perf_counter())
        if self.repeat_held and not self.listen_only and state.state == "forces_enabled" and (self._cmd_tick is None or (state.seq - self._cmd_tick) % 65536 >= HOLD_TICKS):
            with self._wrench_lock:
                self.send_wrench(self._force, self._torque)
        if self._contact and not self.listen_only:
            self._refresh_contact(state)
        if self._pending_state is not None:
            self.stats.coalesced += 1  # a newer state replaces one no listener saw
        self._pending_state = state

    # --- sending --------------------------------------------------------------------------
    def _send(self, name: str, signals: dict) -> None:
        self._check_can_send(name)
        frame_id, data = self._codec.encode(name, signals, node_id=self.node_id)
        self._send_frame(frame_id, data)

    def _check_can_send(self, name: str) -> None:
        if self._link is None:
            raise DeviceError(f"{self.url}: not connected")
        if self.listen_only:
            raise DeviceError(f"{self.url}: opened listen-only: {name} not sent")

    def _send_frame(self, frame_id: int, data: bytes) -> None:
        with self._send_lock:
            self._link.send(frame_id, data)
        t = time.perf_counter()
        self.stats.on_send(t)
        for cb in self.raw_listeners:
            cb(frame_id, data, t, True)

    def _send_heartbeat(self, now: float) -> None:
        self._last_heartbeat = now
        self._send("host_heartbeat", {"protocol_version": self.protocol_version, "host_state": 1, "uptime": round(now - self._t0, 3)})

    def send_wrench(self, force: Sequence[float], torque: Sequence[float] = (0.0, 0.0, 0.0)) -> int:
        """Send one wrench command now; returns its sequence number."""
        with self._wrench_lock:
            return self._send_wrench_locked(force, torque)

    def _send_wrench_locked(self, force, torque) -> int:
        # (np.minimum/np.maximum: np.clip's values, at a fraction of its per-call cost)
        f = np.minimum(np.maximum(np.asarray(force, dtype=float), -32.0), 32.0)
        tq = np.minimum(np.maximum(np.asarray(torque, dtype=float), -3.2), 3.2)
        with self._send_lock:
            self._seq = (self._seq + 1) % 65536
            seq = self._seq
        st = self._state
        echo = st.seq if st is not None else 0
        if self._fd is False:
            self._send("host_wrench_force", {"force_x": f[0], "force_y": f[1], "force_z": f[2], "seq": seq & 0xFF, "echo_seq": echo & 0xFF})
            self._send("host_wrench_torque", {"torque_x": tq[0], "torque_y": tq[1], "torque_z": tq[2], "seq": seq & 0xFF})
        else:
            layout = self._wrench_layout()
            if layout is None:
                self._send(
                    "host_wrench_fd",
                    {"force_x": f[0], "force_y": f[1], "force_z": f[2], "torque_x": tq[0], "torque_y": tq[1], "torque_z": tq[2], "seq": seq, "echo_seq": echo},
                )
            else:  # the 1 kHz path: the DBC's layout as one struct (codec.fixed_layout, same bytes)
                self._check_can_send("host_wrench_fd")
                self._send_frame(layout.frame_id(self.node_id), layout.pack((f[0], f[1], f[2], tq[0], tq[1], tq[2], seq, echo)))
        now = time.perf_counter()
        self._last_command = now
        self._cmd_tick = st.seq if st is not None else None
        self._sent[seq] = now
        self._commands[seq] = (f, tq)
        self._sent.pop((seq - 512) % 65536, None)
        self._commands.pop((seq - 512) % 65536, None)
        self._force, self._torque = f, tq
        return seq

    _WRENCH_FD_SIGNALS = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z", "seq", "echo_seq")

    def _wrench_layout(self):
        """codec.fixed_layout("host_wrench_fd") when the DBC's layout allows it, else None."""
        layout = getattr(self, "_wrench_fd_layout", False)
        if layout is False:
            try:
                layout = self._codec.fixed_layout("host_wrench_fd")
                if layout.signal_names != self._WRENCH_FD_SIGNALS:
                    layout = None
            except (AttributeError, ValueError):
                layout = None
            self._wrench_fd_layout = layout
        return layout

    def applied_seq(self, state: DeviceState) -> int:
        """Seq of the host command the device applied at `state`'s tick.

        The one-frame FD state echoes it every tick. On classic CAN the echo
        (dev_timing) comes at 100 Hz, so between echoes the client takes the command
        sent one measured round trip before the state arrived."""
        if state.applied_force is not None:
            return state.wrench_seq
        rtt = self.stats.round_trip()
        lag = 2 if not np.isfinite(rtt) else max(0, int(round(rtt / 1e-3)))
        return (self._seq - lag) % 65536

    def command(self, seq: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The (force, torque) sent with command `seq`, if still remembered (512 back)."""
        return self._commands.get(seq)

    @property
    def last_command_seq(self) -> int:
        return self._seq

    def _request(self, name: str, signals: dict, key: tuple, timeout: float) -> dict:
        """Send a request, wait for its answer: `timeout` s of the device's own clock.

        The device's states and its answer arrive in the order it sent them, so once the
        states read show `timeout` s of device time past the one seen at sending, with
        no answer among them, and `timeout` s of wall time have passed too (states read
        from a backlog the host was late on predate the request), the device did not
        answer. A wall-clock deadline alone measured the host: a loaded machine (or QEMU
        at 0.24 x real time) missed answers that were on their way. Without states (none
        yet, or the link silent) the wall clock decides, after REQUEST_WALL_FACTOR x
        timeout."""
        with self._cond:
            lock = self._request_locks.setdefault(key, threading.Lock())
        with lock:
            return self._request_alone(name, signals, key, timeout)

    def _request_alone(self, name: str, signals: dict, key: tuple, timeout: float) -> dict:
        with self._cond:
            self._responses.pop(key, None)
            st = self._state
        t_dev0 = st.device_time if st is not None else None
        self._send(name, signals)
        t0 = time.perf_counter()
        deadline = t0 + (REQUEST_WALL_FACTOR * timeout if t_dev0 is not None else timeout)
        with self._cond:
            while key not in self._responses:
                st = self._state
                if (t_dev0 is not None and st is not None and st.device_time - t_dev0 >= timeout
                        and time.perf_counter() - t0 >= timeout):
                    raise DeviceError(f"{self.url}: no answer to {name} {signals} within {timeout:.2f} s "
                                      f"of the device's time")
                left = deadline - time.perf_counter()
                if left <= 0:
                    raise DeviceError(f"{self.url}: no answer to {name} {signals} within {time.perf_counter() - t0:.2f} s "
                                      f"(device time advanced {0.0 if st is None or t_dev0 is None else st.device_time - t_dev0:.3f} s)")
                self._cond.wait(min(left, timeout))
            return self._responses.pop(key)

    # --- modes, faults, parameters ------------------------------------------------------------
    def set_mode(self, mode: str, timeout: float = 0.5) -> None:
        if mode not in MODE:
            raise DeviceError(f"unknown mode {mode!r}; known: {sorted(MODE)}")
        key = CONFIRM_KEY if mode in ("enter_bootloader", "reset") else 0
        resp = self._request("host_mode_cmd", {"mode": MODE[mode], "confirm_key": key}, ("dev_cmd_status", MODE_FUNC), timeout)
        result = int(_num(resp["result"]))
        if result != 0:
            why = CMD_RESULT[result] if result < len(CMD_RESULT) else str(result)
            hint = ""
            if mode == "enable_forces" and why == "rejected_state" and self.device_state == "fault":
                hint = (f"; a latched fault keeps forces off until it is acknowledged: `cinegen device clear "
                        f"--device {self.url}` once its cause is gone")
            elif mode == "enable_forces" and why == "rejected_state":
                hint = "; forces need a calibrated device, a live host and the handle inside the workspace"
            if why == "not_docked":
                raise DeviceError(f"{self.url}: homing refused: the handle is not in its calibration dock; "
                                  f"put it in the dock (the home pose), let go of it and calibrate again")
            raise DeviceError(f"{self.url}: mode {mode} refused: {why} (device state {self.device_state}, faults {self.faults.names}){hint}")

    def wait_device_state(self, name: str, timeout: float = 3.0) -> None:
        """Wait until the device is in state `name`: `timeout` s of the device's own clock
        (its homing takes device time; a loaded host reads it late but it is not slower),
        or REQUEST_WALL_FACTOR x `timeout` of wall time while no state arrives."""
        st = self._state
        t_dev0 = st.device_time if st is not None else None
        t0 = time.perf_counter()
        while self.device_state != name:
            st = self._state
            # (the device's 32-bit microsecond clock wraps)
            waited_dev = None if t_dev0 is None or st is None else (st.device_time - t_dev0) % DEVICE_CLOCK_WRAP_S
            waited = time.perf_counter() - t0
            if (waited_dev is not None and waited_dev > timeout and waited > timeout) \
                    or waited > REQUEST_WALL_FACTOR * timeout:
                raise DeviceError(f"{self.url}: device did not reach {name!r} within {timeout:.1f} s of its own clock "
                                  f"(it is {self.device_state}, faults {self.faults.names})")
            time.sleep(0.005)

    def calibrate(self, timeout: float = 5.0) -> None:
        """Run the device's calibration (homing) and wait until it is ready."""
        self.set_mode("calibrate")
        self.wait_device_state("ready", timeout)

    def enable_forces(self, timeout: float = 0.0) -> None:
        """Enable forces. With `timeout` > 0 a refusal because the device is not there yet
        (state: e.g. the handle still being lifted into the workspace) is retried."""
        deadline = time.perf_counter() + timeout
        while True:
            try:
                self.set_mode("enable_forces")
                return
            except DeviceError as exc:
                if "rejected_state" not in str(exc) or time.perf_counter() >= deadline:
                    raise
                time.sleep(0.05)

    def disable_forces(self) -> None:
        self.send_wrench(np.zeros(3), np.zeros(3))
        self.set_mode("idle")

    def clear_faults(self, mask: int = 0xFFFF) -> None:
        self._send("host_fault_clear", {"clear_mask": mask})

    def _param(self, op: str, pid: int, value=0, vtype: str = "f32", timeout: float = 0.5):
        if vtype not in PARAM_TYPES:
            raise DeviceError(f"parameter type must be one of {sorted(PARAM_TYPES)}, got {vtype!r}")
        sig = {"op": PARAM_OPS[op], "value_type": PARAM_TYPES[vtype], "param_id": int(pid), f"value_{vtype}": value}
        resp = self._request("host_param_req", sig, ("dev_param_resp", int(pid)), timeout)
        status = int(_num(resp["status"]))
        if status != 0:
            raise DeviceError(f"{self.url}: parameter {pid} {op}: {PARAM_STATUS[status] if status < len(PARAM_STATUS) else status}")
        rtype = {v: k for k, v in PARAM_TYPES.items()}[int(_num(resp["value_type"]))]
        return resp.get(f"value_{rtype}")

    def read_param(self, pid: int, vtype: str = "f32"):
        return self._param("read", pid, 0, vtype)

    def write_param(self, pid: int, value, vtype: str = "f32"):
        return self._param("write", pid, value, vtype)

    def persist_params(self) -> None:
        self._param("persist", 0, 0, "u32", timeout=2.0)

    # --- state ----------------------------------------------------------------------------------
    def wait_state(self, timeout: float = 0.1, after: DeviceState | None = None) -> DeviceState | None:
        """The latest state, waiting for one newer than `after` (default: any)."""
        deadline = time.perf_counter() + timeout
        with self._cond:
            while self._state is None or (after is not None and self._state is after):
                left = deadline - time.perf_counter()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._state

    def next_state(self, timeout: float = 1.0) -> DeviceState:
        """Block until a state newer than the current one arrives (DeviceError after
        `timeout` s): the pace of a user's haptic loop, one call per device tick."""
        cur = self._state
        st = self.wait_state(timeout, after=cur) if cur is not None else self.wait_state(timeout)
        if st is None:
            raise DeviceError(f"{self.url}: no new state within {timeout:.2f} s (link {'up' if self.connected else 'silent'})")
        return st

    @property
    def state(self) -> DeviceState:
        st = self._state
        if st is None:
            raise DeviceError(f"{self.url}: no state received yet")
        return st

    @property
    def connected(self) -> bool:
        return self._running and time.perf_counter() - self._last_rx < self.stale_timeout

    def add_listener(self, callback: Callable[[DeviceState], None]) -> None:
        """Call `callback(state)` in the reader thread for every new state sample."""
        self._listeners.append(callback)

    def remove_listener(self, callback) -> None:
        if callback in self._listeners:
            self._listeners.remove(callback)

