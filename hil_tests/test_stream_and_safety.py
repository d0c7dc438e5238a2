"""The 1 kHz stream, the heartbeat timeout, the limits and each fault's reaction.

Every wait here is in device time (conftest.device_wait): the cases that hold a force
run on the simulator's virtual clock, where the wall clock means nothing."""

import os
import time

import numpy as np
import pytest

from conftest import device_wait, device_wait_for, require_prompt_link

requires = pytest.mark.requires
virtual_clock = pytest.mark.virtual_clock


def _armed(target, device, force=(0.0, 0.0, 0.0)):
    """Home, then enable forces once the operator has the handle in the workspace (the
    firmware refuses to enable outside it; the simulated hand lifts it there). Skipped,
    with the numbers, on a real-time link too slow to hold a force (require_prompt_link)."""
    from cinegen.device import DeviceError

    device.calibrate()
    require_prompt_link(target, device)
    t_end = device.state.device_time + 3.0
    while True:
        try:
            device.enable_forces()
            break
        except DeviceError:
            if device.state.device_time > t_end:
                raise
            device_wait(device, 0.05)
    device.set_force(list(force))
    assert device_wait_for(device, lambda: device.state.state == "forces_enabled", 0.5)


STATE_COLUMNS = ("seq", "device_time", "host_arrival", "wrench_seq", "applied_force_z", "state")


class RawStates:
    """Every state frame the link delivers while recording, as rows of STATE_COLUMNS: the
    client hands listeners only the newest state of a burst, so rate, loss and the
    device's timing are read from the raw frames."""

    def __init__(self, device):
        from cinegen.protocol import codec

        self._codec, self._device, self.rows = codec, device, []

    def _on_frame(self, frame_id, data, t, sent):
        if not sent:
            m = self._codec.decode(frame_id, data)
            if m.name == "dev_state_fd":
                s = m.signals
                self.rows.append((int(s["seq"]), float(s["timestamp"]), time.perf_counter(),
                                  int(s["wrench_seq"]), float(s["applied_force_z"]), int(s["state"])))

    def __enter__(self):
        self._device.raw_listeners.append(self._on_frame)
        return self

    def __exit__(self, *exc):
        self._device.raw_listeners.remove(self._on_frame)

    def array(self) -> np.ndarray:
        return np.array(self.rows, dtype=float).reshape(-1, len(STATE_COLUMNS))


def _skip_if_the_host_fell_silent(target, device, rows, timeout):
    """A force held in real time was dropped on a heartbeat timeout: judge by the device's
    own account. A new command seq in the state stream is the tick a command arrived; the
    host repeats its command every 10 ticks, so a timeout needs a gap of more than
    `timeout` between arrivals. With one, a host (or emulator) starved by the machine's
    load fell silent and the firmware was right: skip, with the numbers. Without one the
    firmware timed out on a live host: return, and the case fails."""
    if "heartbeat_timeout" not in device.faults.names or len(rows) < 2:
        return
    from cinegen.protocol import codec

    fault = {v: k for k, v in codec.choices("dev_state_fd", "state").items()}["fault"]
    t, wseq, state = rows[:, 1], rows[:, 3], rows[:, 5]
    upto = int(np.argmax(state == fault)) if np.any(state == fault) else len(rows) - 1
    arrivals = t[:upto + 1][np.r_[True, np.diff(wseq[:upto + 1]) != 0]]
    gap = float(np.max(np.diff(np.r_[arrivals, t[upto]])))
    if gap > timeout:
        pytest.skip(f"target {target.name}: no host command reached the device for {gap * 1e3:.0f} ms of its "
                    f"own time (> the {timeout * 1e3:.0f} ms heartbeat timeout) at load {os.getloadavg()[0]:.1f}: "
                    f"the host or the emulator was starved, the firmware rightly dropped the force")


def _raw_states(device, seconds):
    """`seconds` of the device's own time (c25: 2 s of wall time held only 62 states of a
    QEMU starved by real-time processes beside it)."""
    with RawStates(device) as rec:
        device_wait(device, seconds)
    return rec.array()


def test_state_stream_runs_at_1khz_of_device_time(device, metric):
    rows = _raw_states(device, 2.0)
    assert len(rows) > 100, "needs the one-frame state (CAN FD or serial)"
    gaps = np.diff(rows[:, 0]) % 65536
    dt_dev = np.diff(rows[:, 1])
    dt_host = np.diff(rows[:, 2])
    span_ms = (rows[-1, 1] - rows[0, 1]) / 1e-3
    metric("device period median", f"{np.median(dt_dev) * 1e3:.4f} ms")
    metric("ticks / device time", f"{int(np.sum(gaps))} in {span_ms:.1f} ms")
    metric("host arrival interval median / p99",
           f"{np.median(dt_host) * 1e3:.3f} / {np.percentile(dt_host, 99) * 1e3:.3f} ms")
    metric("lost states", f"{int(np.sum(gaps - 1))} of {int(np.sum(gaps))}")
    assert np.median(dt_dev) == pytest.approx(1e-3, rel=1e-3)
    # one sequence number per 1 ms tick over the whole window, against the device's
    # microsecond clock (a different timer): no tick is lost or merged
    assert np.sum(gaps) == pytest.approx(span_ms, abs=2)
    assert np.sum(gaps - 1) <= 0.01 * np.sum(gaps)  # < 1 % of the frames lost on loopback


@requires("physics")
@virtual_clock
def test_silent_host_ramps_the_force_to_zero_within_the_firmware_spec(target, device, metric):
    timeout = device.read_param(420)  # heartbeat_timeout, s
    ramp = device.read_param(421)     # ramp_time, s
    _armed(target, device, (0.0, 0.0, 0.0))
    with RawStates(device) as held_phase:
        device_wait(device, 0.2)
        assert device.state.applied_force is not None, "needs the FD/serial state (applied force)"
        gravity = device.state.applied_force[2]  # the firmware's gravity compensation
        device.set_force([0.0, 0.0, 2.0])
        device_wait(device, 0.2)
    held = gravity + 2.0
    _skip_if_the_host_fell_silent(target, device, held_phase.array(), timeout)
    assert device.state.applied_force[2] == pytest.approx(held, abs=0.05), (device.state.state, device.faults.names)
    with RawStates(device) as rec:
        device_wait(device, 0.05)
        # the host goes silent: no held-force repeats, no heartbeats; one last command,
        # sent after both stopped, is then the last frame the device hears
        device.repeat_held = False
        device._send_heartbeat = lambda now: None
        device_wait(device, 0.005)  # a repeat or heartbeat the reader had begun is sent by now
        last_seq = device.set_force([0.0, 0.0, 2.0])
        device_wait(device, 0.3)
    rows = rec.array()
    wseq, fz, t_dev = rows[:, 3], rows[:, 4], rows[:, 1]
    assert wseq[-1] == last_seq, "the last command reached the device"
    # a host starved between its last repeat and its last command (c21: load 7) is silent
    # for longer than the timeout before it: the device's account up to that command's
    # arrival shows the gap, and the firmware was right to drop the force then
    _skip_if_the_host_fell_silent(target, device, rows[:int(np.argmax(wseq == last_seq)) + 1], timeout)
    # the device's own account: its first state echoing that command is the tick that
    # received it, the origin of its timeout
    t = t_dev - t_dev[np.argmax(wseq == last_seq)]
    after = t >= 0
    t, fz = t[after], fz[after]
    t_zero = t[np.argmax(np.abs(fz) < 1e-3)]
    metric("force zero after the last host frame",
           f"{t_zero * 1e3:.1f} ms (timeout {timeout * 1e3:.0f} ms + ramp {ramp * 1e3:.0f} ms)")
    assert np.all(np.abs(fz[t <= timeout] - held) < 0.05), "full force until the timeout"
    # the tick after the timeout starts the ramp; one more tick of scheduling jitter
    assert timeout < t_zero <= timeout + ramp + 2e-3 + 1e-6
    ramping = fz[(t > timeout) & (t <= t_zero)]
    assert np.all(np.diff(ramping) <= 1e-3), "the ramp is monotone"
    assert np.all(np.abs(fz[t > t_zero]) < 1e-3)
    assert "heartbeat_timeout" in device.faults.names
    from cinegen.protocol import codec

    assert codec.choices("dev_state_fd", "state")[int(rows[-1, 5])] == "fault"


@requires("physics")
@virtual_clock
def test_an_over_limit_force_command_is_clipped_to_the_force_limit(target, device):
    limit = device.read_param(402)  # force_limit, N
    timeout = device.read_param(420)  # heartbeat_timeout, s
    _armed(target, device, (0.0, 0.0, 0.0))
    with RawStates(device) as held_phase:
        device.set_force([0.0, 0.0, 30.0])
        # 50 ticks at the limit: the hand holding the handle yields to 10 N; held 0.3 s, it
        # let the platform out of the workspace on QEMU (workspace_limit fault, observed
        # since the RE 30 drive came in)
        device_wait(device, 0.05)
    _skip_if_the_host_fell_silent(target, device, held_phase.array(), timeout)
    applied = device.state.applied_force
    assert np.linalg.norm(applied) <= limit + 1e-3
    assert applied[2] == pytest.approx(limit, rel=0.02), (device.state.state, device.faults.names)
    if target.truth is not None:
        peak = target.truth.request(op="status")["status"]
        tr = target.truth.truth()
        assert np.all(np.abs(tr["current"]) <= device.read_param(230) * 1.05)
        assert peak["state_name"] in ("forces_enabled", "fault")


@requires("faults", "truth")
@virtual_clock
@pytest.mark.parametrize("fault, params, expected, cause_goes", [
    ("encoder_glitch", {"motor": 1, "counts": 4000}, "encoder_implausible", True),
    ("supply_sag", {"voltage": 8.0}, "supply_undervoltage", True),
    # a drifted sensor stays drifted: the fault cannot be cleared until it is fixed
    ("current_offset_drift", {"motor": 0, "rate": 80.0}, "overcurrent", False),
    ("host_silence", {}, "heartbeat_timeout", True),
])
def test_each_fault_is_reported_over_the_bus_and_removes_the_force(target, device, fault, params, expected,
                                                                   cause_goes):
    _armed(target, device, (0.0, 0.0, 2.0))
    device_wait(device, 0.2)
    t_inject = device.state.device_time
    target.truth.inject(fault, **params)
    assert device_wait_for(device, lambda: expected in device.faults.names, 2.0), device.faults
    assert device_wait_for(device, lambda: device.state.state == "fault", 0.5)
    device_wait(device, 0.05)
    if fault == "current_offset_drift":
        # the winding model catches the drift before the reading reaches the overcurrent
        # threshold; let it drift to twice that, so the cause is present when cleared
        threshold = device.read_param(303) * device.read_param(230)  # factor x current_peak, A
        device_wait(device, max(0.0, t_inject + 2 * threshold / params["rate"] - device.state.device_time))
    tr = target.truth.truth()
    assert np.abs(tr["current"]).max() < 0.01  # ground truth: the motors carry no current
    # latched: still reported after the cause is gone, until cleared by command
    target.truth.inject("clear")
    device_wait(device, 0.1)
    assert expected in device.faults.names
    try:
        device.clear_faults()
    except Exception:  # noqa: BLE001 - refused while a cause is present; checked below
        pass
    device_wait(device, 0.1)
    assert (expected not in device.faults.names) == cause_goes
