"""Diagnostics for heartbeat losses: where every thread was when this process stopped
running Python (`StallTrace`, `CINEGEN_STALL_TRACE=FILE`), and when the machine itself
stopped running threads (`MachinePauses`).

A host that falls silent for 50 ms loses the device's forces (heartbeat_timeout), and
the device can only say *that* the host was silent. What held it is in the host: a
thread that kept the interpreter lock in a C call, or waited for a lock of a thread the
machine did not run. Python cannot look from inside (its own threads stall with the
rest), but faulthandler's watchdog is a C thread that needs no interpreter lock:

    trace = StallTrace.from_env()          # None unless CINEGEN_STALL_TRACE is set
    while running:                         # a thread that wakes every few ms
        trace and trace.arm()              # "if I do not come back within `after` s ..."
    trace and trace.close()

If the arming thread does not come back within `after` seconds, the watchdog appends
every thread's Python stack to FILE (faulthandler's format, after a line "Timeout
(0:00:00.040000)!"). The thread that holds the lock is the one not waiting for it.
Each arm starts a new watchdog thread (faulthandler's design), so arm at most every few
milliseconds, and only when asked for: this is a diagnostic, not a production path.
"""

from __future__ import annotations

import faulthandler
import logging
import os
import time

log = logging.getLogger(__name__)

ENV = "CINEGEN_STALL_TRACE"
DEFAULT_AFTER_S = 0.04  # below the firmware's 50 ms heartbeat timeout: the trace is taken while it is still avoidable


class StallTrace:
    """faulthandler's watchdog, re-armed by a periodic thread; one per process (the
    watchdog is process-wide)."""

    def __init__(self, path: str | os.PathLike, after: float = DEFAULT_AFTER_S, what: str = "this process"):
        if not after > 0:
            raise ValueError(f"after must be > 0 s, not {after!r}")
        self.after = float(after)
        self.path = os.fspath(path)
        self._file = open(self.path, "a", buffering=1)  # noqa: SIM115  (held until close)
        # who and when, so a file shared by several processes says which trace is whose
        self._file.write(f"--- {what}: pid {os.getpid()}, stall trace after {self.after * 1e3:.0f} ms, "
                         f"monotonic {time.monotonic():.3f} s ---\n")
        self.arms = 0

    @classmethod
    def from_env(cls, after: float = DEFAULT_AFTER_S, what: str = "this process") -> "StallTrace | None":
        """The trace CINEGEN_STALL_TRACE asks for, or None; a file that cannot be opened is
        logged and tracing stays off (a diagnostic never stops a session)."""
        path = os.environ.get(ENV)
        if not path:
            return None
        try:
            return cls(path, after, what)
        except OSError as exc:
            log.warning("%s=%s: cannot write the stall trace there (%s); tracing is off", ENV, path, exc)
            return None

    def arm(self) -> None:
        """Dump every thread's stack unless arm() (or close()) is called again within `after` s."""
        faulthandler.dump_traceback_later(self.after, repeat=False, file=self._file, exit=False)
        self.arms += 1

    def close(self) -> None:
        faulthandler.cancel_dump_traceback_later()
        if not self._file.closed:
            self._file.close()


PAUSE_PRIORITY = 50  # SCHED_FIFO: above every thread of ours (sim 20, loops 10), below the kernel's own (99)
MACHINE_PAUSE_S = 0.045  # a pause this long explains a 50 ms heartbeat timeout (the host had < 5 ms left)


class MachinePauses:
    """When the machine itself stopped running threads: a SCHED_FIFO 50 thread that sleeps
    1 ms and records every wake-up later than `over` s, with the hypervisor's steal time
    (/proc/stat) across it.

    Nothing of ours can keep such a thread off the CPU, so a late wake-up is the machine's:
    on a virtual machine, a vCPU the hypervisor deschedules (with steal time to show for
    it; `make timing-loop`'s table counts them on the machine it ran on). A host stalled
    that way is silent to the device, and the device's heartbeat timeout is right; a test
    that sees a heartbeat loss during such a pause can say it was the machine.

        with MachinePauses() as pauses:
            ...                                    # the timing-sensitive part
        pauses.longest(t0, t1)                     # (s) the longest pause within [t0, t1] (monotonic)

    Without permission for SCHED_FIFO (`realtime` False) the thread runs at normal
    priority and its pauses include ordinary scheduling: `trustworthy` says so."""

    def __init__(self, over: float = 0.02):
        self.over = float(over)
        self.pauses: list[tuple[float, float, int]] = []  # (monotonic start, length s, steal ticks across)
        self.realtime = False
        self._stop = None
        self._thread = None

    @property
    def trustworthy(self) -> bool:
        return self.realtime

    def longest(self, t0: float = float("-inf"), t1: float = float("inf")) -> float:
        """The longest pause overlapping [t0, t1] (monotonic s), 0.0 when none."""
        return max((length for start, length, _ in self.pauses if start < t1 and start + length > t0), default=0.0)

    def count(self, at_least: float) -> int:
        return sum(1 for _, length, _ in self.pauses if length >= at_least)

    def explain_heartbeat_loss(self, output: str, t0: float, t1: float | None = None,
                               what: str = "the test") -> str | None:
        """Why a heartbeat timeout named in `output` (a command's or a test's) is the
        machine's doing, or None: during [t0, t1] (monotonic; t1 default now) nothing
        could run on this machine for nearly the whole 50 ms timeout, so the device was
        right and the host's code is not at fault. Only with a real-time watcher: at
        normal priority a late wake-up is ordinary scheduling, which the host must survive."""
        longest = self.longest(t0, time.monotonic() if t1 is None else t1)
        if "heartbeat_timeout" not in output or not self.trustworthy or longest < MACHINE_PAUSE_S:
            return None
        steal = max((st for start, length, st in self.pauses if length == longest), default=0)
        return (f"this machine stopped running threads for {longest * 1e3:.0f} ms while {what} ran (a "
                f"SCHED_FIFO {PAUSE_PRIORITY} thread was not woken; hypervisor steal +{steal} ticks): the "
                "device's heartbeat timeout was right, the host's code is not at fault")

    def __enter__(self) -> "MachinePauses":
        import threading

        self._stop = threading.Event()
        started = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(started,), name="machine-pauses", daemon=True)
        self._thread.start()
        started.wait(5.0)
        return self

    def __exit__(self, *_exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    @staticmethod
    def _steal() -> int:
        """All CPUs' steal time (ticks of USER_HZ, 10 ms); 0 where /proc/stat has none."""
        try:
            with open("/proc/stat") as f:
                return int(f.readline().split()[8])
        except (OSError, IndexError, ValueError):
            return 0

    def _run(self, started) -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PAUSE_PRIORITY))
            self.realtime = True
        except (AttributeError, OSError):
            pass
        started.set()
        prev = read_at = time.monotonic()
        steal = self._steal()
        while not self._stop.is_set():
            time.sleep(0.001)
            now = time.monotonic()
            if now - prev > self.over:  # the steal since at most a second before the pause
                s = self._steal()
                self.pauses.append((prev, now - prev, s - steal))
                steal, read_at = s, now
            elif now - read_at >= 1.0:
                steal, read_at = self._steal(), now
            prev = now
