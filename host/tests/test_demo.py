"""`cinegen demo`: the teleop loop on the work cell's PUMA and the web interface, driven
through the same hand callback as the browser gizmo.

Two cases. The physics (stillness, the ball contact felt by the simulated hand, forces
off at the stop) runs the simulator in this process on its virtual clock: device time
advances only while the host reads the link, so a host the machine's load starves for
100 ms stalls the device with it, and no wall-clock bound can fail on load. `make demo`
itself (the simulator in its own process, paced to the wall clock) is the second case:
processes, web server and the clean stop; a heartbeat timeout is accepted there only when
the host measurably fell silent for longer than the firmware's timeout, and said so.

Ground truth is the simulator's (the force the simulated hand exerts on the handle, the
motor currents) and an independent coal distance query on the robot's original link
meshes (the contact proxy works on their convex hulls)."""

from __future__ import annotations

import itertools
import socket
import time
import urllib.request
import warnings

import numpy as np
import pinocchio as pin
import pytest

from cinegen import raff

# a hang guard, not a bound: on the virtual clock the wall time is what CPU the machine
# gives (both cases 38-45 s at load 8-11; the first over 120 s at load 22 on 2 cores)
pytestmark = [pytest.mark.timeout(400), pytest.mark.needs_sim, pytest.mark.timing]

BALL_CENTRE = np.array([0.450, 0.350, -0.150])  # raff/examples/workcell.raff: ball r = 80 mm
BALL_RADIUS = 0.080
VIRTUAL_SIM = "sim:demo-test-{}?clock=virtual&transport=serial&hand=hold"
_names = itertools.count()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _robot_ball_distance(robot, q) -> float:
    """Smallest coal distance between the robot's link meshes (not convexified) and the ball."""
    import coal

    gm = robot.geometry_model()
    ball = pin.GeometryObject("ball", 0, 0, pin.SE3(np.eye(3), BALL_CENTRE), coal.Sphere(BALL_RADIUS))
    ib = gm.addGeometryObject(ball)
    for i in range(len(gm.geometryObjects) - 1):
        gm.addCollisionPair(pin.CollisionPair(i, ib))
    gd = pin.GeometryData(gm)
    model = robot.model
    data = model.createData()
    pin.computeDistances(model, data, gm, gd, q)
    return min(r.min_distance for r in gd.distanceResults)


def _start_demo(device_url: str):
    from cinegen.demo import Demo

    d = Demo(raff.example("workcell"), port=_free_port(), device_url=device_url)
    d.start()
    return d


def _watch(demo, seconds: float, every: float = 0.05):
    """Samples every `every` s of device time for `seconds` of it: (snapshot, device
    state, active faults, true hand force)."""
    out = []
    t = demo.device.next_state(2.0).device_time
    t_end = t + seconds
    while t < t_end:
        t_next = t + every
        while t < t_next:
            t = demo.device.next_state(2.0).device_time
        snap = demo.session.snapshot()
        out.append((snap, demo.device.device_state, demo.device.faults.active, demo.hand_force()))
    return out


def _count_send_gaps(demo) -> list:
    """Wall-clock times of the host's frames (a starved host shows as a gap here)."""
    sent = []
    link, send = demo.device._link, demo.device._link.send

    def timed(*a, **k):
        sent.append(time.perf_counter())
        return send(*a, **k)

    link.send = timed
    return sent


def _largest_gap(sent) -> float:
    return float(np.max(np.diff(sent))) if len(sent) > 1 else float("nan")


def _why(demo, sent) -> str:
    return (f"faults {demo.device.faults.names}, largest gap between host frames {_largest_gap(sent) * 1e3:.1f} ms, "
            f"{demo.device.stats.summary()}")


@pytest.fixture
def virtual_demo():
    d = _start_demo(VIRTUAL_SIM.format(next(_names)))
    yield d
    d.stop()


def test_demo_holds_still_then_renders_the_ball_contact_felt_by_the_simulated_hand(virtual_demo):
    demo = virtual_demo
    robot = demo.world.robots[demo.robot_id]
    sent = _count_send_gaps(demo)
    # 1. the hand held still for 3 s: no force, no fault, a well-conditioned start
    rest = _watch(demo, 3.0)
    states = {s for _, s, _, _ in rest}
    assert states == {"forces_enabled"}, _why(demo, sent)
    assert all(a == 0 for _, _, a, _ in rest), [demo.device.faults.names]
    f_rest = max(float(np.linalg.norm(s.device_force)) for s, _, _, _ in rest)
    assert f_rest < 0.5, f"force at rest {f_rest:.3f} N"
    assert min(s.sigma_min for s, _, _, _ in rest) > 0.05
    # 2. move the hand (the gizmo's callback) so that the tool goes into the ball
    snap = demo.session.snapshot()
    tool0 = snap.tool.translation.copy()
    hand0 = demo.bridge.hand_position.copy()
    scale = demo.settings.mapping.scale
    to_ball = BALL_CENTRE - tool0
    direction = to_ball / np.linalg.norm(to_ball)
    travel = (np.linalg.norm(to_ball) - BALL_RADIUS + 0.03) / scale  # 30 mm (tool side) past the surface
    steps = 100
    contact = []
    for k in range(1, steps + 1):
        demo.bridge._on_hand(pin.SE3(np.eye(3), hand0 + direction * travel * k / steps))
        contact += _watch(demo, 0.02, every=0.02)
    contact += _watch(demo, 1.5)  # hold there
    assert {s for _, s, _, _ in contact} == {"forces_enabled"}, _why(demo, sent)
    assert all(a == 0 for _, _, a, _ in contact), demo.device.faults.names
    # the robot never enters the ball (original meshes, independent coal query)
    dmin = min(_robot_ball_distance(robot, s.q) for s, _, _, _ in contact[::5])
    assert dmin >= 0.0, f"robot penetrates the ball by {-dmin * 1e3:.2f} mm"
    # settled in contact: the device pushes the hand away from the ball, and the
    # simulated hand feels the commanded force (static balance on the handle)
    last = contact[-25:]
    assert all(len(s.contacts) > 0 for s, _, _, _ in last)
    f_dev = np.mean([s.device_force for s, _, _, _ in last], axis=0)
    f_hand = np.mean([h for _, _, _, h in last], axis=0)
    tool = last[-1][0].tool.translation
    outward = (tool - BALL_CENTRE) / np.linalg.norm(tool - BALL_CENTRE)
    assert np.linalg.norm(f_dev) > 1.0, f_dev
    assert float(f_dev @ outward) > 0.7 * np.linalg.norm(f_dev), (f_dev, outward)
    err = np.linalg.norm(f_hand + f_dev)
    print(f"rest |F| max {f_rest:.3f} N; contact F_dev {np.round(f_dev, 3)} N, hand {np.round(f_hand, 3)} N, "
          f"|F_hand + F_dev| {err:.3f} N; min distance {dmin * 1e3:.2f} mm")
    assert err < 0.25 * np.linalg.norm(f_dev) + 0.3, (f_hand, f_dev)
    # 3. stop (the session's part of Demo.stop: forces off first): the device leaves
    # forces_enabled and, in ground truth, the motors carry no current
    demo.session.stop()
    _watch(demo, 0.3)
    assert demo.device.device_state != "forces_enabled"
    assert np.abs(np.asarray(demo.sim.truth().current)).max() < 0.01


def test_make_demo_serves_the_page_holds_the_device_and_stops_every_process_cleanly(record_property):
    """`make demo` as shipped: `cinegen sim` in its own process, real time, the teleop loop
    in a process of its own (no interpreter shared with the web server)."""
    demo = _start_demo("sim-process")
    try:
        procs = {"sim": demo._sim_proc, "teleop": demo.session._worker.process,
                 "ui loops": demo.app.loop_host.process}
        port = demo.app.port
        timeout = demo.session.read_param(420)  # heartbeat_timeout, s
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as page:
            assert page.status == 200
        assert demo.status()["device_state"] == "forces_enabled", demo.status()  # start enabled forces
        rest = []
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:
            time.sleep(0.05)
            rest.append((demo.status()["device_state"], float(np.linalg.norm(demo.session.snapshot().device_force))))
        status = demo.status()
        gap = status["stats"]["send_gap_max_s"]  # measured by the device client, in the teleop process
        record_property("largest_host_gap_ms", round(gap * 1e3, 1))  # in the JUnit report
        if "heartbeat_timeout" in status["faults"]:
            # the firmware dropped the forces: right only if the host really fell silent
            assert gap > 0.8 * timeout, f"heartbeat timeout without a host silence: {status}"
            warnings.warn(f"make demo: the teleop process fell silent for {gap * 1e3:.0f} ms (> the "
                          f"{timeout * 1e3:.0f} ms heartbeat timeout); the firmware dropped the forces, as specified")
        else:
            assert {s for s, _ in rest} == {"forces_enabled"}, status
            assert max(f for _, f in rest) < 0.5, rest
        # Ctrl-C's path: forces off, then the ports; in ground truth no motor current
        demo.session.stop()
        assert demo.session.final_status["device_state"] != "forces_enabled", demo.session.final_status
        time.sleep(0.3)
        assert np.abs(np.asarray(demo.sim.truth()["current"])).max() < 0.01
    finally:
        demo.stop()
    for name, proc in procs.items():
        assert proc.poll() is not None, f"the {name} process still runs after the demo stopped"
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=1.0).close()


def test_ctrl_c_at_the_terminal_turns_the_forces_off_and_leaves_no_process_behind():
    """`make demo`, then Ctrl-C: the terminal sends SIGINT to the foreground process group."""
    import os
    import signal
    import subprocess
    import sys

    from cinegen.procstat import descendants

    # Python's own SIGINT handler even where this test runs with SIGINT ignored (a
    # background job), in a process group of its own, as a shell's foreground job
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            f"from cinegen.cli import main; sys.exit(main(['demo', '--port', '{_free_port()}']))")
    proc = subprocess.Popen([sys.executable, "-c", code], process_group=0, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if "open http://" in line:
                break
        assert proc.poll() is None, "".join(lines)
        children = descendants(proc.pid)
        assert len(children) >= 3, children  # the simulator, the teleop process, the UI's loops
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = "".join(lines) + out
    assert proc.returncode == 0, text
    assert "forces off, device closed, server stopped" in text and "could not disable forces" not in text, text
    assert "Traceback" not in text, text
    time.sleep(0.5)
    alive = [pid for pid in children if os.path.exists(f"/proc/{pid}") and
             open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not alive, f"still running after Ctrl-C: {alive}"
