"""bench-raff: load and FK times of the examples, each against a baseline from the same run.

- load: ``cinegen.raff.load`` (parse + build the pinocchio model) vs pinocchio's own
  ``buildModelFromUrdf`` of the same robot exported to URDF;
- parse: the whole parser vs the tokenizer alone (the floor for any parser);
- FK: ``framesForwardKinematics`` on the RAFF-built model vs on the URDF-built model;
- start-up: ``cinegen raff --help / check / fk / ik`` as a user runs them (a new process
  each), against ``python -c pass`` in the same run, with the machine's load average.

    .venv/bin/python raff/bench.py [--update docs/raff.md] [--startup-only] [--runs N]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import cinegen.raff as raff
from cinegen.docblock import write_block
from cinegen.raff.lexer import tokenize
from cinegen.raff.parser import parse_text
from cinegen.raff.urdf import write_urdf

EXAMPLES = ["industrial_6r", "panda", "virtual_robot", "haptic_device", "stewart_6ups"]


def timed(fn, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        fn()
        out.append(time.perf_counter_ns() - t0)
    out.sort()
    return statistics.median(out) / 1e3, out[min(len(out) - 1, int(0.99 * len(out)))] / 1e3


def run() -> list[list[str]]:
    import logging
    logging.getLogger("cinegen.raff").setLevel(logging.ERROR)
    rows = []
    tmp = tempfile.mkdtemp()
    for name in EXAMPLES:
        path = raff.example(name)
        text = open(path, encoding="utf-8").read()
        robot = next(iter(raff.load(path).robots.values()))
        urdf = os.path.join(tmp, name + ".urdf")
        write_urdf(robot, urdf)
        m_urdf = pin.buildModelFromUrdf(urdf)
        load = timed(lambda: raff.load(path), 60)
        load_base = timed(lambda: pin.buildModelFromUrdf(urdf), 60)
        parse = timed(lambda: parse_text(text, path), 60)
        lex = timed(lambda: tokenize(text, path), 60)
        qs = [pin.randomConfiguration(robot.model) for _ in range(64)]
        d1, d2 = robot.model.createData(), m_urdf.createData()
        qs2 = [np.zeros(m_urdf.nq) for _ in qs]
        it = iter(range(10 ** 9))

        def fk_raff():
            pin.framesForwardKinematics(robot.model, d1, qs[next(it) % 64])

        def fk_urdf():
            pin.framesForwardKinematics(m_urdf, d2, qs2[next(it) % 64])
        fk = timed(fk_raff, 3000)
        fk_base = timed(fk_urdf, 3000)
        rows.append([name, str(robot.nq), f"{load[0]:.0f} / {load[1]:.0f}", f"{load_base[0]:.0f}",
                     f"{load[0] / load_base[0]:.2f}", f"{parse[0]:.0f}", f"{lex[0]:.0f}",
                     f"{parse[0] / lex[0]:.2f}", f"{fk[0]:.2f} / {fk[1]:.2f}", f"{fk_base[0]:.2f}",
                     f"{fk[0] / fk_base[0]:.2f}"])
    return rows


def table(rows) -> str:
    head = ["robot", "nq", "load µs median / p99", "URDF load µs", "ratio", "parse µs", "tokenize µs",
            "ratio", "FK µs median / p99", "FK (URDF model) µs", "ratio"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines.append("")
    lines.append(f"Measured by `make bench-raff` on {platform.machine()} / Python "
                 f"{platform.python_version()}, pinocchio {pin.__version__}; 60 loads, 3000 FK calls each.")
    return "\n".join(lines)


STARTUP_GOAL_S = 0.5  # issue 17: check and fk of an example under 0.5 s wall

# numpy, then pinocchio's compiled core alone (its extension module, which loads coal
# itself) without the package's __init__ and Python modules: what an `fk` that skipped
# them could save at most
PIN_CORE_ONLY = ("import importlib.machinery as m, importlib.util as u, os, numpy; "
                 "d = u.find_spec('pinocchio').submodule_search_locations[0]; "
                 "s = u.spec_from_file_location('pinocchio.pinocchio_pywrap_default', "
                 "os.path.join(d, 'pinocchio_pywrap_default' + m.EXTENSION_SUFFIXES[0])); "
                 "s.loader.exec_module(u.module_from_spec(s))")

BASELINE = "python -c pass (baseline)"
NUMPY = "python -c 'import numpy'"
PIN_CORE = "python: numpy + pinocchio's compiled core only"
FLOOR = "python -c 'import numpy, pinocchio' (floor of fk, ik)"
HELP = "cinegen raff --help"


def _cinegen() -> list[str]:
    """The `cinegen` command as installed next to this interpreter (what a user runs)."""
    script = os.path.join(os.path.dirname(sys.executable), "cinegen")
    return [script] if os.access(script, os.X_OK) else [sys.executable, "-m", "cinegen.cli"]


def startup_commands() -> list[tuple[str, list[str]]]:
    py = sys.executable
    cli = _cinegen() + ["raff"]
    ex = raff.example
    return [
        (BASELINE, [py, "-c", "pass"]),
        (NUMPY, [py, "-c", "import numpy"]),
        (PIN_CORE, [py, "-c", PIN_CORE_ONLY]),
        (FLOOR, [py, "-c", "import numpy, pinocchio"]),
        (HELP, cli + ["--help"]),
        ("cinegen raff check minidelta", cli + ["check", ex("minidelta")]),
        ("cinegen raff check ur5", cli + ["check", ex("ur5")]),
        ("cinegen raff fk haptic_device", cli + ["fk", ex("haptic_device"), "--q", '{"2": 30}']),
        ("cinegen raff fk ur5", cli + ["fk", ex("ur5"), "--q", '{"2": 30}']),
        ("cinegen raff ik ur5", cli + ["ik", ex("ur5"), "--link", "10", "--target", "0.3,0.1,0.2"]),
    ]


def run_child(name: str, argv: list[str], env: dict | None = None) -> tuple[float, float]:
    """(wall s, CPU s) of one command as a new process; one that fails stops the bench."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False, env=env)
    t1 = time.perf_counter()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if res.returncode != 0:
        raise SystemExit(f"bench-raff: {name} exited {res.returncode}: {res.stderr.decode(errors='replace')[-400:]}")
    return t1 - t0, r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime


def startup(runs: int = 9) -> list[list[str]]:
    """Wall and CPU time of each command as a new process; medians over ``runs`` after one
    round that is not counted (it fills the file cache), interleaved so that a change of
    the machine's load hits every row alike. A command that fails stops the bench."""
    cmds = startup_commands()
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")  # what `cinegen raff` sets: the import rows alike
    wall = {name: [] for name, _ in cmds}
    cpu = {name: [] for name, _ in cmds}
    for k in range(runs + 1):
        for name, argv in cmds:
            w, c = run_child(name, argv, env)
            if k == 0:
                continue
            wall[name].append(w)
            cpu[name].append(c)
    base_wall = statistics.median(wall[BASELINE])
    base_cpu = statistics.median(cpu[BASELINE])
    rows = []
    for name, _ in cmds:
        w, c = statistics.median(wall[name]), statistics.median(cpu[name])
        rows.append([name, f"{w:.3f}", f"{c:.3f}", f"{w / base_wall:.1f}", f"{c / base_cpu:.1f}"])
    return rows


CHAIN_GOAL_CPU_S = 1.0  # issue 17: a 10,000-link chain checks in under 1 s of CPU


def chain_text(n: int) -> str:
    """A serial chain of n links (the worst case of a walk that is not linear)."""
    links = "".join(f"  link {i} {{ pred {i - 1} }}\n" for i in range(1, n + 1))
    return f"RAFF chain\nrobot r {{\n{links}}}\n"


def chain_validation(runs: int = 3) -> str:
    """`cinegen raff check` of 1,000- and 10,000-link chains as new processes (CPU time,
    median of `runs`), beside a 1-link chain in the same run (the command's start)."""
    cli = _cinegen() + ["raff", "check"]
    tmp = tempfile.mkdtemp()
    cases = []
    for n in (1, 1000, 10000):
        path = os.path.join(tmp, f"chain{n}.raff")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(chain_text(n))
        cases.append((f"cinegen raff check, a {n:,}-link chain" + (" (baseline)" if n == 1 else ""), path, n))
    cpu = {name: [] for name, _, _ in cases}
    for _ in range(runs):
        for name, path, _ in cases:
            cpu[name].append(run_child(name, cli + [path])[1])
    med = {name: statistics.median(v) for name, v in cpu.items()}
    base = med[cases[0][0]]
    lines = ["| command (new process) | CPU s (median) | above the baseline, per link |", "|---|---|---|"]
    for name, _, n in cases:
        per = "" if n == 1 else f"{(med[name] - base) / (n - 1) * 1e6:.1f} µs"
        lines.append(f"| {name} | {med[name]:.3f} | {per} |")
    big = med[cases[-1][0]]
    lines += ["", f"Goal: a 10,000-link chain checks in under {CHAIN_GOAL_CPU_S:.0f} s of CPU: "
                  f"{'met' if big < CHAIN_GOAL_CPU_S else 'not met'} in this run ({big:.3f} s, the "
                  f"command's start included; the 1,000-link chain {med[cases[1][0]]:.3f} s, one link {base:.3f} s)."]
    return "\n".join(lines)


def bytecode_state() -> str:
    """Whether the modules the commands import start from cached bytecode: without it each
    start compiles them anew (uv installs none; PYTHONDONTWRITEBYTECODE stops Python from
    writing it)."""
    import importlib.util

    import cinegen.raff.parser

    def cached(mod) -> bool:
        return os.path.exists(importlib.util.cache_from_source(mod.__file__))
    packages = "cached" if cached(np) and cached(pin) else "not cached (`make venv` compiles it)"
    own = "cached" if cached(cinegen.raff.parser) else "not cached"
    flag = "set" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "not set"
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "1")
    return (f"Bytecode of the installed packages (numpy, pinocchio...): {packages}; of cinegen's "
            f"own modules: {own}; PYTHONDONTWRITEBYTECODE {flag}. Every row with "
            f"OPENBLAS_NUM_THREADS={blas} (`cinegen raff` sets 1 unless told otherwise).")


def startup_table(rows, load_before, load_after) -> str:
    head = ["command (new process)", "wall s (median)", "CPU s (median)", "wall / baseline",
            "CPU / baseline"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines.append("")
    lines.append(f"Measured by `make bench-raff` on {platform.machine()} ({os.cpu_count()} cores) / Python "
                 f"{platform.python_version()}, numpy {np.__version__}, pinocchio {pin.__version__}; "
                 f"1-minute load average {load_before:.1f} before and {load_after:.1f} after the run "
                 f"(a load above the core count stretches wall time, not CPU time). {bytecode_state()}")
    by = {r[0]: r for r in rows}
    lines.append("")
    for kind in ("check", "fk"):
        mine = [r for r in rows if f" {kind} " in r[0]]
        worst_wall = max(mine, key=lambda r: float(r[1]))
        worst_cpu = max(mine, key=lambda r: float(r[2]))
        wall_ok = "met" if float(worst_wall[1]) < STARTUP_GOAL_S else "not met"
        cpu_ok = "under" if float(worst_cpu[2]) < STARTUP_GOAL_S else "over"
        lines.append(f"Goal: `{kind}` of an example under {STARTUP_GOAL_S} s wall: {wall_ok} in this run "
                     f"(slowest: {worst_wall[0]}, {worst_wall[1]} s wall); its CPU, which the load "
                     f"does not stretch, is {worst_cpu[2]} s ({cpu_ok} {STARTUP_GOAL_S} s; "
                     f"{worst_cpu[4]}x the bare interpreter's start).")
        lines.append("")
    base = float(by[BASELINE][2])
    np_cpu = float(by[NUMPY][2])
    core_cpu = float(by[PIN_CORE][2])
    pin_cpu = float(by[FLOOR][2])
    fk = max((r for r in rows if " fk " in r[0]), key=lambda r: float(r[2]))
    fk_cpu = float(fk[2])
    above = max(float(r[2]) - pin_cpu for r in rows if " fk " in r[0] or " ik " in r[0])
    check_cpu = max(float(r[2]) for r in rows if " check " in r[0])
    help_cpu = float(by[HELP][2])

    def share(x: float) -> str:
        return f"{x:.3f} s ({max(x, 0.0) / fk_cpu:.0%})"
    lines.append(f"Where `fk`'s CPU goes ({fk[0]}, {fk_cpu:.3f} s): the interpreter {share(base)}, "
                 f"importing numpy {share(np_cpu - base)}, pinocchio on top of it "
                 f"{share(pin_cpu - np_cpu)}, the command's own work (its modules, parse, model, "
                 f"loops, FK, print) {share(fk_cpu - pin_cpu)}. Of pinocchio's import, its compiled "
                 f"core alone (the extension module, which loads coal) is {core_cpu - np_cpu:.3f} s: "
                 f"skipping the package's Python modules would save {pin_cpu - core_cpu:.3f} s. "
                 f"`fk` and `ik` cost at most {above:.3f} s of CPU above importing numpy and "
                 f"pinocchio; `check` imports neither and costs {check_cpu:.3f} s of CPU at most, "
                 f"{check_cpu - help_cpu:.3f} s above `--help`, which costs {help_cpu - base:.3f} s "
                 f"above the bare interpreter.")
    return "\n".join(lines)


def _update(path: str, marker: str, md: str) -> None:
    write_block(Path(path), f"<!-- {marker}:begin -->", f"<!-- {marker}:end -->", f"\n{md}\n", "bench-raff")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--update", help="Markdown file whose bench sections to rewrite")
    ap.add_argument("--startup-only", action="store_true", help="only the start-up table")
    ap.add_argument("--runs", type=int, default=9, help="start-up: runs of each command (median)")
    args = ap.parse_args()
    load_before = os.getloadavg()[0]
    md_startup = startup_table(startup(args.runs), load_before, os.getloadavg()[0]) + "\n\n" + chain_validation()
    print(md_startup)
    if args.update:
        _update(args.update, "startup", md_startup)
    if args.startup_only:
        return 0
    md = table(run())
    print(md)
    if args.update:
        _update(args.update, "bench", md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
