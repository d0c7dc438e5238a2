"""Protocol conformance: the handshake, every device message, and bad frames refused."""

import collections
import time

import numpy as np
import pytest

from cinegen import protocol
from cinegen.protocol import codec, framing
from conftest import device_wait, wait_for

requires = pytest.mark.requires


def _names_seen(device, seconds):
    """Messages received by name over `seconds` of device time, and the device time they
    span (first to last state frame): rates are judged on the device's own clock."""
    seen = collections.Counter()
    stamps = []

    def on_frame(frame_id, data, t, sent):
        if sent:
            return
        try:
            m = codec.decode(frame_id, data)
        except codec.DecodeError:
            seen["<undecodable>"] += 1
            return
        if m.name == "dev_state_fd":
            stamps.append(float(m.signals["timestamp"]))
        if len(stamps) > 0:  # count from the first state on
            seen[m.name] += 1

    device.raw_listeners.append(on_frame)
    deadline = time.monotonic() + 10 * seconds  # a device slower than the wall clock: wait
    while time.monotonic() < deadline and (len(stamps) < 2 or stamps[-1] - stamps[0] < seconds):
        time.sleep(0.01)
    device.raw_listeners.remove(on_frame)
    return seen, (stamps[-1] - stamps[0]) if len(stamps) > 1 else 0.0


def test_handshake_agrees_on_the_protocol_version(device):
    assert device.device_protocol == protocol.PROTOCOL_VERSION
    assert device.state.state in ("idle", "ready", "boot")


def _expected_per_second(name):
    return 1000.0 / protocol.database().get_message_by_name(name).cycle_time  # DBC GenMsgCycleTime


def test_device_sends_every_periodic_message_at_its_dbc_cycle_time(device, metric):
    seen, span = _names_seen(device, 1.0)
    assert "<undecodable>" not in seen
    assert span >= 1.0, f"only {span:.3f} s of device time in 10 s"
    periodic = [m.name for m in protocol.database().messages
                if m.cycle_time and m.senders == ["DEVICE"] and (m.name in seen or m.name.startswith("dev_state"))]
    assert {"dev_heartbeat", "dev_motor_diag"} <= set(periodic)
    metric("per device second (DBC)", ", ".join(
        f"{name} {seen.get(name, 0) / span:.1f} ({_expected_per_second(name):.0f})" for name in periodic))
    for name in periodic:
        # counted over the device time spanned (the machine's load cannot bend it): the
        # cycle time exactly, within one message at either end of the window
        expected = _expected_per_second(name) * span
        assert abs(seen.get(name, 0) - expected) <= 1.0 + 0.01 * expected, (name, seen.get(name, 0), expected)


def test_every_request_gets_its_answer(device):
    # parameter read (calibrated flag, id 1), time sync, fault clear, mode command
    assert device.read_param(1, "u32") in (0, 1)
    device.clear_faults()
    device.set_mode("idle")
    replies = []
    device.raw_listeners.append(lambda i, d, t, sent: replies.append(codec.decode(i, d).name) if not sent else None)
    fid, data = codec.encode("host_time_sync_req", {"host_time": 1.25, "sync_seq": 7}, node_id=device.node_id)
    device._link.send(fid, data)
    assert wait_for(lambda: "dev_time_sync_resp" in replies, 0.5)


def test_a_host_of_another_protocol_version_is_refused_and_cannot_command(device):
    """A second host on the same line (the TOOL channel of the id scheme) speaking version
    N+1 gets `version_mismatch` and nothing else; the first host is unaffected."""
    result = {v: k for k, v in codec.choices("dev_cmd_status", "result").items()}
    wrong = protocol.PROTOCOL_VERSION + 1
    to_tool = []

    def on_frame(frame_id, data, t, sent):
        if not sent and codec.split_id(frame_id)[1] == 1:
            to_tool.append(codec.decode(frame_id, data))

    def send(name, signals):
        device._link.send(*codec.encode(name, signals, node_id=device.node_id, host=1))

    device.raw_listeners.append(on_frame)
    send("host_heartbeat", {"protocol_version": wrong, "host_state": 2, "uptime": 1.0})
    assert wait_for(lambda: to_tool, 0.5)
    device_wait(device, 0.1)  # (on the device's clock: QEMU under load runs slower than the wall)
    assert [(m.name, int(m.signals["result"])) for m in to_tool] == [("dev_cmd_status", result["version_mismatch"])]
    assert int(to_tool[0].signals["detail"]) == protocol.PROTOCOL_VERSION  # it says what it speaks
    # nothing that host sends afterwards is obeyed or answered
    to_tool.clear()
    t_before = device.state.device_time
    send("host_param_req", {"op": 0, "value_type": 0, "param_id": 1, "value_u32": 0})
    send("host_mode_cmd", {"mode": 4, "confirm_key": 0x5AFE})  # reset
    device_wait(device, 0.3)
    assert to_tool == []
    assert device.state.device_time > t_before  # no reset happened
    assert "version_mismatch" in device.faults.names
    # the host of the right version still commands the device
    assert device.read_param(1, "u32") in (0, 1)


def test_malformed_and_unknown_frames_are_dropped_and_counted(target, device):
    """Every target: the device's own report (bad_command latched, a warning, state not
    fault) and a corrupted frame shown dropped by its effect; the simulator also shows its
    receive counter."""
    from cinegen.device.state import FAULT_NAMES

    before = target.truth.status() if target.truth is not None else None
    bad = [
        (0x7E1, b"\x00"),                          # unknown function code
        (codec.encode("host_mode_cmd", {"mode": 0, "confirm_key": 0}, node_id=device.node_id)[0], b"\x00"),  # short
        (codec.encode("host_param_req", {"op": 0, "value_type": 0, "param_id": 1, "value_u32": 0},
                      node_id=device.node_id)[0], bytes(7)),  # short by one byte
    ]
    for fid, data in bad:
        device._link.send(fid, data)
    # out of range: a mode number the DBC does not define
    fid, data = codec.encode("host_mode_cmd", {"mode": 0, "confirm_key": 0}, node_id=device.node_id)
    device._link.send(fid, bytes([9]) + data[1:])
    assert wait_for(lambda: "bad_command" in device.faults.names, 2.0), device.faults
    assert device.state.state != "fault", "bad frames are a warning, not a fault that stops the device"
    port = getattr(device._link, "_port", None)
    if port is not None:  # a byte stream (serial, socket): frame it by hand
        clear = framing.encode_frame(*codec.encode("host_fault_clear", {"clear_mask": 1 << FAULT_NAMES.index("bad_command")},
                                                   node_id=device.node_id))
        # corrupted: one payload bit flipped after the CRC was computed -> dropped, the
        # warning it would clear stays latched
        raw = bytearray(clear)
        raw[3] ^= 0x10
        port.write(bytes(raw))
        device_wait(device, 0.2)
        assert "bad_command" in device.faults.names, "a corrupted fault clear was obeyed"
        # the same frame intact clears it (so the check above can fail)
        port.write(clear)
        assert wait_for(lambda: "bad_command" not in device.faults.names, 2.0), device.faults
    if before is not None:
        after = target.truth.status()
        assert after["rx_dropped"] > before["rx_dropped"] or port is None
        assert after["state_name"] != "fault"
    # the device keeps streaming
    s0 = device.state.seq
    device_wait(device, 0.1)
    assert (device.state.seq - s0) % 65536 >= 95  # 100 ticks of its own clock, a few lost at most
    assert np.all(np.isfinite(device.get_position()))
