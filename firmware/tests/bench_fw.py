#!/usr/bin/env python3
"""make bench-fw: instruction counts of the firmware hot paths on the host build.

Runs cg_fw_bench under valgrind --tool=callgrind once per measured function, with
--toggle-collect=<function> (only that function's instructions count) and
--dump-after=<function> (one profile dump per call), so each call's count is known and
medians / p99 are real per-call statistics. The baseline is measured in the same run:
an empty noinline call (the cost of the measurement itself) and the FK alone.
The Markdown table replaces the block between the bench-fw markers in docs/firmware.md.
"""
import argparse
import glob
import importlib.util
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

CASES = [
    ("empty", "baseline: empty noinline call"),
    ("fk", "DELTA forward kinematics alone"),
    ("current", "six-motor current-loop update (cg_device_current_step)"),
    ("tick", "1 kHz haptic tick (cg_device_tick: bus in, FK, J, supervisor, J^T, bus out)"),
]
BEGIN, END = "<!-- bench-fw:begin -->", "<!-- bench-fw:end -->"
# host/docblock.py by its path: make runs this script with the system python3, without the cinegen package
_spec = importlib.util.spec_from_file_location(
    "docblock", pathlib.Path(__file__).resolve().parents[2] / "host" / "docblock.py")
docblock = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(docblock)


def measure(exe, what, calls, tmp):
    out = os.path.join(tmp, f"cg.{what}")
    cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", f"--toggle-collect=bench_{what}",
           f"--dump-after=bench_{what}", f"--callgrind-out-file={out}", exe, what, str(calls)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    counts = []
    for f in glob.glob(out + ".*"):
        text = pathlib.Path(f).read_text(errors="replace")
        m = re.search(r"^summary:\s+(\d+)", text, re.M) or re.search(r"^totals:\s+(\d+)", text, re.M)
        if m and int(m.group(1)) > 0:
            counts.append(int(m.group(1)))
    if len(counts) < calls * 0.9:
        raise SystemExit(f"bench-fw: only {len(counts)} of {calls} dumps for {what}")
    return sorted(counts)


def p99(xs):
    return xs[min(len(xs) - 1, int(round(0.99 * (len(xs) - 1))))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--doc", required=True)
    ap.add_argument("--calls", type=int, default=300)
    a = ap.parse_args()
    if shutil.which("valgrind") is None:
        print("bench-fw: valgrind not installed, skipped")
        return 0
    exe = os.path.join(a.build, "firmware", "cg_fw_bench")
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for what, _ in CASES:
            res[what] = measure(exe, what, a.calls, tmp)
    base = statistics.median(res["empty"])
    fk = statistics.median(res["fk"]) - base
    rows = ["| operation | calls | median instr. | p99 | max | median - baseline | / FK |",
            "|---|---:|---:|---:|---:|---:|---:|"]
    for what, label in CASES:
        xs = res[what]
        med = statistics.median(xs)
        net = med - base
        ratio = f"{net / fk:.1f}" if what not in ("empty",) and fk > 0 else "-"
        rows.append(f"| {label} | {len(xs)} | {med:.0f} | {p99(xs)} | {xs[-1]} | {net:.0f} | {ratio} |")
    table = "\n".join(rows)
    note = (f"Host build (x86-64, gcc, CMake preset `host`), valgrind callgrind, one dump per call, "
            f"every call (column calls) with the device in forces_enabled and a host streaming wrench "
            f"commands on classic CAN while the hand circles (r = 20 mm, 1 kHz R-L winding plant). Budgets on the Cortex-M4F (issue 4): tick <= 5000, "
            f"current update <= 1000 instructions; x86-64 counts are indicative only.")
    docblock.write_block(pathlib.Path(a.doc), BEGIN, END, f"\n{note}\n\n{table}\n", "bench-fw")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
