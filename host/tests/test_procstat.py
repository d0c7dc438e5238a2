"""CPU accounting from /proc, against the kernel's own rusage and a known process tree."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time

import pytest

from cinegen.procstat import CpuMeter, cpu_seconds, descendants

pytestmark = pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux /proc")


def _burn(seconds: float) -> None:
    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


def test_cpu_seconds_of_this_process_equals_its_rusage_to_a_clock_tick():
    _burn(0.3)
    ru = resource.getrusage(resource.RUSAGE_SELF)
    ours = cpu_seconds(os.getpid())
    assert abs(ours - (ru.ru_utime + ru.ru_stime)) <= 2.0 / os.sysconf("SC_CLK_TCK") + 0.01, (ours, ru)


def test_a_process_that_is_gone_has_no_cpu_time():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert cpu_seconds(p.pid) is None


def test_descendants_include_grandchildren_and_the_meter_sees_a_busy_one():
    code = ("import subprocess, sys; c = subprocess.Popen([sys.executable, '-c', "
            "'import time\\nend = time.process_time() + 1.0\\nwhile time.process_time() < end: pass']); c.wait()")
    child = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and len(descendants(child.pid)) < 1:
            time.sleep(0.01)
        (grandchild,) = descendants(child.pid)
        assert grandchild in descendants(os.getpid()) and child.pid in descendants(os.getpid())
        g0 = cpu_seconds(grandchild)
        t0 = time.monotonic()
        meter = CpuMeter({"tree": lambda: [child.pid, *descendants(child.pid)], "idle": lambda: []}).start()
        time.sleep(0.4)
        usage = meter.percent()
        g1, dt = cpu_seconds(grandchild), time.monotonic() - t0
        # the meter reports what the grandchild (the only busy one) used, to a clock tick
        tick = 100.0 / os.sysconf("SC_CLK_TCK") / dt
        assert usage["idle"] == 0.0
        assert g1 > g0
        assert usage["tree"] == pytest.approx(100.0 * (g1 - g0) / dt, abs=3 * tick), usage
        assert usage["tree"] <= 100.0 + 3 * tick
    finally:
        child.wait(10)
