"""The timing-sensitive tests, again and again, on a machine kept busy (`make timing-loop`).

A test is timing-sensitive when its outcome depends on a process paced to the wall clock
keeping up: a real-time simulated device or QEMU board and the host loop that must feed
its heartbeat, the demo's processes, a browser following a drag. Those tests carry the
`timing` marker (host, sim), and the whole HIL suite is one of them (run on the simulator
and on the QEMU image). A flake found here is fixed at its cause, not retried.

    .venv/bin/python .ci/timing_loop.py --loops 20 --load 2 [--doc docs/getting-started.md]

`--load K` runs K busy processes beside the tests (what `stress --cpu K` does), at the
tests' own priority. Each loop's JUnit files and the output of a failed step are kept in
build/timing-loop/; the summary table goes between the doc's timing-loop markers. A
process a step leaves running (a simulator, a robot endpoint, QEMU that its test did not
stop) would load every later loop: the loop adopts such orphans (Linux's child subreaper),
stops them, and counts the step as failed, naming them. Exit status 0 only when every
loop ran and passed.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime as dt
import importlib.util
import os
import platform
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _by_path(name: str):
    """host/NAME.py by its path (standard library only): this driver runs pytest on the
    package, it does not import it."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "host" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


docblock = _by_path("docblock")
stalls = _by_path("stalls")

OUT = ROOT / "build" / "timing-loop"
BEGIN, END = "<!-- timing-loop:begin -->", "<!-- timing-loop:end -->"

# (step name, pytest arguments after the common ones)
STEPS = (
    ("host+sim", ["-m", "timing"]),
    ("hil sim", ["hil_tests"]),
    ("hil qemu", ["hil_tests", "--target", "qemu"]),
)


@dataclass
class StepResult:
    name: str
    tests: int = 0
    failed: list[str] = field(default_factory=list)
    skipped: int = 0
    seconds: float = 0.0
    returncode: int = 0
    left_running: list[str] = field(default_factory=list)  # what the step did not stop


def junit_counts(path: Path) -> tuple[int, list[str], int]:
    """(tests run, ids of the failed or erroring ones, skipped) from a pytest JUnit file."""
    tests, failed, skipped = 0, [], 0
    for case in ET.parse(path).getroot().iter("testcase"):
        tests += 1
        if case.find("failure") is not None or case.find("error") is not None:
            failed.append(f"{case.get('classname', '')}::{case.get('name', '')}")
        elif case.find("skipped") is not None:
            skipped += 1
    return tests, failed, skipped


def run_step(loop: int, name: str, args: list[str], keep: set[int] = frozenset()) -> StepResult:
    tag = f"loop{loop:02d}-{name.replace(' ', '-').replace('+', '-')}"
    junit, log = OUT / f"{tag}.xml", OUT / f"{tag}.log"
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args,
           f"--junitxml={junit}"]
    if args and args[0] == "hil_tests":
        cmd.append(f"--hil-summary={OUT / (tag + '-summary.md')}")
    t0 = time.monotonic()
    with open(log, "w") as out:
        proc = subprocess.run(cmd, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    result = StepResult(name, seconds=time.monotonic() - t0, returncode=proc.returncode)
    if junit.exists():
        result.tests, result.failed, result.skipped = junit_counts(junit)
    if proc.returncode != 0 and not result.failed:
        result.failed.append(f"(pytest exited {proc.returncode}: see {log.relative_to(ROOT)})")
    result.left_running = stop_leftovers(keep)
    if result.left_running:
        result.failed.append(f"left running after the step: {', '.join(result.left_running)}")
    if proc.returncode == 0 and not result.failed:
        log.unlink()  # only a failed step's output is worth keeping
    return result


PR_SET_CHILD_SUBREAPER = 36  # <linux/prctl.h>


def adopt_orphans() -> bool:
    """Make this process the subreaper of its descendants: a process whose parent (a
    pytest step) exits is re-parented here, not to init, so `stop_leftovers` sees it."""
    try:
        return ctypes.CDLL(None, use_errno=True).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):  # not Linux: leftovers go unseen, as before
        return False


def children() -> dict[int, str]:
    """{pid: command line} of this process's children (adopted orphans included)."""
    me, out = os.getpid(), {}
    for entry in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            state, ppid = stat.rsplit(")", 1)[1].split()[:2]
            if int(ppid) == me and state == "Z":  # exited: reap it, nothing left running
                os.waitpid(int(entry), os.WNOHANG)
            elif int(ppid) == me:
                cmd = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                out[int(entry)] = cmd.strip() or stat.split("(", 1)[1].split(")", 1)[0]
        except (OSError, IndexError, ValueError, ChildProcessError):  # gone meanwhile
            continue
    return out


def stop_leftovers(keep: set[int], grace: float = 5.0) -> list[str]:
    """Children other than `keep` (the busy load) still there `grace` s after a step ended
    (a child that notices its parent gone may take a moment): killed, reaped, named."""
    deadline = time.monotonic() + grace
    while (left := {p: c for p, c in children().items() if p not in keep}) and time.monotonic() < deadline:
        time.sleep(0.2)
    named = []
    for pid, cmd in left.items():
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            continue
        named.append(f"{cmd[:80]} (pid {pid})")
    return named


def busy(k: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"], stdin=subprocess.DEVNULL)
            for _ in range(k)]


def table(loops: list[list[StepResult]], asked: int, load: int, started: dt.datetime, pauses=None) -> str:
    ran = len(loops)
    passed = sum(1 for steps in loops if all(not s.failed for s in steps))
    tests = sum(s.tests - s.skipped for s in loops[0]) if loops else 0
    lines = [
        f"Measured {started:%Y-%m-%d %H:%M} UTC by `make timing-loop` ({platform.machine()}, "
        f"{os.cpu_count()} CPU cores, {load} busy processes beside the tests): {ran} of {asked} loops ran, "
        f"{passed} passed; {tests} timing-sensitive tests a loop.",
        "",
        "| step | tests run a loop | skipped | loops passed | median s | max s | failures |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, (name, _args) in enumerate(STEPS):
        col = [steps[i] for steps in loops if len(steps) > i]
        if not col:
            continue
        secs = sorted(s.seconds for s in col)
        fails = sorted({f for s in col for f in s.failed})
        lines.append(f"| {name} | {col[0].tests - col[0].skipped} | {col[0].skipped} | "
                     f"{sum(1 for s in col if not s.failed)} of {len(col)} | {secs[len(secs) // 2]:.0f} | "
                     f"{secs[-1]:.0f} | {'; '.join(fails) if fails else 'none'} |")
    if pauses is not None and pauses.trustworthy:
        # a test that lost the device's heartbeat in such a pause skips, saying so
        n, longest = pauses.count(stalls.MACHINE_PAUSE_S), pauses.longest()
        lines += ["", f"The machine itself stopped running threads for {stalls.MACHINE_PAUSE_S * 1e3:.0f} ms or "
                      f"more {n} times during the run (longest {longest * 1e3:.0f} ms; a SCHED_FIFO "
                      f"{stalls.PAUSE_PRIORITY} thread not woken: `cinegen.stalls.MachinePauses`)."]
    return "\n".join(lines)


def write_doc(text: str, doc: Path) -> None:
    docblock.write_block(doc, BEGIN, END, f"\n{text}\n", "timing-loop")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--loops", type=int, default=20)
    ap.add_argument("--load", type=int, default=2, help="busy processes beside the tests")
    ap.add_argument("--minutes", type=float, default=None,
                    help="start no new loop after this many minutes (the table says how many ran)")
    ap.add_argument("--doc", type=Path, default=None, help="write the summary table into this file")
    args = ap.parse_args(argv)
    if args.loops < 1 or args.load < 0:
        ap.error("--loops must be at least 1 and --load at least 0")
    OUT.mkdir(parents=True, exist_ok=True)
    started, t0 = dt.datetime.now(dt.timezone.utc), time.monotonic()
    loops: list[list[StepResult]] = []
    adopt_orphans()
    load = busy(args.load)
    keep = {p.pid for p in load}
    with stalls.MachinePauses() as pauses:  # the whole run: how often the machine itself stopped
        try:
            for n in range(1, args.loops + 1):
                if args.minutes is not None and time.monotonic() - t0 > 60 * args.minutes:
                    break
                steps = [run_step(n, name, step_args, keep) for name, step_args in STEPS]
                loops.append(steps)
                line = ", ".join(f"{s.name} {s.tests - s.skipped - len(s.failed)}/{s.tests - s.skipped} "
                                 f"in {s.seconds:.0f} s" for s in steps)
                print(f"loop {n}/{args.loops}: {line}; load {os.getloadavg()[0]:.1f}", flush=True)
                for s in steps:
                    for f in s.failed:
                        print(f"  FAILED {s.name}: {f}", flush=True)
                if args.doc is not None:  # after every loop: a run cut short still leaves its table
                    write_doc(table(loops, args.loops, args.load, started, pauses), args.doc)
        except KeyboardInterrupt:
            print("timing-loop: interrupted; the table counts the loops that finished", flush=True)
        finally:
            for p in load:
                p.kill()
                p.wait()
    text = table(loops, args.loops, args.load, started, pauses)
    print(text)
    if args.doc is not None and loops:
        write_doc(text, args.doc)
    ok = len(loops) == args.loops and all(not s.failed for steps in loops for s in steps)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
