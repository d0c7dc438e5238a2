"""`make bench-teleop-net`, the free-motion tracking row of #19: the robot's tool against
the commanded pose at 0.2 m/s, 0 and 50 ms round trip, without loss and with 1 % loss.

Each run: `cinegen robot` on the workcell example (the puma, its obstacles in place; the
path keeps more than 9 cm from them; `--state-rate 250 --stale-after 0.5`, as the round
trip rows) in a process of its own on loopback; the lab's TCP
relay (cinegen.teleop.net.lab, the kernel has no netem) between it and the operator,
half the round trip each way and, with loss, 1 % of the stream's chunks held back a
200 ms retransmission, as the contact rows; the operator here: a RemoteRobot and a 1 kHz
loop (cinegen.pacing.PacedLoop, SCHED_FIFO 10 when allowed, as the probe's) that sends
the tool round a circle of RADIUS in the vertical y-z plane through its start, the speed
ramped from 0 to SPEED over RAMP s, then held, the pose a function of the operator's clock.

Every state message the operator takes is kept (the RemoteRobot's tap, decoded after
the run; when a stall releases more of a key at once than its ring holds, 16, the older
ones are gone before the loop takes them: fewer states in the loss rows). Two figures over the moving part (the states acknowledging commands sent after
SETTLE s: the start-up excluded):

- tracking error, the goal's figure (p99 and max <= 2 mm): each state's tool position
  against the pose of the command it acknowledges (`state.command_seq`), both of the
  robot's instant (its own samples, no wall-clock bound): what the robot does with what
  it got;
- the error against the operator's newest command at the state's arrival, for
  information: it adds the path covered in the round trip (speed x (the delay both ways
  + the robot's tick and publication)), which the operator sees and no controller removes.

    python -m cinegen.teleop.net.bench_tracking [--doc docs/teleop-network.md] [--quick]
"""

from __future__ import annotations

import sys
import threading
import time

import numpy as np

from cinegen.teleop.net.bench import free_port, robot_argv, start_relay, start_robot, table_main

BEGIN, END = "<!-- bench-teleop-net-tracking:begin -->", "<!-- bench-teleop-net-tracking:end -->"
RUNS = ((0.0, 0.0), (0.05, 0.0), (0.0, 0.01), (0.05, 0.01))  # (s round trip, loss)
LOSS = 0.01
SPEED, RADIUS = 0.2, 0.03  # m/s tangential, m
RAMP, SETTLE, DURATION = 0.5, 1.0, 5.0  # s: speed ramp, start-up excluded, commands sent
GOAL = 2e-3  # m, the tracking error's p99 and max
ROBOT = "puma"


def path_offset(t: float, speed: float = SPEED, radius: float = RADIUS, ramp: float = RAMP) -> np.ndarray:
    """The tool's offset from its start at time t (s) of the path: a circle in the y-z plane
    through the start, its arc length s(t) with the speed ramped linearly over `ramp`."""
    t = max(0.0, t)
    s = speed * t * t / (2 * ramp) if t < ramp else speed * (ramp / 2 + t - ramp)
    phi = s / radius
    return np.array([0.0, radius * (np.cos(phi) - 1.0), radius * np.sin(phi)])


def errors(states, sent: dict[int, tuple[float, np.ndarray]], settle: float = SETTLE) -> dict:
    """The two figures from the states (robot t, ack, tool xyz, newest seq sent at its
    arrival) and the commands sent (seq -> (operator time, xyz)): only states acknowledging
    a command sent at or after `settle` count."""
    own, seen = [], []
    for _t, ack, tool, newest in states:
        if ack not in sent or sent[ack][0] < settle or newest not in sent:
            continue
        own.append(float(np.linalg.norm(tool - sent[ack][1])))
        seen.append(float(np.linalg.norm(tool - sent[newest][1])))
    return {"n": len(own), "own": _stats(own), "seen": _stats(seen)}


def _stats(xs) -> dict:
    a = np.asarray(xs, dtype=float)
    if a.size == 0:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


def run_one(rtt: float, loss: float = LOSS, duration: float = DURATION) -> dict:
    import zenoh

    from cinegen.pacing import PacedLoop
    from cinegen.teleop.net import wire
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import session_config
    from cinegen.teleop.robot_side import RobotCommand

    port = free_port()
    robot = start_robot(robot_argv(f"tcp/127.0.0.1:{port}"))
    relay = rr = None
    keys = wire.Keys(ROBOT)
    got: list[tuple[str, bytes, int]] = []  # (key, payload, newest seq sent at its arrival)
    k = [0]
    lock = threading.Lock()

    def tap(key, data, _t):
        if key in (keys.state_joints, keys.state_tool, keys.state_status):
            got.append((key, data, k[0]))

    try:
        relay, via = start_relay("tcp", f"127.0.0.1:{port}", rtt / 2, loss=loss)
        connect = f"tcp/{via}"
        rr = RemoteRobot(zenoh.open(session_config(connect=[connect])), ROBOT, own_session=True, tap=tap)
        if not rr.wait_for_state(60.0):
            raise RuntimeError("no state from the robot endpoint")
        start = rr.state().tool.copy()
        sent: dict[int, tuple[float, np.ndarray]] = {}
        t0 = [None]

        def tick():
            now = time.monotonic()
            if t0[0] is None:
                t0[0] = now
            t = now - t0[0]
            p = start.copy()
            p[:3] += path_offset(t)
            with lock:
                k[0] += 1
                sent[k[0]] = (t, p[:3].copy())
            rr.command(RobotCommand(seq=k[0], t=time.time(), pose=p))
            rr.state()  # takes what arrived (the tap sees every message)

        loop = PacedLoop(tick, period=1e-3, name="tracking", realtime=10).start()
        time.sleep(duration)
        loop.stop()
        rep = rr.status
        values = dict(rep.values) if rep is not None else {}
        rr.close()
        rr = None
    finally:
        if rr is not None:
            rr.close()
        if relay is not None:
            relay.stdin.close()
            relay.wait(timeout=30)
        robot.terminate()
        robot.communicate(timeout=30)
    tools, acks, statuses = {}, {}, []
    for key, data, newest in got:
        if key == keys.state_tool:
            t, _n, pose = wire.decode_tool(data)
            tools[t] = (pose[:3], newest)
        elif key == keys.state_joints:
            t, ack, *_ = wire.decode_joints(data)
            acks[t] = ack
        else:
            statuses.append(wire.decode_status(data))
    # a state: the tool pose and the joints' ack of one instant (the robot's stamp)
    states = [(t, acks[t], tools[t][0], tools[t][1]) for t in sorted(tools) if t in acks]
    moving = [st for st in statuses if st.ack in sent and sent[st.ack][0] >= SETTLE]
    holding = sum(1 for st in moving if st.status.value == "holding")
    return {"rtt": rtt, "loss": loss, **errors(states, sent), "commands": k[0], "received": values.get("received"),
            "applied": values.get("applied"), "holds": values.get("holds"), "holding": holding,
            "statuses": len(moving), "loop": loop.scheduling}


def measure(quick: bool = False) -> list[dict]:
    return [run_one(rtt, loss, 2.5 if quick else DURATION) for rtt, loss in RUNS]


def _mm(x: float) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x * 1e3:.2f}"


def met(row: dict) -> bool:
    own = row["own"]
    return bool(row["n"] > 0 and own["p99"] <= GOAL and own["max"] <= GOAL)


def render(rows: list[dict], meta: str) -> str:
    out = ["", f"_Generated by `make bench-teleop-net` ({meta})._", "",
           f"The puma's tool round a {RADIUS * 1e3:.0f} mm circle at {SPEED:g} m/s in free space, commanded at "
           "1 kHz through the lab's TCP relay (half the round trip each way; with loss, that share of the "
           "relayed stream's chunks held back 200 ms, TCP's retransmission); the states acknowledging the "
           f"commands sent after the first {SETTLE:g} s. Tracking error (the goal's figure): each state's tool "
           "against the pose of the command it acknowledges, both of the robot's instant; goal: p99 and max "
           f"≤ {GOAL * 1e3:g} mm. Against the newest command sent when the state arrived: for information, it "
           "adds the path covered in the round trip (speed × delay). Holds for silence: the robot's count "
           "(a stall of the command stream past its 50 ms timeout: it stops, then catches up with the newest "
           "command, the stall's path ahead).", "",
           "| round trip | loss | states | tracking error p50 / p99 / max (mm) "
           "| vs newest command at arrival p50 / p99 (mm) | statuses holding | holds for silence "
           "| commands sent / received / applied | goal met |",
           "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in rows:
        o, s = r["own"], r["seen"]
        out.append(f"| {r['rtt'] * 1e3:.0f} ms | {r['loss'] * 100:g} % | {r['n']} | "
                   f"{_mm(o['p50'])} / {_mm(o['p99'])} / {_mm(o['max'])} | {_mm(s['p50'])} / {_mm(s['p99'])} | "
                   f"{r['holding']} of {r['statuses']} | {r['holds']} | "
                   f"{r['commands']} / {r['received']} / {r['applied']} | {'yes' if met(r) else 'no'} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    return table_main(argv, __doc__.splitlines()[0], measure, render, BEGIN, END, "shorter runs (a smoke run)")


if __name__ == "__main__":
    sys.exit(main())
