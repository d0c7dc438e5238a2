"""What the device client knows: one state sample, faults, link statistics."""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from cinegen.protocol import value_names

DEVICE_STATES = value_names("DeviceState")
DEVICE_CLOCK_WRAP_S = 4294.967296  # the device timestamp: 32-bit microseconds, wraps
FAULT_NAMES = tuple(n for n in value_names("FaultIndex") if n != "none")  # bit i = FaultIndex i


def fault_names(mask: int) -> list[str]:
    return [name for i, name in enumerate(FAULT_NAMES) if mask >> i & 1]


def joystick_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the DBC's convention for the joystick angles."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class DeviceState:
    """One 1 kHz sample (SI, device base frame: z up, platform below the base)."""

    seq: int  # device tick sequence (mod 65536)
    device_time: float  # s, device clock at the tick
    host_time: float  # s, time.perf_counter() when the host decoded it
    position: np.ndarray  # m
    joystick: np.ndarray  # rad (roll, pitch, yaw)
    velocity: np.ndarray  # m/s
    angular_velocity: np.ndarray  # rad/s (joystick rates)
    buttons: int
    state: str
    active_faults: int
    wrench_seq: int  # last host command seq the device applied
    applied_force: np.ndarray | None = None  # N, after the device's limiting (FD/serial only)
    applied_torque: np.ndarray | None = None
    rx_time: float = 0.0  # s, time.perf_counter() when the link handed over the frame

    @property
    def orientation(self) -> np.ndarray:
        return joystick_rotation(*self.joystick)


@dataclass(frozen=True)
class Faults:
    active: int = 0
    latched: int = 0
    first: str = "none"
    motor: int = 255
    count: int = 0

    @property
    def names(self) -> list[str]:
        return fault_names(self.active | self.latched)


@dataclass
class LinkStatistics:
    """Rate, jitter, loss of the state stream; round trip from the command-seq echo."""

    window: int = 2000
    states: int = 0
    lost: int = 0  # device seq gaps
    reconnects: int = 0
    decode_errors: int = 0
    coalesced: int = 0  # states replaced by a newer one before the listeners ran (late host)
    refresh_deferred: int = 0  # contact-model refreshes held back while the link was behind
    # the longest this host went without sending a frame (s) since `clear_send_gap()`: the
    # firmware drops forces after its heartbeat timeout (50 ms) of silence
    send_gap_max: float = 0.0
    _last_send: float | None = field(default=None, repr=False)
    _arrivals: deque = field(default_factory=lambda: deque(maxlen=2000), repr=False)
    _rtts: deque = field(default_factory=lambda: deque(maxlen=2000), repr=False)
    _device_times: deque = field(default_factory=lambda: deque(maxlen=2000), repr=False)
    _last_seq: int | None = field(default=None, repr=False)

    def on_state(self, seq: int, t: float, device_time: float | None = None) -> None:
        if self._last_seq is not None:
            gap = (seq - self._last_seq) % 65536
            if 1 < gap < 32768:
                self.lost += gap - 1
        self._last_seq = seq
        self.states += 1
        self._arrivals.append(t)
        if device_time is not None:
            self._device_times.append(device_time)

    def on_send(self, t: float) -> None:
        if self._last_send is not None and t - self._last_send > self.send_gap_max:
            self.send_gap_max = t - self._last_send
        self._last_send = t

    def clear_send_gap(self) -> None:
        """Start measuring the largest send gap afresh (e.g. when a session starts)."""
        self.send_gap_max, self._last_send = 0.0, None

    def on_round_trip(self, seconds: float) -> None:
        self._rtts.append(seconds)

    def reset_sequence(self) -> None:
        self._last_seq = None
        self._device_times.clear()

    @property
    def rate(self) -> float:
        """States per second over the window (Hz)."""
        a = self._arrivals
        return (len(a) - 1) / (a[-1] - a[0]) if len(a) > 1 and a[-1] > a[0] else 0.0

    @property
    def device_rate(self) -> float:
        """States per second of *device* time (Hz): the device's own stream rate, which a
        slow host or link does not change (compare with `rate`)."""
        d = self._device_times
        if len(d) < 2:
            return 0.0
        span = (d[-1] - d[0]) % DEVICE_CLOCK_WRAP_S
        return (len(d) - 1) / span if span > 0 else 0.0

    @property
    def jitter(self) -> float:
        """Standard deviation of the state inter-arrival time (s)."""
        a = list(self._arrivals)
        if len(a) < 3:
            return 0.0
        return statistics.pstdev(np.diff(a))

    @property
    def loss(self) -> float:
        """Fraction of device states lost."""
        total = self.states + self.lost
        return self.lost / total if total else 0.0

    def round_trip(self, quantile: float = 0.5) -> float:
        """Round trip (s) from sending command seq s to a state echoing wrench_seq s."""
        if not self._rtts:
            return math.nan
        return float(np.quantile(np.array(self._rtts), quantile))

    def summary(self) -> dict:
        return {
            "rate_hz": self.rate,
            "device_rate_hz": self.device_rate,
            "jitter_s": self.jitter,
            "lost": self.lost,
            "loss": self.loss,
            "rtt_median_s": self.round_trip(0.5),
            "rtt_p99_s": self.round_trip(0.99),
            "reconnects": self.reconnects,
            "decode_errors": self.decode_errors,
            "coalesced": self.coalesced,
            "refresh_deferred": self.refresh_deferred,
            "send_gap_max_s": self.send_gap_max,
            "arrival_gap_max_s": self.arrival_gap_max,
        }

    @property
    def arrival_gap_max(self) -> float:
        """The longest wait between two states over the window (s): a stalled stream shows here."""
        a = np.array(self._arrivals)
        return float(np.max(np.diff(a))) if len(a) > 1 else 0.0
