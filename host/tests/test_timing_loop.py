"""`make timing-loop` (.ci/timing_loop.py) stops and names what a step leaves running:
an orphan outliving the grace period is killed and reported; one that exits within it
is not. Run in a child process: a subreaper pytest would adopt every later test's orphans."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = textwrap.dedent("""
    import importlib.util, json, os, subprocess, sys, time
    spec = importlib.util.spec_from_file_location("timing_loop", sys.argv[1])
    tl = sys.modules["timing_loop"] = importlib.util.module_from_spec(spec); spec.loader.exec_module(tl)
    assert tl.adopt_orphans()
    # a step that leaves `sleep 60` behind and one whose child exits 0.3 s after it
    subprocess.run(["bash", "-c", "sleep 60 & exit 0"], check=True)
    subprocess.run(["bash", "-c", "(sleep 0.3) & exit 0"], check=True)
    orphans = [p for p, c in tl.children().items() if "sleep 60" in c]
    t0 = time.monotonic()
    named = tl.stop_leftovers(set(), grace=1.5)
    alive = [p for p in orphans if os.path.exists(f"/proc/{p}") and open(f"/proc/{p}/stat").read().split()[2] != "Z"]
    print(json.dumps({"orphans": orphans, "named": named, "alive": alive, "left": tl.children(),
                      "waited": time.monotonic() - t0}))
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the child subreaper is Linux's")
def test_an_orphan_the_step_left_is_killed_and_named_one_that_exits_in_the_grace_period_is_not():
    out = subprocess.run([sys.executable, "-c", PROBE, str(ROOT / ".ci" / "timing_loop.py")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert len(r["orphans"]) == 1  # adopted: the subreaper sees its grandchild
    assert len(r["named"]) == 1 and r["named"][0].startswith("sleep 60 (pid ")
    assert r["alive"] == [] and r["left"] == {}  # killed and reaped; the 0.3 s one exited by itself
    assert r["waited"] >= 1.5  # the leftover was given the whole grace period first


def test_the_table_counts_the_machines_own_pauses_of_45_ms_or_more():
    import datetime as dt
    import importlib.util

    spec = importlib.util.spec_from_file_location("timing_loop", ROOT / ".ci" / "timing_loop.py")
    tl = sys.modules["timing_loop"] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tl)
    pauses = tl.stalls.MachinePauses()
    pauses.realtime = True
    pauses.pauses = [(1.0, 0.101, 10), (5.0, 0.045, 0), (9.0, 0.0449, 0), (12.0, 0.03, 0)]
    step = tl.StepResult("host+sim", tests=54, seconds=200.0)
    text = tl.table([[step]], 20, 2, dt.datetime(2026, 12, 25, 11, 0), pauses)
    assert "for 45 ms or more 2 times during the run (longest 101 ms" in text
    pauses.realtime = False  # at normal priority its late wake-ups prove nothing: not reported
    assert "stopped running threads" not in tl.table([[step]], 20, 2, dt.datetime(2026, 12, 25, 11, 0), pauses)
