"""`make bench-teleop-net`, the contact rows of #19: a 10 N/mm obstacle at 0 / 50 / 200 ms
round trip with 1 % loss, model-mediated teleoperation against wrench feedback, same run.

Each run: the ball robot (cinegen.teleop.testing.BallRobot, a 10 mm ball on a Cartesian
arm; the simulated robot's contact law 10 N/mm) served by a robot endpoint in a process
of its own on loopback; a TCP relay of the lab (cinegen.teleop.net.lab, the kernel has no
netem) between it and the operator, half the round trip each way and 1 % of the
stream's chunks held back a 200 ms retransmission; the operator's session on the
simulated device (`sim:`, real-time clock) with the robot's face 5 mm ahead of the tool.
The simulated hand moves 10 mm toward the face in 1 s and holds there 2.5 s.

- wrench feedback: `device_contact` off; the hand feels the coupling spring between the
  target and the robot's measured tool, through the delayed loop (with the host's
  passivity controller);
- model-mediated: `device_contact` on; the robot's contact model (state/contact_model)
  is rendered by the device itself from its own position.

Figures, all from the simulator's ground truth: the platform's peak-to-peak motion along
the face's normal over the last 1.5 s of the hold (goal < 0.5 mm), and the operator-side
energy, the hand's work on the platform along the face's normal, sum of F_hand dx over
the device's states (as `make bench-contact` computes its port energy: negative is energy
the device put into the hand; goal: its minimum never below -5 mJ; the other axes carry
the hand's hold of the platform's gravity residual, not the contact); the hand's mean
push in the hold.

    python -m cinegen.teleop.net.bench_contact [--doc docs/teleop-network.md] [--quick]
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import numpy as np

from cinegen.teleop.net.bench import free_port, json_line, start_relay, table_main

BEGIN, END = "<!-- bench-teleop-net-contact:begin -->", "<!-- bench-teleop-net-contact:end -->"
RTTS = (0.0, 0.05, 0.2)  # s round trip
LOSS = 0.01
FACE = 0.015  # m ahead of the ball's centre at start: the tool meets the plane 5 mm ahead
APPROACH, RAMP, HOLD, TAIL = 0.010, 1.0, 2.5, 1.5  # m toward the face in RAMP s, then HOLD s; p-p over TAIL s
PP_GOAL, ENERGY_GOAL = 0.5e-3, -5e-3
ME = [sys.executable, "-m", "cinegen.teleop.net.bench_contact"]


def serve_main(endpoint: str) -> int:
    """The ball robot's endpoint (a process of its own) until stdin closes."""
    import coal
    import pinocchio as pin
    import zenoh

    from cinegen.teleop.net.server import RobotServer
    from cinegen.teleop.net.simrobot import SimulatedRobot
    from cinegen.teleop.net.zconfig import session_config
    from cinegen.teleop.testing import BallRobot, Obstacle

    wall = Obstacle("wall", pin.SE3(np.eye(3), np.array([FACE + 0.05, 0.0, 0.0])), coal.Box(0.1, 1.0, 1.0))
    session = zenoh.open(session_config(listen=[endpoint]))
    server = RobotServer(SimulatedRobot(BallRobot(), [wall], link=3), session, "ball", stale_after=0.5).start()
    print(json.dumps({"serving": endpoint}), flush=True)
    try:
        sys.stdin.read()
    finally:
        server.stop()
        session.close()
    return 0


class _Truth:
    """The platform's truth at every device state (the client's reader thread)."""

    def __init__(self, link):
        self.link, self.rows = link, []
        self._lock = threading.Lock()

    def __call__(self, _state) -> None:
        tr = self.link.device.truth()
        with self._lock:
            self.rows.append((tr.time, *tr.position, *tr.hand_force))

    def array(self) -> np.ndarray:
        with self._lock:
            return np.array(self.rows, dtype=float)


def run_one(mode: str, rtt: float, ramp: float = RAMP, hold: float = HOLD) -> dict:
    import zenoh

    from cinegen.device import Device
    from cinegen.haptics.mapping import MappingSettings
    from cinegen.sim.hand import Waypoints
    from cinegen.teleop import TeleopSession, TeleopSettings
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import session_config
    from cinegen.teleop.testing import BallRobot

    port = free_port()
    robot = subprocess.Popen([*ME, "serve", f"tcp/127.0.0.1:{port}"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True)
    relay = remote = dev = None
    try:
        json_line(robot)
        relay, via = start_relay("tcp", f"127.0.0.1:{port}", rtt / 2, loss=LOSS)
        connect = f"tcp/{via}"
        remote = RemoteRobot(zenoh.open(session_config(connect=[connect])), "ball", nq=3, own_session=True,
                             wall_stamps=True)
        if not remote.wait_for_state(30.0):
            raise RuntimeError("no state from the ball robot")
        dev = Device.open("sim:?transport=serial&hand=hold")
        link = dev._link
        dev.calibrate()
        _wait(link, 0.3)
        settings = TeleopSettings(mapping=MappingSettings(scale=1.0), link=3, actuator_load=False,
                                  device_contact=(mode == "model"), model_mediated=(mode == "model"))
        session = TeleopSession(BallRobot(), dev, settings=settings, robot_side=remote)
        truth = _Truth(link)
        centre = link.device.truth().position.copy()
        session.start()
        _wait(link, settings.force_ramp + 0.2)  # forces faded in, the start's transient over
        dev.add_listener(truth)
        t0 = link.device.time
        # the hand on the device's clock, updated every 1 ms by the simulator itself
        end = tuple(centre + np.array([APPROACH, 0.0, 0.0]))
        link.device.set_hand_trajectory(Waypoints.checked(((0.0, tuple(centre), (0.0, 0.0, 0.0)),
                                                           (ramp, end, (0.0, 0.0, 0.0)))), start=t0)
        _wait(link, ramp + hold)
        dev.remove_listener(truth)
        state = dev.device_state
        faults = list(dev.faults.names)
        session.stop()
        rows = truth.array()
    finally:
        if dev is not None:
            dev.close()
        if remote is not None:
            remote.close()
        for p in (relay, robot):
            if p is not None:
                p.stdin.close()
                p.wait(timeout=30)
    t, x, f = rows[:, 0] - t0, rows[:, 1:4], rows[:, 4:7]
    # the contact's port: the hand's work on the platform along the face's normal (x); the
    # other axes carry the hand's hold of the platform's gravity residual, not the contact
    work = np.concatenate(([0.0], np.cumsum(0.5 * (f[1:, 0] + f[:-1, 0]) * np.diff(x[:, 0]))))
    tail = t >= ramp + hold - TAIL
    return {"mode": mode, "rtt": rtt, "pp": float(np.ptp(x[tail, 0])) if tail.any() else float("nan"),
            "energy_min": float(work.min()), "push": float(np.mean(f[tail, 0])) if tail.any() else float("nan"),
            "samples": int(len(t)), "span": float(t[-1] - t[0]) if len(t) else 0.0, "state": state, "faults": faults, "trace": (t, x, f, work)}


def _wait(link, seconds: float) -> None:
    end = link.device.time + seconds
    while link.device.time < end:
        time.sleep(0.002)


def measure(quick: bool = False) -> list[dict]:
    ramp, hold = (RAMP, 1.6) if quick else (RAMP, HOLD)
    return [run_one(mode, rtt, ramp, hold) for rtt in RTTS for mode in ("wrench", "model")]


def render(rows: list[dict], meta: str) -> str:
    out = ["", f"_Generated by `make bench-teleop-net` ({meta})._", "",
           f"A 10 N/mm obstacle (the ball robot's face), the hand {APPROACH * 1e3:.0f} mm toward it in {RAMP:g} s, "
           f"then holding; {LOSS * 100:g} % of the relayed stream's chunks held back 200 ms (TCP's retransmission). "
           f"Peak-to-peak along the face's normal over the last {TAIL:g} s (goal < {PP_GOAL * 1e3:g} mm); "
           f"operator-side energy: the hand's work on the platform along the normal, its minimum over the run "
           f"(negative: energy the device gave the hand; goal ≥ {ENERGY_GOAL * 1e3:g} mJ). Peak-to-peak is all "
           "the motion in that window (a slow creep into a soft rendering counts). Ground truth of the "
           "simulated device.", "",
           "| round trip | rendering | peak-to-peak (mm) | energy min (mJ) | hand's push in the hold (N) | device at the end | goal met |",
           "| ---: | --- | ---: | ---: | ---: | --- | --- |"]
    names = {"wrench": "wrench feedback (baseline)", "model": "model-mediated (`--model-mediated`)"}
    for r in rows:
        met = "yes" if r["pp"] < PP_GOAL and r["energy_min"] >= ENERGY_GOAL and not r["faults"] else "no"
        end = r["state"] + (f" ({', '.join(r['faults'])})" if r["faults"] else "")
        out.append(f"| {r['rtt'] * 1e3:.0f} ms | {names[r['mode']]} | {r['pp'] * 1e3:.3f} | {r['energy_min'] * 1e3:.2f} | "
                   f"{r['push']:.2f} | {end} | {met} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["serve"]:
        return serve_main(argv[1])
    return table_main(argv, __doc__.splitlines()[0], measure, render, BEGIN, END, "a shorter hold (a smoke run)")


if __name__ == "__main__":
    sys.exit(main())
