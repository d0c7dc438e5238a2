"""`make bench-sim`: real-time factor of the simulated device on one core, against a
baseline measured in the same run (the plant alone), plus the pacing jitter of the
real-time mode. Factors use the CPU time of the running thread (time.thread_time), so
other load on the machine does not count against them; the jitter is wall clock. Writes
the table, and every sentence quoting its figures (goal, load), into docs/sim.md between
the bench-sim markers; --prose-only rewrites the sentences from the table already there.

    python -m cinegen.sim.bench [--seconds 10] [--reps 5] [--doc docs/sim.md] [--prose-only]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from cinegen.docblock import read_block, write_block

BEGIN, END = "<!-- bench-sim:begin -->", "<!-- bench-sim:end -->"


class _TimedLib:
    """Proxy of the ctypes library that accumulates the time spent in cg_cosim_advance
    (firmware + plant + bus, all in C)."""

    def __init__(self, lib) -> None:
        self._lib = lib
        self.c_time = 0.0

    def cg_cosim_advance(self, h, n):
        t0 = time.thread_time()
        rc = self._lib.cg_cosim_advance(h, n)
        self.c_time += time.thread_time() - t0
        return rc

    def __getattr__(self, name):
        return getattr(self._lib, name)


def bench_plant(seconds: float) -> float:
    from cinegen.sim.hand import WORKSPACE_CENTRE
    from cinegen.sim.params import SimParams
    from cinegen.sim.plant import Plant, delta_ik

    p = SimParams()
    q = [*delta_ik(p, WORKSPACE_CENTRE), 0.0, 0.0, 0.0]
    pl = Plant(p, q0=q, seed=1)
    pl.set_hand(WORKSPACE_CENTRE)
    pl.set_drive([0.05, -0.05, 0.02, 0.1, 0.0, -0.1], enable=True)
    t0 = time.thread_time()
    pl.run(seconds)
    return seconds / (time.thread_time() - t0)


def bench_device(seconds: float) -> tuple[float, float]:
    """(device-only factor, end-to-end factor with the Python scripted host at 1 kHz)."""
    from cinegen.sim.device import SimDevice
    from cinegen.sim.hand import Sweep
    from cinegen.sim.scripted_host import ScriptedHost

    dev = SimDevice(seed=1)
    host = ScriptedHost(dev)
    host.bring_up()
    dev.set_hand_trajectory(Sweep(period=4.0))
    host.set_force((1.0, -0.5, 2.0))
    timed = _TimedLib(dev.lib)
    dev.lib = timed
    t0 = time.thread_time()
    host.run(seconds)
    wall = time.thread_time() - t0
    state = dev.status().state_name
    dev.close()
    if state != "forces_enabled":
        raise RuntimeError(f"bench device left forces_enabled: {state}")
    return seconds / timed.c_time, seconds / wall


def bench_realtime(seconds: float) -> dict:
    from cinegen.sim.device import SimDevice
    from cinegen.sim.runner import Runner

    dev = SimDevice(seed=1)
    run = Runner(dev, speed=1.0)
    run.until = dev.time + seconds
    run.start()
    run.wait(seconds + 5)
    rep = run.report()
    dev.close()
    return rep


# The goal as a ratio measured side by side, so that it means the same on any machine:
# the whole device at >= 0.36 x the plant alone's factor. It was set as ">= 50x real time"
# on the machine where the plant alone ran 138x (docs/sim.md's first table): 50 / 138.
GOAL_RATIO = 0.36
_ROWS = (("plant", "baseline: plant alone (C, RK4 at 10 kHz)"),
         ("device", "device: firmware + plant + bus (time in C)"),
         ("end_to_end", "device + Python scripted host at 1 kHz"))
_RT_ROWS = (("virtual_s/wall_s", "simulated / wall"), ("jitter_p50_us", "start lateness p50"),
            ("jitter_p99_us", "start lateness p99"), ("jitter_max_us", "start lateness max"),
            ("overruns", "overruns (resyncs)"))


def table(res: dict) -> str:
    rows = [
        "| configuration (one core; simulated s per CPU s) | real-time factor, median | min | ratio to baseline |",
        "|---|---|---|---|",
    ]
    base = res["plant"]["median"]
    for key, label in _ROWS:
        r = res[key]
        rows.append(f"| {label} | {r['median']:.0f}x | {r['min']:.0f}x | {r['median'] / base:.2f} |")
    rt = res["realtime"]
    rows += ["", "| real-time mode (1 ms chunks, wall-clock paced) | value |", "|---|---|",
             f"| simulated / wall | {rt['virtual_s']:.3f} s / {rt['wall_s']:.3f} s |",
             f"| start lateness p50 | {rt['jitter_p50_us']} us |",
             f"| start lateness p99 | {rt['jitter_p99_us']} us |",
             f"| start lateness max | {rt['jitter_max_us']} us |",
             f"| overruns (resyncs) | {rt['overruns']} |"]
    return "\n".join(rows)


def goal_met(res: dict) -> bool:
    return res["device"]["median"] / res["plant"]["median"] >= GOAL_RATIO


def prose(res: dict, meta: dict) -> str:
    """Every sentence that quotes a figure of the table, from the table."""
    base = res["plant"]["median"]
    ratio, e2e = res["device"]["median"] / base, res["end_to_end"]["median"] / base
    rt = res["realtime"]
    return (f"{meta['reps']} runs of {meta['seconds']:g} s simulated each; measured {meta['date']} by "
            f"`make bench-sim` on {meta['cores']} cores at load average {meta['load']:.1f} (the jitter rows "
            f"depend on that load; the factors are CPU time of the simulating thread).\n\n"
            f"Goal: the whole device (firmware + plant + bus) at >= {GOAL_RATIO:.2f} x the plant alone's "
            f"factor measured in the same run (the first goal, >= 50x real time, set where the plant alone "
            f"ran 138x): **{'met' if goal_met(res) else 'NOT met'}**, {ratio:.2f} "
            f"({res['device']['median']:.0f}x against {base:.0f}x). The end-to-end factor with a Python host "
            f"({e2e:.2f} of the baseline) is bounded by the host's per-message protocol encoding (cantools), "
            f"not by the simulator. In real time the simulated device kept {rt['virtual_s']:.3f} s in "
            f"{rt['wall_s']:.3f} s of wall clock with {rt['overruns']} overruns.")


def block(res: dict, meta: dict) -> str:
    return table(res) + "\n\n" + prose(res, meta)


def parse_block(text: str) -> tuple[dict, dict]:
    """The figures of a block written by block() (the inverse, to regenerate its prose)."""
    import re

    res = {}
    for key, label in _ROWS:
        m = re.search(rf"^\| {re.escape(label)} \| ([0-9.]+)x \| ([0-9.]+)x \|", text, re.M)
        if not m:
            raise ValueError(f"no row {label!r} in the bench-sim table")
        res[key] = {"median": float(m.group(1)), "min": float(m.group(2))}
    m = re.search(r"^\| simulated / wall \| ([0-9.]+) s / ([0-9.]+) s \|", text, re.M)
    rt = {"virtual_s": float(m.group(1)), "wall_s": float(m.group(2))}
    for key, label in _RT_ROWS[1:]:
        v = re.search(rf"^\| {re.escape(label)} \| ([0-9.]+)", text, re.M).group(1)
        rt[key] = int(v) if key == "overruns" else float(v)
    res["realtime"] = rt
    m = re.search(r"(\d+) runs of ([0-9.]+) s simulated each; measured (\S+) by `make bench-sim` on (\d+) "
                  r"cores at load average ([0-9.]+)", text)
    meta = {"reps": int(m.group(1)), "seconds": float(m.group(2)), "date": m.group(3),
            "cores": int(m.group(4)), "load": float(m.group(5))}
    return res, meta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--realtime-seconds", type=float, default=5.0)
    ap.add_argument("--doc", default=str(Path(__file__).resolve().parent.parent / "docs" / "sim.md"))
    ap.add_argument("--prose-only", action="store_true",
                    help="no measurement: rewrite the block's prose from the table already in --doc")
    args = ap.parse_args(argv)
    doc = Path(args.doc)
    if args.prose_only:
        res, meta = parse_block(read_block(doc, BEGIN, END, "bench-sim"))
    else:
        plant, device, e2e = [], [], []
        for _ in range(args.reps):
            plant.append(bench_plant(args.seconds))
            d, e = bench_device(args.seconds)
            device.append(d)
            e2e.append(e)
        res = {k: {"median": statistics.median(v), "min": min(v)} for k, v in
               (("plant", plant), ("device", device), ("end_to_end", e2e))}
        res["realtime"] = bench_realtime(args.realtime_seconds)
        meta = {"reps": args.reps, "seconds": args.seconds, "date": time.strftime("%Y-%m-%d"),
                "cores": os.cpu_count(), "load": os.getloadavg()[0]}
    text = block(res, meta)
    print(text)
    write_block(doc, BEGIN, END, f"\n{text}\n", "bench-sim")
    print(f"table written to {doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
