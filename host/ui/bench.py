"""`make bench-ui`: scene update rate while the solver and the force loop run at 1 kHz.

One run, four configurations on the same robot, each with a headless Chromium connected
(so every scene update is really serialised and sent over the websocket):

  A  scene only (baseline: the 1 kHz loops off)
  B0 UI tracking loop at 1 kHz (project solver toward a gizmo moving on a circle) on a
     thread of the web server's process, normal priority: the loop baseline
  Bn the same loop in its own process (`loop_process`), normal priority
  B  the same loop in its own process, SCHED_FIFO (what `cinegen ui` runs)
  C  teleop session at 1 kHz on its own thread (`TeleopSession.start()`: mapping + solver
     + reaction forces + passivity, no device; the hand moves on a circle), the scene fed
     from its snapshots (the `make demo` path): the pacing baseline (sleep, and restart
     the schedule whenever a tick is late)
  Cp the same teleop body paced by `runtime.PacedLoop` (absolute deadlines)
  D  B and Cp together (two 1 kHz loops + the scene)
  Dp D with both real-time threads on the machine's last core (`cpu`)
  Dn D at normal priority (no real-time thread)
  E  `make demo` as shipped (`cinegen.demo.Demo`): `cinegen sim` in its own process, the
     teleop loop on the device's 1 kHz state stream, the UI's loops process (SCHED_FIFO),
     the hand gizmo moved on a circle through the gizmo's callback; also the largest
     silence between the host's frames (the firmware drops forces after 50 ms)
  Ep E with the loops process on the machine's last core

Measured per configuration over a window after a warm-up: the scene loop's rate and
busy time (server), websocket frames the page received per second (client), the page's
render rate (requestAnimationFrame), each 1 kHz loop's achieved rate and step cost, and
the CPU each part used (server process, loops process, Chromium's processes).
Writes a Markdown table between the bench markers of docs/ui.md.
"""

from __future__ import annotations

import argparse
import math
from collections import deque
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from cinegen.docblock import write_block

REPO = Path(__file__).resolve().parents[2]
# a small page: SwiftShader renders on the CPU the 1 kHz loops need (no GPU here)
VIEWPORT = {"width": 480, "height": 360}
BEGIN, END = "<!-- bench-ui:begin -->", "<!-- bench-ui:end -->"


class _Circle(threading.Thread):
    """Calls fn(offset) at `rate` Hz with a point on a circle of `radius` (m)."""

    def __init__(self, fn, radius: float, rate: float = 100.0, period: float = 2.0):
        super().__init__(daemon=True)
        self.fn, self.radius, self.rate, self.period = fn, radius, rate, period
        self.stop_evt = threading.Event()

    def run(self) -> None:
        t0 = time.monotonic()
        while not self.stop_evt.wait(1.0 / self.rate):
            a = 2 * math.pi * (time.monotonic() - t0) / self.period
            self.fn(self.radius * np.array([math.cos(a) - 1.0, math.sin(a), 0.0]))


def _session(app):
    from cinegen.teleop.session import TeleopSession, TeleopSettings

    # contacts off: see docs/ui.md (the proxy's cost is the teleop part's to report)
    session = TeleopSession(app.robot.source, None, settings=TeleopSettings(contacts=False))
    session.tick_cost = deque(maxlen=20000)
    session.tick_start = deque(maxlen=20000)
    tick = session.tick

    def timed_tick(*args, **kwargs):  # the whole 1 kHz body: mapping, solver, forces, passivity
        t = time.perf_counter()
        out = tick(*args, **kwargs)
        session.tick_cost.append(time.perf_counter() - t)
        session.tick_start.append(t)
        return out

    session.tick = timed_tick
    return session


def _open_counted_page(b, app):
    """A page on the app's server and a counter of the websocket frames it receives:
    (page, viser client, [count]). Playwright delivers the page's events only while this
    thread is inside a Playwright call: read the count after one (e.g. `_rendered`)."""
    from cinegen.ui.browser import open_page

    frames = [0]

    def count_frames(page) -> None:
        page.on("websocket", lambda ws: ws.on("framereceived", lambda _p: frames.__setitem__(0, frames[0] + 1)))

    page, client = open_page(b, app, setup=count_frames, viewport=VIEWPORT)
    return page, client, frames


def _count_renders(page) -> None:
    """Count the page's requestAnimationFrame callbacks from now on."""
    page.evaluate("() => { window.__n = 0; const f = () => { window.__n++; requestAnimationFrame(f); }; requestAnimationFrame(f); }")


def _rendered(page) -> int:
    return page.evaluate("() => window.__n")


def _chromium_pids() -> list[int]:
    from cinegen.procstat import command_name, descendants

    return [pid for pid in descendants(os.getpid()) if "chrom" in command_name(pid)]


def run_demo(b, config: str, seconds: float, realtime: int | None = None) -> dict:
    """Configurations E / Ep: the demo's processes, the page connected, the hand moving."""
    from cinegen import raff
    from cinegen.demo import Demo
    from cinegen.procstat import CpuMeter
    from cinegen.ui.browser import free_port

    cpu = (os.cpu_count() or 1) - 1 if config == "Ep" else None
    demo = Demo(raff.example("workcell"), port=free_port(), realtime=realtime, realtime_cpu=cpu)
    driver = page = None
    try:
        demo.start()
        session, app = demo.session, demo.app
        page, _client, frames = _open_counted_page(b, app)
        hand0 = demo.bridge.hand_position.copy()
        driver = _Circle(lambda d: demo.bridge._on_hand(pin.SE3(np.eye(3), hand0 + d)), radius=0.01)
        driver.start()
        time.sleep(1.5)
        app.scene_meter.clear()
        app.clear_runner_stats()
        dropped0 = app.runner_stats()["dropped"]
        pids = {"loops": app.loop_host.process.pid if app.loop_host else None, "sim": demo._sim_proc.pid,
                "teleop": session._worker.process.pid}
        meter = CpuMeter({"server": lambda: [os.getpid()], "loops": lambda: [pids["loops"]] if pids["loops"] else [],
                          "browser": _chromium_pids, "sim": lambda: [pids["sim"]],
                          "teleop": lambda: [pids["teleop"]]}).start()
        _count_renders(page)
        f0, t0 = frames[0], time.monotonic()
        session.clear_stats()
        faults0 = demo.status()["faults"]
        time.sleep(seconds)
        dt = time.monotonic() - t0
        raf = _rendered(page) / dt  # (also delivers the page's queued websocket events)
        out = {"config": config, "scene": app.scene_meter.summary(), "client_hz": (frames[0] - f0) / dt,
               "raf_hz": raf, "cpu": meter.percent()}
        stats = app.runner_stats()
        out["ui_loop"] = {**stats, "dropped": stats["dropped"] - dropped0}
        out["ui_sched"] = stats["scheduling"]
        status = demo.status()
        loop = status["loop"]
        out["teleop_hz"] = loop["rate_hz"]
        out["teleop_period_ms"] = (loop["period_p99_ms"], loop["period_max_ms"])
        out["teleop_tick_us"] = (loop["busy_median_us"], loop["busy_p99_us"])
        out["teleop_loop"] = None
        out["teleop_sched"] = status["scheduling"]
        out["host_gap_ms"] = 1e3 * status["stats"]["send_gap_max_s"]
        out["faults"] = [f for f in status["faults"] if f not in faults0]
        out["device_state"] = status["device_state"]
        return out
    finally:
        if driver is not None:
            driver.stop_evt.set()
        if page is not None:
            page.close()  # an open page of a stopped server keeps reconnecting (and rendering)
        demo.stop()


def run_config(b, path: Path, link: str, config: str, seconds: float, realtime: int | None = None) -> dict:
    from cinegen.procstat import CpuMeter
    from cinegen.teleop.session import HandSample
    from cinegen.ui.runtime import PacedLoop

    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port, set_camera
    from cinegen.ui.teleop_bridge import TeleopBridge

    in_process = config == "B0"
    if config in ("B0", "Bn", "Dn"):
        realtime = None
    cpu = (os.cpu_count() or 1) - 1 if config == "Dp" else None
    app = UiApp(path, UiOptions(port=free_port(), watch=False, realtime=realtime, realtime_cpu=cpu,
                                loop_process=not in_process)).start()
    session = bridge = paced = page = None
    drivers: list[_Circle] = []
    try:
        page, client, frames = _open_counted_page(b, app)
        time.sleep(1.0)
        pts = np.array([p[0] for p in app.state()["poses"].values()])
        centre, extent = pts.mean(axis=0), float(np.ptp(pts, axis=0).max())
        set_camera(client, centre + 1.3 * extent * np.array([1.0, -1.0, 0.75]), centre, settle=0.5)
        if config in ("A",):
            # the same moving robot, no 1 kHz loop: q fed directly on a joint-space circle
            from cinegen.ui.twin import TeleopFrame

            app.loop.pause(True)
            q0 = app.robot.q0.copy()
            drivers.append(_Circle(lambda d: app.feed(TeleopFrame(time.monotonic(), q0 + 0.3 * d[0] + 0.2 * d[1])),
                                   radius=1.0))
        both = config in ("D", "Dp", "Dn")
        if config in ("B0", "Bn", "B") or both:
            app.select_link(link)
            start = app.scene.link_poses(app.loop.snapshot().q)[link]
            drivers.append(_Circle(lambda d: app.move_gizmo(pin.SE3(start.rotation, start.translation + d)),
                                   radius=0.05 * extent))
        if config in ("C", "Cp") or both:
            session = _session(app)
            bridge = TeleopBridge(app, session).start()
            if both:
                app.loop.pause(False)  # both 1 kHz loops at once
            hand0 = bridge.hand_position.copy()
            drivers.append(_Circle(lambda d: bridge._on_hand(pin.SE3(np.eye(3), hand0 + d)), radius=0.02))
            if config == "C":
                session.start()  # the session's own thread
            else:
                paced = PacedLoop(lambda: session.tick(HandSample(bridge.hand_position.copy())), 1e-3,
                                  "bench-teleop-1kHz", realtime=realtime, cpu=cpu).start()
        for d in drivers:
            d.start()
        time.sleep(1.5)  # warm-up
        app.scene_meter.clear()
        app.loop.meter.clear()
        app.clear_runner_stats()
        if paced is not None:
            paced.meter.clear()
        dropped0 = (app.runner_stats()["dropped"], paced.dropped if paced else 0)
        loops_pid = app.loop_host.process.pid if app.loop_host is not None else None
        cpu_meter = CpuMeter({"server": lambda: [os.getpid()], "loops": lambda: [loops_pid] if loops_pid else [],
                              "browser": _chromium_pids}).start()
        f0, t0 = frames[0], time.monotonic()
        tele0 = session.snapshot() if session else None
        _count_renders(page)
        if session is not None:
            session.tick_cost.clear()
            session.tick_start.clear()
        time.sleep(seconds)
        dt = time.monotonic() - t0
        raf = _rendered(page) / dt
        client_hz = (frames[0] - f0) / dt
        out = {"config": config, "scene": app.scene_meter.summary(), "client_hz": client_hz, "raf_hz": raf,
               "cpu": cpu_meter.percent()}
        out["ui_loop"] = app.loop.meter.summary() if config in ("B0", "Bn", "B") or both else None
        if out["ui_loop"] is not None:
            stats = app.runner_stats()
            out["ui_loop"]["dropped"] = stats["dropped"] - dropped0[0]
            out["ui_sched"] = stats["scheduling"]
        if session is not None:
            tele1 = session.snapshot()
            out["teleop_hz"] = (tele1.ticks - tele0.ticks) / (tele1.t - tele0.t)
            out["teleop_loop"] = paced.meter.summary() if paced is not None else None
            if paced is not None:
                out["teleop_loop"]["dropped"] = paced.dropped - dropped0[1]
                out["teleop_sched"] = paced.scheduling
            cost = np.asarray(session.tick_cost) * 1e6
            out["teleop_tick_us"] = (float(np.median(cost)), float(np.percentile(cost, 99))) if cost.size else (np.nan, np.nan)
            per = np.diff(np.asarray(session.tick_start)) * 1e3
            out["teleop_period_ms"] = (float(np.percentile(per, 99)), float(per.max())) if per.size else (np.nan, np.nan)
        return out
    finally:
        for d in drivers:
            d.stop_evt.set()
        if page is not None:
            page.close()  # an open page of a stopped server keeps reconnecting (and rendering)
        if paced is not None:
            paced.stop()
        if session is not None:
            session.stop()
        if bridge is not None:
            bridge.stop()
        app.stop()


def step_costs(path: Path, link: str, n: int = 2000) -> dict:
    """Cost of one 1 kHz body run back to back on this thread (no server, no browser):
    the capacity the loops have when they get a core."""
    from cinegen.teleop.session import HandSample
    from cinegen.ui.runtime import KinematicsLoop
    from cinegen.ui.source import RobotSource

    robot = RobotSource(path).load()
    loop = KinematicsLoop(robot)
    data = robot.model.createData()
    fid = robot.link(link).frame_id
    pin.framesForwardKinematics(robot.model, data, robot.q0)
    start = pin.SE3(data.oMf[fid])
    ui = []
    for k in range(n):
        a = 2 * math.pi * k / n
        loop.set_target(link, pin.SE3(start.rotation, start.translation + 0.02 * np.array([math.cos(a) - 1, math.sin(a), 0])))
        t = time.perf_counter()
        loop.step_once()
        ui.append(time.perf_counter() - t)

    class _App:  # what _session needs
        pass

    fake = _App()
    fake.robot = robot
    session = _session(fake)
    hand = np.array([0.0, 0.0, -0.17])
    for k in range(n):
        a = 2 * math.pi * k / n
        session.tick(HandSample(hand + 0.02 * np.array([math.cos(a) - 1, math.sin(a), 0])))
    tele = np.asarray(session.tick_cost)
    ui = np.asarray(ui)
    return {"ui": (1e6 * np.median(ui), 1e6 * np.percentile(ui, 99)),
            "teleop": (1e6 * np.median(tele), 1e6 * np.percentile(tele, 99))}


NAMES = {"A": "A scene only (baseline)",
         "B0": "B0 + UI solver 1 kHz, thread of the server process (loop baseline)",
         "Bn": "Bn + UI solver 1 kHz, own process, normal priority",
         "B": "B + UI solver 1 kHz, own process, SCHED_FIFO (default)",
         "C": "C + teleop 1 kHz, the session's own thread (pacing baseline)",
         "Cp": "Cp + teleop 1 kHz, PacedLoop thread (SCHED_FIFO) in the server process",
         "D": "D B and Cp together",
         "Dp": "Dp D, both real-time threads on the last core",
         "Dn": "Dn D at normal priority",
         "E": "E `make demo` as shipped (work cell; sim process, device-driven teleop)",
         "Ep": "Ep E, the loops process on the last core"}


def _loop_cells(rate_hz: float, m: dict | None, p99: float, pmax: float) -> str:
    late = f"{m['late_p99_us'] / 1e3:.2f}" if m else "–"
    dropped = f"{m['dropped']}" if m else "–"
    return f"{rate_hz:.1f} | {p99:.2f} / {pmax:.1f} | {late} | {dropped}"


def _cpu_cells(cpu: dict) -> str:
    loops = f"{cpu['loops']:.0f}" if cpu["loops"] else "–"
    more = f" (+ teleop {cpu['teleop']:.0f}, sim {cpu['sim']:.0f})" if "sim" in cpu else ""
    return f"{cpu['server']:.0f} / {loops} / {cpu['browser']:.0f}{more}"


def table(robot: str, rows: list[dict]) -> str:
    base = next((r for r in rows if r["config"] == "A"), rows[0])["scene"]["rate_hz"]
    out = [f"Robot: `{robot}`", "",
           "| configuration | scene Hz (server) | scene/baseline | scene frame busy median / p99 ms | ws frames/s at the page | page render Hz "
           "| UI solver Hz (mean) | UI period p99 / max ms | UI start late p99 ms | UI dropped | UI step median / p99 µs "
           "| teleop Hz (mean) | teleop period p99 / max ms | teleop start late p99 ms | teleop dropped | teleop tick median / p99 µs "
           "| CPU % server / loops process / browser |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s = r["scene"]
        ui = r.get("ui_loop")
        ui_cells = (_loop_cells(ui["rate_hz"], ui, ui["period_p99_ms"], ui["period_max_ms"])
                    + f" | {ui['busy_median_us']:.0f} / {ui['busy_p99_us']:.0f}") if ui else "– | – | – | – | –"
        if "teleop_hz" in r:
            tl = r.get("teleop_loop")
            p99, pmax = r["teleop_period_ms"]
            tele_cells = (_loop_cells(r["teleop_hz"], tl, p99, pmax)
                          + f" | {r['teleop_tick_us'][0]:.0f} / {r['teleop_tick_us'][1]:.0f}")
        else:
            tele_cells = "– | – | – | – | –"
        out.append(
            f"| {NAMES[r['config']]} | {s['rate_hz']:.1f} | {s['rate_hz'] / base:.2f} | "
            f"{s['busy_median_us'] / 1e3:.2f} / {s['busy_p99_us'] / 1e3:.2f} | {r['client_hz']:.0f} | {r['raf_hz']:.0f} | "
            f"{ui_cells} | {tele_cells} | {_cpu_cells(r['cpu'])} |")
    return "\n".join(out)


def write_doc(text: str, doc: Path) -> None:
    write_block(doc, BEGIN, END, f"\n{text}\n", "bench-ui")


def main(argv=None) -> int:
    from cinegen.ui.browser import browser, chromium_missing_reason

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", type=Path, default=REPO / "raff" / "examples" / "manipulator_5dof.raff")
    ap.add_argument("--link", default="link5")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "ui.md")
    ap.add_argument("--realtime", type=int, default=10,
                    help="SCHED_FIFO priority of the 1 kHz loops, as `cinegen ui` uses by default (-1: normal)")
    ap.add_argument("--configs", default="A,B0,Bn,B,C,Cp,D,Dp,Dn,E,Ep", help="which configurations to run (comma-separated)")
    ap.add_argument("--switch-interval", type=float, default=5e-4,
                    help="Python thread switch interval, s (as `cinegen ui` sets it; CPython default 5e-3)")
    args = ap.parse_args(argv)
    sys.setswitchinterval(args.switch_interval)
    reason = chromium_missing_reason()
    if reason:
        print(f"bench-ui: skipped: {reason}", file=sys.stderr)
        return 0
    rows = []
    load = os.getloadavg()[0]
    with browser() as b:
        for config in args.configs.split(","):
            rt = None if args.realtime < 0 else args.realtime
            run = run_demo(b, config, args.seconds, rt) if config.startswith("E") else \
                run_config(b, args.robot, args.link, config, args.seconds, rt)
            rows.append(run)
            print(rows[-1], flush=True)
    cost = step_costs(args.robot, args.link)
    print(cost, flush=True)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    text = (f"Measured {stamp} by `make bench-ui` ({args.seconds:.0f} s window per configuration, "
            f"after 1.5 s warm-up; headless Chromium (SwiftShader, {VIEWPORT['width']}x{VIEWPORT['height']}) "
            f"connected throughout; {os.cpu_count()} CPU cores, load average {load:.1f} at the start "
            f"(other jobs share the machine); Python switch interval {args.switch_interval * 1e3:.1f} ms).\n\n"
            + table(args.robot.name, rows)
            + "\n\nScheduling the loops got: " + "; ".join(
                f"{r['config']}: " + ", ".join(f"{k.split('_')[0]} {r[k]}" for k in ("ui_sched", "teleop_sched") if k in r)
                for r in rows if "ui_sched" in r or "teleop_sched" in r) + "."
            + "".join(f"\n\n{r['config']} (`make demo`, the hand moving on a 1 cm circle): the largest silence "
                      f"between the host's frames {r['host_gap_ms']:.1f} ms (the firmware's heartbeat timeout is "
                      f"50 ms), new faults: {', '.join(r['faults']) or 'none'}, device state at the end "
                      f"{r['device_state']}." for r in rows if "host_gap_ms" in r)
            + "\n\nCapacity: one 1 kHz body run back to back on one thread (no server, no browser), "
            f"2000 ticks along a 2 cm circle: UI tracking step median {cost['ui'][0]:.0f} µs, p99 {cost['ui'][1]:.0f} µs; "
            f"teleop tick (mapping + solver + forces + passivity) median {cost['teleop'][0]:.0f} µs, "
            f"p99 {cost['teleop'][1]:.0f} µs (the period is 1000 µs; p99 includes the other jobs' preemption).")
    print(text)
    write_doc(text, args.doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
