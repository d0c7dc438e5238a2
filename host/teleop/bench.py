"""`make bench-host`: end-to-end haptic latency on the simulated device, the host's share,
and the wall-stability table. Writes a Markdown section into docs/haptics.md.

Latency, "from a sample on the device to the resulting force applied on the device", is
measured in the simulator's virtual time with the host's real compute time charged to
it: the device (firmware + plant) runs in 0.1 ms steps; when a state frame has crossed
the serial line (2 Mbaud, its line time simulated), the host decodes it, runs the whole
teleop tick and encodes the command, timed on the wall clock; the simulator is advanced
by that time before the command bytes go on the line; the firmware applies the command
at its next 1 kHz tick, whose state reports the command's seq. latency = device time of
that tick - device time of the sample the command answered (the echo).
Baseline, same harness and run: a host that decodes and answers a constant zero wrench.

The host's time is its thread's CPU time (time.thread_time), which is what this loop
costs; on a machine shared with other jobs the wall clock mostly measures preemption.
Both are reported.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinegen.docblock import write_block

BEGIN, END = "<!-- bench-host:begin -->", "<!-- bench-host:end -->"
SOLVER_BEGIN, SOLVER_END = "<!-- bench-host-solver:begin -->", "<!-- bench-host-solver:end -->"
STATE_FUNC = 8  # function code of dev_state_fd (protocol/cinegen.dbc)


@dataclass
class LatencyResult:
    name: str
    latency: list  # s, device time sample -> applied
    decode: list  # s, wall
    solver: list
    forces: list
    encode: list
    host: list  # decode + solver + forces + encode (CPU time)
    wall: list = None  # the same on the wall clock

    def __post_init__(self):
        if self.wall is None:
            self.wall = []

    def q(self, xs, p):
        return float(np.percentile(np.array(xs), p)) if xs else math.nan


def _session_for(robot_name: str):
    from cinegen.haptics.mapping import MappingSettings
    from cinegen.teleop.session import TeleopSession, TeleopSettings

    if robot_name == "arm3":
        import coal
        import pinocchio as pin

        from cinegen.teleop.testing import ArmRobot, Obstacle

        robot = ArmRobot()
        d = robot.model.createData()
        pin.framesForwardKinematics(robot.model, d, robot.q0)
        x = d.oMf[robot.frame_of(3)].translation[0] + 0.012
        obstacles = [Obstacle("wall", pin.SE3(np.eye(3), np.array([x + 0.05, 0, 0.3])), coal.Box(0.1, 1.0, 1.0))]
        return TeleopSession(robot, obstacles=obstacles, settings=TeleopSettings(mapping=MappingSettings(scale=2.0), link=3))
    from cinegen import raff

    if robot_name == "workcell":  # `make demo`'s PUMA, its obstacles and its settings file
        from pathlib import Path

        from cinegen.teleop.session import load_settings

        path = raff.example("workcell")
        world = raff.load(path)
        return TeleopSession(world.robots["puma"], obstacles=world.obstacles,
                             settings=load_settings(Path(path).with_suffix(".teleop.toml")))
    world = raff.load(raff.example(robot_name))
    robot = next(iter(world.robots.values()))
    return TeleopSession(robot, obstacles=world.obstacles, settings=TeleopSettings(mapping=MappingSettings(scale=2.0)))


BALL_CENTRE, BALL_RADIUS = np.array([0.450, 0.350, -0.150]), 0.080  # raff/examples/workcell.raff


def _into_the_ball(session):
    """Hand offset (device m) over time that drives the work cell's tool 30 mm into its
    ball in 0.5 s and holds it there (device and robot axes are aligned, scale from the
    settings): the proxy then works on contacts every tick."""
    tool0 = session._tool_pose(session.q).translation
    to_ball = BALL_CENTRE - tool0
    direction = to_ball / np.linalg.norm(to_ball)
    travel = (np.linalg.norm(to_ball) - BALL_RADIUS + 0.03) / session.settings.mapping.scale
    return lambda tt: direction * travel * min(1.0, tt / 0.5)


def measure_latency(name: str, session, seconds: float = 2.0, seed: int = 1, hand=None) -> LatencyResult:
    """Run the co-simulated loop; session None = the zero-wrench baseline host; hand:
    offset of the hand (device m) as a function of time, default a 15 mm circle."""
    from cinegen.haptics.simwall import _bring_up, _SerialHost
    from cinegen.protocol import PROTOCOL_VERSION, codec, framing
    from cinegen.sim.device import SimDevice
    from cinegen.sim.hand import WORKSPACE_CENTRE
    from cinegen.teleop.session import HandSample

    dev = SimDevice(seed=seed)
    res = LatencyResult(name, [], [], [], [], [], [])
    try:
        host = _SerialHost(dev)
        _bring_up(dev, host)
        sub, dec = host.sub, framing.StreamDecoder()
        wrench = codec.fixed_layout("host_wrench_fd")
        step = dev.period  # current-loop period (0.1 ms)
        centre = np.array(WORKSPACE_CENTRE)
        sample_time: dict[int, float] = {}  # our command seq -> device time of the answered sample
        seq = 0
        last_applied = None
        t_end = dev.time + seconds
        hb_next = dev.time
        while dev.time < t_end:
            tt = dev.time - (t_end - seconds)
            if hand is None:
                dev.set_hand_target(centre + 0.015 * np.array([math.sin(2 * math.pi * tt), math.cos(2 * math.pi * tt) - 1, 0.0]))
            else:
                dev.set_hand_target(centre + hand(tt))
            dev.advance(step)
            if dev.time >= hb_next:
                host.send("host_heartbeat", {"protocol_version": PROTOCOL_VERSION, "host_state": 1, "uptime": round(dev.time, 3)})
                hb_next = dev.time + 0.1
            frames = []
            while sub.items:
                chunk, _t = sub.items.popleft()
                frames += dec.feed(chunk)
            # like the device client: every frame is decoded, only the newest state is
            # answered (a host slower than 1 kHz skips samples instead of queueing them)
            state_frames = [(fid, p) for fid, p in frames if codec.split_id(fid)[0] == STATE_FUNC]
            for fid, payload in state_frames[-1:]:
                w0 = time.perf_counter()
                t0 = time.thread_time()
                try:
                    msg = codec.decode(fid, payload)
                except codec.DecodeError:
                    continue
                t1 = time.thread_time()
                s = msg.signals
                wseq = int(s["wrench_seq"])
                if wseq != last_applied and wseq in sample_time:
                    res.latency.append(float(s["timestamp"]) - sample_time.pop(wseq))
                last_applied = wseq
                if session is not None:
                    session.clock = time.thread_time
                    sample = HandSample(np.array([s["pos_x"], s["pos_y"], s["pos_z"]]), np.array([s["joy_roll"], s["joy_pitch"], s["joy_yaw"]]), int(s["buttons"]))
                    f, tq = session.tick(sample, applied=None)
                    tm = session.snapshot().times
                    t_solver, t_forces = tm.solver, tm.forces
                else:
                    f, tq = np.zeros(3), np.zeros(3)
                    t_solver = t_forces = 0.0
                t2 = time.thread_time()
                seq = (seq + 1) % 65536
                # the device client's send path: the DBC layout as one struct (codec.fixed_layout)
                fid_out = wrench.frame_id(1)
                data = wrench.pack((float(f[0]), float(f[1]), float(f[2]), float(tq[0]), float(tq[1]), float(tq[2]), seq, int(s["seq"])))
                wire = framing.encode_frame(fid_out, data)
                t3 = time.thread_time()
                host_time = t3 - t0
                res.wall.append(time.perf_counter() - w0)
                # charge the host's compute time to the device's clock, then send
                dev.advance(math.ceil(host_time / step) * step)
                dev.serial_write(wire)
                sample_time[seq] = float(s["timestamp"])
                res.decode.append(t1 - t0)
                res.solver.append(t_solver)
                res.forces.append(t_forces)
                res.encode.append(t3 - t2)
                res.host.append(host_time)
    finally:
        dev.close()
    return res


def wall_table(quick: bool = False) -> list[tuple]:
    from cinegen.haptics.simwall import run_sim_wall
    from cinegen.haptics.wall1d import WallCase, simulate

    rows = []
    for delay_ms in (0, 1, 2, 5):
        for pc in (False, True):
            r = simulate(WallCase(stiffness=5000.0, delay_samples=delay_ms), duration=2.0, passivity=pc)
            rows.append(("1-DOF model", f"{delay_ms} ms round trip", "on" if pc else "off", r.tail_peak_to_peak() * 1e3, r.energy.min() * 1e3))
    for delay in (0.0, 0.002, 0.005):
        for pc in (False, True):
            r = run_sim_wall(stiffness=5000.0, delay=delay, passivity=pc, duration=1.5 if quick else 2.0)
            rows.append(("simulated device", f"{delay * 1e3:.0f} ms each way", "on" if pc else "off", r.tail_peak_to_peak() * 1e3, r.energy.min() * 1e3))
    return rows


def _fmt_us(x: float) -> str:
    return f"{x * 1e6:.0f}"


def render(results: list[LatencyResult], walls: list[tuple], meta: str) -> str:
    base = next(r for r in results if r.name == "baseline")
    out = [BEGIN, "", f"_Generated by `make bench-host` ({meta})._", ""]
    out += ["End-to-end latency, device sample -> force applied on the device (device time, 1 kHz ticks, the host's CPU time charged to the device clock), and the host's share (stage columns: CPU time medians):", ""]
    out += ["| host | latency median (ms) | latency p99 (ms) | ratio to baseline (median) | host CPU median / p99 (us) | host wall median / p99 (us) | decode (us) | solver + proxy (us) | forces + passivity (us) | encode (us) |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lm, lp = r.q(r.latency, 50), r.q(r.latency, 99)
        ratio = lm / base.q(base.latency, 50)
        out.append(f"| {r.name} | {lm * 1e3:.2f} | {lp * 1e3:.2f} | {ratio:.2f} | {_fmt_us(r.q(r.host, 50))} / {_fmt_us(r.q(r.host, 99))} | "
                   f"{_fmt_us(r.q(r.wall, 50))} / {_fmt_us(r.q(r.wall, 99))} | "
                   f"{_fmt_us(r.q(r.decode, 50))} | {_fmt_us(r.q(r.solver, 50))} | {_fmt_us(r.q(r.forces, 50))} | {_fmt_us(r.q(r.encode, 50))} |")
    out += ["", "Virtual wall of 5 N/mm (peak-to-peak of the true position over the last 0.5 s; lowest observed port energy):", ""]
    out += ["| plant | link delay | passivity control | oscillation p-p (mm) | min observed energy (mJ) |", "|---|---|---|---|---|"]
    for plant, delay, pc, p2p, emin in walls:
        out.append(f"| {plant} | {delay} | {pc} | {p2p:.3f} | {emin:.2f} |")
    out += ["", END]
    return "\n".join(out)


def write_section(doc: Path, section: str, begin: str = BEGIN, end: str = END) -> None:
    """``section`` is a rendered block, its markers included."""
    write_block(doc, begin, end, section.removeprefix(begin).removesuffix(end), "bench-host")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cinegen.teleop.bench")
    ap.add_argument("--seconds", type=float, default=2.0, help="virtual seconds per latency case")
    ap.add_argument("--robots", default="arm3,ur5,minidelta,workcell,workcell-ball,workcell-compiled,workcell-ball-compiled",
                    help="robots (arm3 = built-in 3R arm against a wall; workcell = the demo's PUMA with its obstacles "
                         "and settings, workcell-ball = the same pushed into its ball; else RAFF examples; "
                         "NAME-compiled: the same with the solver's tracking step and the proxy's constrained step in C++)")
    ap.add_argument("--solver-blocks", type=int, default=150,
                    help="blocks of 10 steps per robot in the compiled-vs-Python solver table (0: skip it)")
    ap.add_argument("--doc", default="docs/haptics.md")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    results = [measure_latency("baseline", None, args.seconds)]
    print(f"baseline: median {statistics.median(results[0].latency) * 1e3:.2f} ms", flush=True)
    for name in args.robots.split(","):
        base = name.removesuffix("-compiled")
        contact = base == "workcell-ball"
        session = _session_for("workcell" if contact else base)
        if base != name:
            session.robot_side.use_compiled()
        r = measure_latency(name, session, args.seconds, hand=_into_the_ball(session) if contact else None)
        results.append(r)
        print(f"{name}: median {r.q(r.latency, 50) * 1e3:.2f} ms p99 {r.q(r.latency, 99) * 1e3:.2f} ms, host {r.q(r.host, 50) * 1e6:.0f} us", flush=True)
    walls = wall_table(args.quick)
    import os
    import platform

    meta = f"{platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    section = render(results, walls, meta)
    write_section(Path(args.doc), section)
    print(section)
    if args.solver_blocks:
        from cinegen.raff.solver import bench_compiled

        rows = bench_compiled.table(args.solver_blocks)
        meta = f"{platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
        block = "\n".join([SOLVER_BEGIN, "", f"_Generated by `make bench-host` ({meta}); method: cinegen.raff.solver.bench_compiled._", "",
                            *bench_compiled.render(rows), "", SOLVER_END])
        write_section(Path(args.doc), block, SOLVER_BEGIN, SOLVER_END)
        print(block)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
