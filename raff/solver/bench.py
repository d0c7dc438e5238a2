"""`make bench-raff`: the solver's benchmark tables, written into docs/solver.md.

    python -m cinegen.raff.solver.bench [--out docs/solver.md] [--global-count 10000]

1. tracking step cost on every example robot (median / p99 µs), with the bare pinocchio
   FK + Jacobians of the same robot measured in the same run as the baseline;
2. global IK under the TRAC-IK protocol (UR5, Panda from example-robot-data, converted to
   RAFF): random configurations within the limits, target = FK, seed = mid-range,
   per-component 6-D tolerance 1e-5, timeout 5 ms;
3. forward kinematics of parallel robots: the DELTA against its closed form, the planar
   3-RRR's six assembly modes and mode continuity along a smooth actuator trajectory.
"""

from __future__ import annotations

import argparse
import glob
import os
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from cinegen.docblock import write_block

from .constraints import LinkTarget
from .fk import close_loops
from .global_ik import global_solver
from .robot import actuator_hold, loop_constraints
from .solver import Solver

BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"
STEPS = 2000
DT = 1e-3

# TRAC-IK v1.4.6 (Beeson & Ames 2015; numbers as published in the TRAC-IK README/table):
# success rate and mean solve time, 10,000 samples, 5 ms timeout, 1e-5 tolerance
PUBLISHED = {"ur5": (99.64, 0.36, 32.0), "panda": (99.49, 0.50, 61.0)}


def _examples_dir():
    from cinegen import raff

    return raff.EXAMPLES_DIR


def _robots():
    from cinegen import raff

    for path in sorted(glob.glob(os.path.join(_examples_dir(), "*.raff"))):
        try:
            world = raff.load(path)
        except Exception as exc:  # an example another part is still editing
            yield os.path.basename(path), None, f"load failed: {exc}"
            continue
        for rid, robot in world.robots.items():
            yield f"{os.path.basename(path)[:-5]}/{rid}", robot, None


def _task_frame(robot):
    """The device constraint's frame, else a tool named like an end effector, else the
    link frame with the most joints between it and the base."""
    if getattr(robot, "devices", None):
        return robot.devices[0].frame
    tools = getattr(robot, "tools", {}) or {}
    for name in ("effector", "tool0", "tcp", "handle", "platform", "panda_link8"):
        if name in tools:
            return tools[name]
    m = robot.model
    return max((robot.frame_of(link) for link in robot.link_ids),
               key=lambda f: len(m.supports[m.frames[f].parentJoint]))


def _start(robot, q):
    """Serial robots start 0.4 rad (or m·0.4) off their file pose, clamped into the
    ranges: file poses are often the stretched, singular zero pose."""
    if getattr(robot, "loops", None):
        return q
    m = robot.model
    lo = np.where(np.isfinite(m.lowerPositionLimit), m.lowerPositionLimit, -1e9)
    hi = np.where(np.isfinite(m.upperPositionLimit), m.upperPositionLimit, 1e9)
    return np.clip(q + 0.4, lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))


def _timed(fn, n):
    """Wall-clock µs of each call (the thread's CPU µs in ``_timed.cpu``)."""
    ts = np.empty(n)
    cpu = np.empty(n)
    for i in range(n):
        c0 = time.thread_time()
        t0 = time.perf_counter()
        fn(i)
        ts[i] = time.perf_counter() - t0
        cpu[i] = time.thread_time() - c0
    _timed.cpu = cpu * 1e6
    return ts * 1e6


def _cases():
    """(name, robot, task frame or None, axes or None) for every example robot, plus the
    DELTA alone (the haptic device's platform, position) and the pinocchio-built models."""
    from . import models

    for name, robot, problem in _robots():
        yield name, robot, problem, None, None
        if name.startswith("haptic_device/") and robot is not None:
            yield "haptic_device: DELTA platform (link 5)", robot, None, robot.frame_of(5), "xyz"
    d = models.delta()
    yield "models.delta (pinocchio-built DELTA)", d, None, d.frame_of(3), "xyz"
    ur5, tool = models.urdf_arm("ur5")
    yield "models.urdf_arm('ur5') (URDF, tool0)", ur5, None, tool, "xyz rx ry rz"


def bench_tracking(steps=STEPS):
    rows = []
    for name, robot, problem, frame_override, axes_override in _cases():
        if robot is None:
            rows.append((name, problem))
            continue
        try:
            q = _start(robot, close_loops(robot, robot.q0))
        except Exception as exc:
            rows.append((name, f"loops do not close at q0: {exc}"))
            continue
        m = robot.model
        frame = _task_frame(robot) if frame_override is None else frame_override
        hard = Solver(robot, loop_constraints(robot))
        rep = hard.step(q)
        dof = m.nv - rep.hard_rank
        pin.computeJointJacobians(m, hard.data, q)
        jz = pin.getFrameJacobian(m, hard.data, frame, pin.LOCAL_WORLD_ALIGNED)
        planar = np.abs(jz[[2, 3, 4]]).max() < 1e-12  # moves in the xy plane only
        axes = "xyz rx ry rz" if dof >= 6 else ("xy rz" if planar and dof >= 3 else "xy" if planar else "xyz")
        axes = axes_override or axes
        task = LinkTarget("bench", frame, None, axes)
        solver = Solver(robot, loop_constraints(robot) + [task])
        d = m.createData()
        pin.framesForwardKinematics(m, d, q)
        start = d.oMf[frame].copy()
        radius = max(0.005, 0.05 * np.linalg.norm(start.translation - d.oMi[1].translation))

        def target(i):
            t = i * DT
            p = start.translation + radius * np.array([np.cos(2 * np.pi * t) - 1, np.sin(2 * np.pi * t), 0.0])
            return pin.SE3(start.rotation, p)

        state = {"q": q.copy(), "it": 0, "loop": 0.0, "task": 0.0}

        def one(i):
            task.set_target(target(i))
            r = solver.step(state["q"], dt=DT)
            state["q"] = r.q
            state["it"] += r.iterations
            state["loop"] = max(state["loop"], r.hard_residual)
            state["task"] = max(state["task"], r.task_residual)

        one(0)
        # baseline: the bare pinocchio calls one linearisation needs, same robot, timed
        # right after each step (same moment, same load: its p99 shows the machine's tail)
        dd = m.createData()

        def base():
            pin.computeJointJacobians(m, dd, state["q"])
            pin.updateFramePlacements(m, dd)
            pin.getFrameJacobian(m, dd, frame, pin.LOCAL)

        ts, tc, tbc = np.empty(steps), np.empty(steps), np.empty(steps)
        for i in range(steps):
            c0 = time.thread_time()
            t0 = time.perf_counter()
            one(i + 1)
            ts[i] = time.perf_counter() - t0
            c1 = time.thread_time()
            base()
            tbc[i] = time.thread_time() - c1
            tc[i] = c1 - c0
        ts, tc, tbc = ts * 1e6, tc * 1e6, tbc * 1e6
        fk_mode = None
        if robot.loops:
            hold = actuator_hold(robot, q)
            fk = Solver(robot, loop_constraints(robot) + [hold])
            base_vals = hold.values.copy()
            st = {"q": q.copy()}

            def one_fk(i):
                hold.set_values(base_vals + 0.05 * np.sin(2 * np.pi * i * DT))
                st["q"] = fk.step(st["q"], dt=DT).q

            one_fk(0)
            _timed(one_fk, steps)
            tf = _timed.cpu
            fk_mode = (np.median(tf), np.percentile(tf, 99))
        rows.append((name, dict(nv=m.nv, loops=len(robot.loops), dof=dof, axes=axes, median=np.median(ts),
                                p99=np.percentile(ts, 99), cpu=np.median(tc), cpu99=np.percentile(tc, 99),
                                base=np.median(tbc), base99=np.percentile(tbc, 99), iters=state["it"] / (steps + 1),
                                loop=state["loop"], task=state["task"], fk=fk_mode)))
    return rows


def _raff_arm(name):
    from cinegen import raff

    robot = next(iter(raff.load(os.path.join(_examples_dir(), f"{name}.raff")).robots.values()))
    tool = {"ur5": "tool0", "panda": "panda_link8"}[name]
    return robot, robot.tools[tool]


def bench_global(count=10000, timeout=5e-3, tol=1e-5, wall_count=None):
    """Rows per arm with the timeout on the thread's CPU time, then (``wall_count`` samples
    of the same set) with the timeout on the wall clock, as TRAC-IK measures it."""
    rows = []
    for name, clock, n in (("ur5", time.thread_time, count), ("panda", time.thread_time, count),
                           ("ur5", time.perf_counter, wall_count), ("panda", time.perf_counter, wall_count)):
        if not n:
            continue
        robot, tool = _raff_arm(name)
        m = robot.model
        solver = global_solver(robot, tool)
        task = solver["target"]
        lo, hi = solver.lim_lo, solver.lim_hi
        mid = pin.neutral(solver.model)
        mid[solver.lim_q] = 0.5 * (lo + hi)
        rng = np.random.default_rng(2026)
        d = m.createData()
        qs = []
        for _ in range(count):
            qr = pin.neutral(m)
            qr[solver.lim_q] = rng.uniform(lo, hi)
            qs.append(qr)
        qs = qs[:n]
        ok, times, iters, wall = np.zeros(n, bool), np.zeros(n), np.zeros(n), np.zeros(n)
        for i, q_true in enumerate(qs):
            pin.framesForwardKinematics(m, d, q_true)
            task.set_target(d.oMf[tool])
            w0 = time.perf_counter()
            res = solver.solve_global(mid, tol, timeout, rng, clock=clock)
            wall[i] = time.perf_counter() - w0
            ok[i], times[i], iters[i] = res.success, res.time, res.iterations
            if res.success:  # independent check of every answer by pinocchio FK
                pin.framesForwardKinematics(m, d, res.q)
                err = max(np.abs(d.oMf[tool].translation - task.target.translation).max(),
                          np.abs(pin.log3(task.target.rotation.T @ d.oMf[tool].rotation)).max())
                ok[i] = err <= tol
        # baseline: one bare pinocchio FK + Jacobian of the same chain
        qb = mid.copy()

        def base(i):
            pin.computeJointJacobians(m, d, qb)
            pin.updateFramePlacement(m, d, tool)
            pin.getFrameJacobian(m, d, tool, pin.LOCAL)

        _timed(base, 5000)
        tb = np.median(_timed.cpu)
        rows.append((name, dict(n=n, clock="wall" if clock is time.perf_counter else "CPU", success=100 * ok.mean(), t_ok=1e3 * times[ok].mean(), t_all=1e3 * times.mean(),
                                wall_all=1e3 * wall.mean(),
                                it=iters[ok].mean(), per_it=1e6 * times.sum() / max(1, iters.sum()), base=tb, nv=m.nv)))
    return rows


def _three_sphere(theta, rb=0.100, rp=0.030, a=0.100, b=0.200):
    from .reference import delta_fk

    return delta_fk(theta, rb, rp, a, b)


def bench_parallel(n_fk=1000):
    from cinegen import raff

    from . import models

    out = {}
    robot = next(iter(raff.load(os.path.join(_examples_dir(), "haptic_device.raff")).robots.values()))
    shoulders = [robot.joint_of(link) for link in (2, 8, 13)]
    rng = np.random.default_rng(9)
    q = close_loops(robot, robot.q0)
    d = robot.model.createData()
    errs, ts = [], []
    for _ in range(n_fk):
        theta = rng.uniform(-0.3, 1.0, 3)
        prev = q.copy()
        q[shoulders] = theta
        t0 = time.perf_counter()
        q = close_loops(robot, q, start=prev)  # continuation from the previous solution
        ts.append(time.perf_counter() - t0)
        pin.framesForwardKinematics(robot.model, d, q)
        errs.append(np.abs(d.oMf[robot.frame_of(5)].translation - _three_sphere(theta)).max())
    out["delta"] = dict(n=n_fk, max_err=max(errs), median_ms=1e3 * np.median(ts))

    rrr = models.planar_3rrr()
    modes = models.rrr_modes(models.RRR_THETA)
    passive = [i for i in range(rrr.model.nq) if not rrr.actuated[i]]
    converged = 0
    worst = 0.0
    for mode in modes:
        seed = models.rrr_q(rrr, models.RRR_THETA, mode)
        seed[passive] += rng.uniform(-0.05, 0.05, len(passive))
        pose = models.rrr_pose(rrr, close_loops(rrr, seed, start=seed))  # the mode nearest an open start
        dlt = pose - mode
        dlt[2] = (dlt[2] + np.pi) % (2 * np.pi) - np.pi
        worst = max(worst, np.abs(dlt).max())
        converged += np.abs(dlt).max() < 1e-9
    hold = actuator_hold(rrr, rrr.q0)
    solver = Solver(rrr, loop_constraints(rrr) + [hold])
    jumps = checks = 0
    fewest = 99
    steps = 1000
    for mode in modes:
        q = models.rrr_q(rrr, models.RRR_THETA, mode)
        prev = models.rrr_pose(rrr, q)
        for k in range(1, steps + 1):
            # amplitude kept inside the region where all six modes exist (at 0.04 rad two
            # modes meet in a singularity and vanish: no branch to follow there)
            theta = models.RRR_THETA + 0.02 * np.sin(2 * np.pi * k / steps * np.array([1.0, 2.0, 3.0]))
            hold.set_values(theta)
            q = solver.step(q).q
            if k % 10 == 0:
                pose = models.rrr_pose(rrr, q)
                roots = models.rrr_modes(theta)
                fewest = min(fewest, len(roots))
                near = min(roots, key=lambda r: np.linalg.norm(_wrap(r - prev)))
                jumps += np.linalg.norm(_wrap(pose - near)) > 1e-8
                checks += 1
                prev = pose
    out["rrr"] = dict(modes=len(modes), converged=int(converged), worst=worst, jumps=int(jumps), checks=checks, steps=steps, fewest=fewest)
    return out


def _wrap(d):
    d = np.array(d, dtype=float)
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    return d


def render(tracking, global_rows, parallel, seconds) -> str:
    lines = [BEGIN, ""]
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    lines.append(f"Measured by `make bench-raff` on {platform.processor() or platform.machine()}, Python "
                 f"{platform.python_version()}, pinocchio {pin.__version__}, numpy {np.__version__}; "
                 f"load average at the end {load[0]:.2f} (the machine is shared: medians are robust, p99 less so); "
                 f"{seconds:.0f} s in all.")
    lines += ["", "### 1. Tracking step (one 1 ms haptic tick from the current state)", "",
              "Task: the device frame (else the end-effector tool, else the deepest link) follows a 1 Hz "
              "circle of radius 5 % of its distance to the base, full pose if the robot has >= 6 free DOF, "
              "else position (in-plane x y rz for planar robots); serial robots start 0.4 rad off their "
              "file pose (the file pose is often the stretched singular one). Baseline: one bare "
              "pinocchio `computeJointJacobians` + `updateFramePlacements` + `getFrameJacobian` of the same robot, "
              "timed right after every step (same moment, same load): a fixed, allocation-free piece of work, so "
              "its p99 / median ratio is the machine's own tail, to compare with the step's.",
              "",
              "Times are the thread's CPU time per step (`time.thread_time`: what the solver costs, "
              "independent of other processes on this shared 2-core machine); the wall-clock median and "
              "p99 of the same steps are given beside them (they include preemption by other processes).",
              "",
              "| robot | nv | loops | free DOF | task | CPU median µs | CPU p99 µs | wall median / p99 µs | iterations/step | max loop residual | max task residual | baseline CPU median / p99 µs | step / baseline (median) | p99 / median: step, baseline | FK mode CPU median / p99 µs |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in tracking:
        if isinstance(r, str):
            lines.append(f"| {name} | – | – | – | – | {r} | | | | | | | | | |")
            continue
        fk = f"{r['fk'][0]:.0f} / {r['fk'][1]:.0f}" if r["fk"] else "–"
        lines.append(f"| {name} | {r['nv']} | {r['loops']} | {r['dof']} | {r['axes'].replace(' ', '')} | {r['cpu']:.0f} | "
                     f"{r['cpu99']:.0f} | {r['median']:.0f} / {r['p99']:.0f} | {r['iters']:.2f} | {r['loop']:.1e} | {r['task']:.1e} | "
                     f"{r['base']:.1f} / {r['base99']:.1f} | {r['cpu'] / r['base']:.0f} | "
                     f"{r['cpu99'] / r['cpu']:.1f}, {r['base99'] / r['base']:.1f} | {fk} |")
    lines += ["", "Goal: <= 100 µs median and <= 300 µs p99 for a 6-DOF arm and the DELTA.", "",
              "### 2. Global IK, TRAC-IK protocol", "",
              "Random configurations uniform within the joint limits, target = FK (tool0 / panda_link8), "
              "seed = mid-range, success = every component of [position error; log3 rotation error] <= 1e-5, "
              "timeout 5 ms of the thread's CPU time (wall-clock mean of the same solves beside it). "
              "Every success re-checked by pinocchio FK.", "",
              "The last rows put the 5 ms timeout on the wall clock instead (as TRAC-IK does; the first "
              "samples of the same set): on this shared machine that includes preemption by other processes.", "",
              "| robot | timeout clock | samples | success % | mean ms (successes) | mean ms (all) | wall mean ms (all) | iterations (successes) | µs / iteration | FK+J baseline µs | TRAC-IK v1.4.6 success % / ms | KDL success % |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in global_rows:
        pub = PUBLISHED[name]
        lines.append(f"| {name} (nv={r['nv']}) | {r['clock']} | {r['n']} | {r['success']:.2f} | {r['t_ok']:.3f} | {r['t_all']:.3f} | {r['wall_all']:.3f} | {r['it']:.1f} | "
                     f"{r['per_it']:.1f} | {r['base']:.2f} | {pub[0]:.2f} / {pub[1]:.2f} | {pub[2]:.0f} |")
    lines += ["", "Goal: >= 99.9 % success and mean <= 0.5 ms.", "", "### 3. Forward kinematics of parallel robots", ""]
    dl = parallel["delta"]
    rr = parallel["rrr"]
    lines += ["| check | result |", "|---|---|",
              f"| DELTA (haptic_device.raff), {dl['n']} random actuator triples, close_loops vs three-sphere closed form | max error {dl['max_err']:.1e} m (goal < 1e-9), median {dl['median_ms']:.2f} ms per solve |",
              f"| planar 3-RRR, assembly modes at the reference actuators (independent numpy sweep) | {rr['modes']} |",
              f"| seeded near each mode (passive joints ±0.05 rad), close_loops converges to it | {rr['converged']} / {rr['modes']} (worst pose error {rr['worst']:.1e}) |",
              f"| tracking a smooth actuator trajectory from each mode ({rr['steps']} steps each), pose vs the continued independent root | {rr['jumps']} jumps in {rr['checks']} checks (fewest modes along the path: {rr['fewest']}) |",
              "", END]
    return "\n".join(lines)


def write(out_path, block):
    """``block`` is render()'s, its markers included."""
    write_block(Path(out_path), BEGIN, END, block.removeprefix(BEGIN).removesuffix(END), "bench-raff-solver")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/solver.md")
    ap.add_argument("--global-count", type=int, default=10000)
    ap.add_argument("--wall-count", type=int, default=10000, help="samples with the wall-clock timeout (0: none)")
    ap.add_argument("--steps", type=int, default=STEPS)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    tracking = bench_tracking(args.steps)
    print("tracking done", flush=True)
    parallel = bench_parallel()
    print("parallel done", flush=True)
    global_rows = bench_global(args.global_count, wall_count=args.wall_count)
    block = render(tracking, global_rows, parallel, time.perf_counter() - t0)
    write(args.out, block)
    print(block)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
