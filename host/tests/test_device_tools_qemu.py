"""#22's device tools against the QEMU image as a user types them: one `make qemu`
(hil_tests/serve_qemu.py, the bootloader and the application in qemu-system-arm on a
loopback TCP port), then `cinegen device find`, `device info` without a URL, `monitor`, `param get|set|dump|restore|reset`,
`calibrate --steps offsets` and `log replay` on its URL. (`device info` on it:
test_qemu_serve.py; `flash`: test_flash_qemu.py and hil_tests; `log decode` reads a file
and needs no device: test_device_tools_cli.py.)"""

from __future__ import annotations

import json
import os
import struct
import sys
from pathlib import Path

import pytest
from cinegen_cli import cinegen, one_clear_line

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "hil_tests"))
from serve_qemu import served  # noqa: E402
from targets import qemu_missing_reason  # noqa: E402

pytestmark = pytest.mark.skipif(qemu_missing_reason() is not None, reason=str(qemu_missing_reason()))
TABLE = {p["name"]: p for p in json.loads((ROOT / "firmware" / "core" / "cg_params.json").read_text())["parameters"]}


@pytest.fixture(scope="module")
def qemu(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("qemu")
    env = dict(os.environ, XDG_RUNTIME_DIR=str(tmp / "run"), XDG_STATE_HOME=str(tmp / "state"), PYTHONUNBUFFERED="1")
    try:
        with served(tmp / "board", env=env) as board:
            yield {"url": board["url"], "tmp": tmp, "env": env}
    except RuntimeError as exc:
        pytest.fail(f"make qemu did not come up: {exc}")


def test_device_find_lists_the_served_qemu_image_and_info_opens_it(qemu):
    r = cinegen(qemu, "device", "find", "--json")
    found = [json.loads(x) for x in r.stdout.splitlines()]
    assert {"url": qemu["url"], "kind": "qemu"}.items() <= found[0].items(), r.stdout + r.stderr
    r = cinegen(qemu, "device", "info", "--json")  # no --device: the first one found
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["url"] == qemu["url"] and info["parameters"] == len(TABLE)


def test_monitor_once_shows_the_qemu_image_streaming(qemu):
    r = cinegen(qemu, "monitor", "--device", qemu["url"], "--once")
    assert r.returncode == 0, r.stderr
    assert "stream" in r.stdout and "delta_1" in r.stdout


def test_param_set_get_by_name_at_the_table_limits(qemu):
    url = qemu["url"]
    top = TABLE["moving_mass"]["max"]
    r = cinegen(qemu, "param", "set", f"moving_mass={top:g}", "--device", url)
    assert r.returncode == 0 and f"moving_mass = {top:g} kg" in r.stdout, r.stderr
    assert f"outside 0 .. {top:g} kg" in one_clear_line(cinegen(qemu, "param", "set", f"moving_mass={top + 1e-4:g}", "--device", url))
    assert cinegen(qemu, "param", "get", "moving_mass", "--device", url).stdout.strip() == f"moving_mass = {top:g} kg"


def test_param_dump_and_restore_round_trip(qemu):
    url, tmp = qemu["url"], qemu["tmp"]
    assert cinegen(qemu, "param", "set", "forearm=0.21", "--device", url).returncode == 0
    r = cinegen(qemu, "param", "dump", "q.json", "--device", url)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp / "q.json").read_text())
    assert doc["params"]["forearm"]["value"] == pytest.approx(0.21) and len(doc["params"]) == len(TABLE)
    assert cinegen(qemu, "param", "set", "forearm=0.2", "--device", url).returncode == 0
    r = cinegen(qemu, "param", "restore", "q.json", "--device", url)
    assert r.returncode == 0, r.stderr
    assert "forearm = 0.209999993 m" in cinegen(qemu, "param", "get", "forearm", "--device", url).stdout


def test_calibrate_offsets_on_the_qemu_image(qemu):
    r = cinegen(qemu, "calibrate", "--device", qemu["url"], "--steps", "offsets", "--report", "rep")
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("[1/1] offsets ...") and "offsets    PASS" in r.stdout
    rep = json.loads((qemu["tmp"] / "rep" / "calibration.json").read_text())
    assert [s["name"] for s in rep["steps"]] == ["offsets"]


def test_log_replay_delivers_the_logged_host_frames(qemu):
    """A .blf with one host parameter write among heartbeats: after the replay the QEMU
    image holds the logged value (the frames reached it, in order, as logged)."""
    import can

    from cinegen.protocol import PROTOCOL_VERSION, codec

    value = 0.123
    msgs = []
    for k in range(10):
        fid, data = codec.encode("host_heartbeat", {"protocol_version": PROTOCOL_VERSION, "host_state": "streaming",
                                                    "uptime": 0.1 * k}, node_id=1)
        msgs.append(can.Message(timestamp=0.1 * k, arbitration_id=fid, data=data, is_extended_id=fid > 0x7FF))
    fid, data = codec.encode("host_param_req", {"op": "write", "value_type": "f32", "param_id": TABLE["moving_mass"]["id"],
                                                "value_f32": value}, node_id=1)
    msgs.insert(5, can.Message(timestamp=0.45, arbitration_id=fid, data=data, is_extended_id=fid > 0x7FF))
    path = qemu["tmp"] / "replay.blf"
    with can.Logger(str(path)) as log:
        for m in msgs:
            log.on_message_received(m)
    r = cinegen(qemu, "log", "replay", str(path), "--device", qemu["url"])
    assert r.returncode == 0 and r.stdout.startswith(f"replayed {len(msgs)} host frames"), r.stdout + r.stderr
    got = cinegen(qemu, "param", "get", "moving_mass", "--device", qemu["url"]).stdout.strip()
    assert got == f"moving_mass = {struct.unpack('<f', struct.pack('<f', value))[0]:.9g} kg"


def test_the_qemu_image_homes_in_its_dock_and_refuses_it_once_lifted_out(qemu):
    import time

    from cinegen.device import Device
    from cinegen.device.client import DeviceError

    with Device.open(qemu["url"], handshake_timeout=5.0) as dev:
        if dev.device_state == "idle":
            dev.calibrate(timeout=10.0)  # powered on in its dock: accepted
        assert dev.device_state == "ready"
        # the plant has left its dock (it does once homed): 1 s of the device's own clock, which
        # a loaded machine runs slower than the wall's (QEMU is starved with the rest)
        t0, wall_end = dev.state.device_time, time.monotonic() + 60.0
        while dev.state.device_time - t0 < 1.0 and time.monotonic() < wall_end:
            dev.wait_state(0.1, after=dev.state)
        assert dev.state.device_time - t0 >= 1.0, "the device's clock did not advance"
        with pytest.raises(DeviceError, match="not in its calibration dock; put it in the dock"):
            dev.calibrate(timeout=5.0)
        assert dev.device_state == "ready"


# last: it uncalibrates the board
def test_param_reset_loads_the_table_defaults(qemu):
    url = qemu["url"]
    assert "--yes" in one_clear_line(cinegen(qemu, "param", "reset", "--device", url))
    r = cinegen(qemu, "param", "reset", "--device", url, "--yes")
    assert r.returncode == 0 and "NOT calibrated" in r.stdout, r.stderr
    assert cinegen(qemu, "param", "dump", "d.json", "--device", url).returncode == 0
    dumped = json.loads((qemu["tmp"] / "d.json").read_text())["params"]
    differ = [n for n, p in TABLE.items() if n in dumped and dumped[n]["value"] != pytest.approx(p["default"], rel=1e-6)]
    assert not differ, differ
    assert json.loads(cinegen(qemu, "device", "info", "--device", url, "--json").stdout)["calibrated"] is False
