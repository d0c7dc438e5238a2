"""Where every thread was when this process stopped running Python: a diagnostic for
heartbeat losses (`CINEGEN_STALL_TRACE=FILE`).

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
