"""CPU time of processes from /proc (Linux), for the benchmarks' tables: which part of
the system used the cores while a configuration ran (`CpuMeter`)."""

from __future__ import annotations

import os
import time
from typing import Callable, Iterable

_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _stat(pid: int) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            text = f.read()
    except OSError:
        return None
    # the name (field 2) is in parentheses and may itself hold spaces or parentheses
    return text.rsplit(")", 1)[1].split()


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of process `pid` (all its threads), or None when it is gone."""
    fields = _stat(pid)
    return None if fields is None else (int(fields[11]) + int(fields[12])) / _TICK


def descendants(pid: int) -> list[int]:
    """Every process below `pid` (children, their children, ...)."""
    parent: dict[int, int] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            fields = _stat(int(name))
            if fields is not None:
                parent[int(name)] = int(fields[1])
    out, frontier = [], [pid]
    while frontier:
        p = frontier.pop()
        kids = [c for c, pp in parent.items() if pp == p]
        out += kids
        frontier += kids
    return out


def command_name(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/comm") as f:
            return f.read().strip()
    except OSError:
        return ""


class CpuMeter:
    """Percent of one core each named group of processes used since `start()`.

    A group is a function returning its pids at sampling time; a process that starts
    or ends within the window counts only for the part both samples saw."""

    def __init__(self, groups: dict[str, Callable[[], Iterable[int]]]):
        self.groups = groups
        self._t0 = 0.0
        self._c0: dict[str, dict[int, float]] = {}

    def _sample(self) -> dict[str, dict[int, float]]:
        out = {}
        for name, pids in self.groups.items():
            times = {pid: cpu_seconds(pid) for pid in pids()}
            out[name] = {pid: t for pid, t in times.items() if t is not None}
        return out

    def start(self) -> "CpuMeter":
        self._t0, self._c0 = time.monotonic(), self._sample()
        return self

    def percent(self) -> dict[str, float]:
        c1, dt = self._sample(), time.monotonic() - self._t0
        return {name: 100.0 * sum(t - self._c0[name][pid] for pid, t in c1[name].items() if pid in self._c0[name]) / dt
                for name in self.groups}
