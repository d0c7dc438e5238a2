"""The device tools as a user types them, against one `cinegen sim` (with its bootloader)
in another process: monitor without --active, flash, calibrate with progress and Ctrl-C,
param by name, device find/info, bus logs, URL errors, and the Python API's
Device.open() / joint angles / move_to against the simulator's ground truth."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cinegen_cli import cinegen, one_clear_line

from cinegen.sim import _native

try:
    _native.load()
    from cinegen.flashing.simboot import load_boot_lib

    load_boot_lib()
    HAVE, WHY = True, ""
except _native.SimUnavailable as exc:  # pragma: no cover
    HAVE, WHY = False, str(exc)

pytestmark = pytest.mark.skipif(not HAVE, reason=f"simulator not built: {WHY}")
ROOT = Path(__file__).resolve().parents[2]


def _env(tmp: Path) -> dict:
    return dict(os.environ, XDG_RUNTIME_DIR=str(tmp / "run"), XDG_STATE_HOME=str(tmp / "state"),
                PYTHONUNBUFFERED="1", CINEGEN_BUILD_DIR=str(_native.build_dir().resolve()))


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    proc = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "sim", "--json", "--no-pty"], cwd=tmp,
                            env=_env(tmp), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    ep = json.loads(proc.stdout.readline())
    yield {"tmp": tmp, "url": ep["serial_socket"], "truth": ep["truth"], "env": _env(tmp)}
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=30)


# --- 1. monitor: first, while no host has driven the device yet (it streams for a while
# after one leaves)
def test_monitor_listen_only_says_what_to_do(sim):
    line = one_clear_line(cinegen(sim, "monitor", "--device", sim["url"], "--once", "--listen-only"))
    assert "no other host drives it" in line and "actively" in line


# --- 7. device URLs ---------------------------------------------------------------------------
@pytest.mark.parametrize("url, says", [
    ("socket://127.0.0.1", "has no port"),
    ("socket://localhost:99999", "port 99999 outside 1..65535"),
    ("socket://127.0.0.1:65536", "port 65536 outside 1..65535"),
    ("socket://127.0.0.1:0", "port 0 outside 1..65535"),
    ("socket://127.0.0.1:x", "not a number"),
])
def test_a_bad_socket_url_is_one_clear_line(sim, url, says):
    assert says in one_clear_line(cinegen(sim, "monitor", "--device", url, "--once"))


def test_the_port_limits_themselves_are_accepted():
    from cinegen.protocol.links import check_socket_url

    assert check_socket_url("socket://127.0.0.1:1") == ("127.0.0.1", 1)
    assert check_socket_url("socket://[::1]:65535") == ("::1", 65535)


def test_socketcan_without_socketcan_says_so(sim):
    import socket

    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        pytest.skip("this machine has SocketCAN")
    except OSError:
        pass
    line = one_clear_line(cinegen(sim, "monitor", "--device", "can:socketcan:can0", "--once"))
    assert "no SocketCAN" in line and "Errno" not in line


# --- 1. monitor ---------------------------------------------------------------------------------
def test_monitor_without_active_works_on_an_undriven_sim(sim):
    r = cinegen(sim, "monitor", "--device", sim["url"], "--once")
    assert r.returncode == 0, r.stderr
    assert "no other host drives" in r.stderr and "(active)" in r.stdout
    assert "stream" in r.stdout and "delta_1" in r.stdout


# --- 9. device find / info, param by name ------------------------------------------------------
def test_device_find_and_info_name_the_running_sim(sim):
    r = cinegen(sim, "device", "find", "--json")
    found = [json.loads(x) for x in r.stdout.splitlines()]
    assert {"url": sim["url"], "kind": "simulator"}.items() <= found[0].items()
    r = cinegen(sim, "device", "info", "--json")  # no --device: the first one found
    info = json.loads(r.stdout)
    table = json.loads((ROOT / "firmware" / "core" / "cg_params.json").read_text())["parameters"]
    from cinegen.protocol import PROTOCOL_VERSION

    assert info["url"] == sim["url"] and info["protocol_version"] == int(PROTOCOL_VERSION)
    assert info["parameters"] == len(table) and info["served_by"].startswith("cinegen sim")


def test_param_set_checks_the_table_range_at_its_limits(sim):
    url = sim["url"]
    r = cinegen(sim, "param", "set", "moving_mass=2", "--device", url)  # the table's max: accepted
    assert r.returncode == 0 and "moving_mass = 2 kg" in r.stdout, r.stderr
    line = one_clear_line(cinegen(sim, "param", "set", "moving_mass=2.0001", "--device", url))
    assert "outside 0 .. 2 kg" in line
    r = cinegen(sim, "param", "get", "moving_mass", "--device", url)
    assert r.stdout.strip() == "moving_mass = 2 kg"  # the refused value changed nothing
    assert "did you mean forearm" in one_clear_line(cinegen(sim, "param", "get", "forarm", "--device", url))


def test_param_dump_restore_and_a_dump_of_another_firmware_is_refused(sim):
    url, tmp = sim["url"], sim["tmp"]
    assert cinegen(sim, "param", "set", "forearm=0.21", "--device", url).returncode == 0
    r = cinegen(sim, "param", "dump", "p.json", "--device", url)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp / "p.json").read_text())
    assert doc["format"] == "cinegen-params/1" and doc["params"]["forearm"]["value"] == pytest.approx(0.21)
    assert cinegen(sim, "param", "set", "forearm=0.2", "--device", url).returncode == 0
    r = cinegen(sim, "param", "restore", "p.json", "--device", url)
    assert r.returncode == 0, r.stderr
    assert "forearm = 0.209999993 m" in cinegen(sim, "param", "get", "forearm", "--device", url).stdout
    doc["table_fingerprint"] = "0" * 16
    doc["params"]["forearm"]["value"] = 0.3
    (tmp / "other.json").write_text(json.dumps(doc))
    assert "another parameter table" in one_clear_line(cinegen(sim, "param", "restore", "other.json", "--device", url))
    assert "forearm = 0.209999993 m" in cinegen(sim, "param", "get", "forearm", "--device", url).stdout
    assert cinegen(sim, "param", "set", "forearm=0.2", "--device", url).returncode == 0


# --- 2. calibrate over socket:// ----------------------------------------------------------------
def test_calibrate_offsets_over_the_socket_prints_as_it_goes(sim):
    proc = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "calibrate", "--device", sim["url"],
                             "--steps", "offsets", "--report", "rep"], cwd=sim["tmp"], env=sim["env"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = proc.stdout.readline()
    t_first = time.monotonic()
    out, err = proc.communicate(timeout=300)
    t_end = time.monotonic()
    assert first.startswith("[1/1] offsets ...")
    assert t_end - t_first > 4.0  # the step averages at least 2 x 2 s of currents: its line came first
    assert proc.returncode == 0, err
    assert "offsets    PASS" in out and (sim["tmp"] / "rep" / "calibration.html").exists()


def test_calibrate_needs_a_jig_only_for_the_steps_that_do(sim):
    line = one_clear_line(cinegen(sim, "calibrate", "--device", "socket://127.0.0.1:9", "--steps", "geometry"))
    assert "nothing listens" in line  # the device is opened first; a jig is asked for only then
    jig = json.loads((ROOT / "host" / "calibration" / "jig-plate.json").read_text())
    from cinegen.calibration.procedure import JIG_POSES

    assert np.allclose(jig["poses"], JIG_POSES)


def test_ctrl_c_in_calibration_says_what_it_left(sim):
    proc = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "calibrate", "--device", sim["url"],
                             "--steps", "offsets", "--report", "partial"], cwd=sim["tmp"], env=sim["env"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().startswith("[1/1] offsets ...")
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (out, err)
    assert "interrupted in step offsets" in err and "`calibrated` flag is 0" in err and "Traceback" not in err
    assert json.loads((sim["tmp"] / "partial" / "calibration.json").read_text())["interrupted_in"] == "offsets"
    # what it says is true: the device refuses forces until a calibration completes
    r = cinegen(sim, "param", "get", "calibrated", "--device", sim["url"])
    assert r.stdout.strip() == "calibrated = 0"
    assert cinegen(sim, "param", "set", "calibrated=1", "--device", sim["url"]).returncode == 0


# --- 3. the Python API (before the log replay: a replayed homing command re-zeroes the
# encoders wherever the platform is, as on a real device) ---------------------------------------------------------------------------
def _settled(dev, seconds=10.0):
    t_end = time.monotonic() + seconds
    while np.linalg.norm(dev.state.velocity) > 1e-3 and time.monotonic() < t_end:
        time.sleep(0.05)  # the hand lifts the platform out of its dock after homing: let it settle


def test_device_open_homes_in_the_dock_and_joint_angles_match_the_truth(sim, monkeypatch):
    from cinegen.device import Device
    from cinegen.sim.truth_server import TruthClient

    monkeypatch.setenv("XDG_RUNTIME_DIR", sim["env"]["XDG_RUNTIME_DIR"])
    tc = TruthClient(sim["truth"])
    try:
        with Device.open() as dev:
            assert dev.url == sim["url"]
            tc.dock()  # the handle back in its dock (earlier tests left it lifted, maybe homed elsewhere)
            assert np.allclose(tc.truth()["joint"], 0.0, atol=1e-9)  # seated at the dock pose
            dev.calibrate(timeout=20.0)  # homing: the position is known from here on
            _settled(dev)
            tc.set_hand_target([0.03, 0.02, -0.16])  # well away from the dock: a wrong zero would show
            time.sleep(0.5)
            _settled(dev)
            q = dev.get_joint_angles()
            truth = np.array(tc.truth()["joint"])
            assert np.max(np.abs(truth[:3])) > 0.1
            assert q.shape == (6,)
            assert np.allclose(q[:3], truth[:3], atol=2e-3)  # encoder resolution + one tick of motion
            assert dev.identity()["protocol_version"] == dev.protocol_version
    finally:
        tc.close()


def _homed_in_the_dock(dev, tc) -> None:
    """Home the device (docking the handle first) unless an earlier test left it ready."""
    if dev.device_state != "ready":
        tc.dock()
        dev.calibrate(timeout=20.0)


def test_homing_away_from_the_dock_is_refused_and_the_zero_is_kept(sim, monkeypatch):
    from cinegen.device import Device
    from cinegen.device.client import DeviceError
    from cinegen.sim.truth_server import TruthClient

    monkeypatch.setenv("XDG_RUNTIME_DIR", sim["env"]["XDG_RUNTIME_DIR"])
    tc = TruthClient(sim["truth"])
    try:
        with Device.open() as dev:
            _homed_in_the_dock(dev, tc)
            tc.set_hand_target([0.03, 0.02, -0.16])  # the hand holds the handle well away from the dock
            time.sleep(0.5)
            _settled(dev)
            assert not tc.request(op="stats")["stats"]["docked"]
            with pytest.raises(DeviceError, match="not in its calibration dock; put it in the dock"):
                dev.calibrate(timeout=5.0)
            time.sleep(0.5)  # longer than a homing's 0.2 s: had it homed here, the zero would be off
            assert dev.device_state == "ready"
            q, truth = dev.get_joint_angles(), np.array(tc.truth()["joint"])
            assert np.max(np.abs(truth[:3])) > 0.1 and np.allclose(q[:3], truth[:3], atol=2e-3)
    finally:
        tc.close()


def test_move_to_and_hold_reach_the_target_by_the_simulators_truth(sim, monkeypatch):
    """drdMoveToPos / drdHold counterparts: with the operator's hand off the handle, the
    device's own forces take the platform to the target and keep it there (ground truth)."""
    from cinegen.device import Device
    from cinegen.sim.truth_server import TruthClient

    monkeypatch.setenv("XDG_RUNTIME_DIR", sim["env"]["XDG_RUNTIME_DIR"])
    table = {p["name"]: p for p in json.loads((ROOT / "firmware" / "core" / "cg_params.json").read_text())["parameters"]}
    tc = TruthClient(sim["truth"])
    try:
        with Device.open() as dev:
            _homed_in_the_dock(dev, tc)
            _settled(dev)
            mass = table["moving_mass"]["default"]  # earlier tests left the table's maximum in RAM
            dev.set_effector_mass(mass)
            assert dev.read_param(400) == pytest.approx(mass)
            start = np.array(tc.truth()["position"])
            dev.enable_forces(timeout=5.0)
            tc.request(op="release_hand")  # the hand lets go: only the device holds the platform
            try:
                target = start + np.array([0.015, -0.01, 0.01])
                reached = dev.move_to(target, tolerance=3e-3, timeout=5.0)
                truth = np.array(tc.truth()["position"])
                assert np.linalg.norm(truth - target) < 3.2e-3 and np.linalg.norm(truth - start) > 0.015
                assert np.linalg.norm(reached - truth) < 0.5e-3  # what it reports is where it is
                time.sleep(1.0)  # hold: still there a second later
                assert np.linalg.norm(np.array(tc.truth()["position"]) - target) < 3.2e-3
            finally:
                dev.release()
                tc.set_hand_target(start.tolist())  # the hand back on the handle before the forces go
                time.sleep(0.3)
                dev.disable_forces()
    finally:
        tc.close()


def test_device_clear_acknowledges_a_heartbeat_loss_and_names_a_fault_whose_cause_remains(sim, monkeypatch):
    from cinegen.device import Device, DeviceError
    from cinegen.sim.truth_server import TruthClient

    monkeypatch.setenv("XDG_RUNTIME_DIR", sim["env"]["XDG_RUNTIME_DIR"])
    tc = TruthClient(sim["truth"])
    try:
        with Device.open(sim["url"]) as dev:
            dev.wait_state(1.0)
            time.sleep(0.3)  # its fault report comes every 100 ms while a fault is set
            if dev.device_state != "ready" or "not_calibrated" in dev.faults.names:  # (a flash or reset before)
                tc.dock()
                dev.calibrate(timeout=20.0)
            tc.set_hand_target([0.0, 0.0, -0.16])
            _settled(dev)
            dev.enable_forces(timeout=5.0)
            tc.inject("host_silence", on=1)  # everything the host sends is lost: the heartbeat times out
            dev.wait_device_state("fault", timeout=2.0)
            tc.inject("host_silence", on=0)
            with pytest.raises(DeviceError, match=r"cinegen device clear --device " + sim["url"]):
                dev.enable_forces(timeout=0.5)  # refused, and the refusal says how to acknowledge it
        r = cinegen(sim, "device", "clear", "--device", sim["url"])
        assert r.returncode == 0 and f"{sim['url']}: cleared heartbeat_timeout" in r.stdout, (r.stdout, r.stderr)
        with Device.open(sim["url"]) as dev:  # the device's own report, read afresh
            dev.wait_state(1.0)
            assert dev.device_state != "fault" and not dev.faults.latched, (dev.device_state, dev.faults)
        r = cinegen(sim, "device", "clear", "--device", sim["url"])
        assert r.returncode == 0 and "no fault" in r.stdout
        # a fault whose cause is still there stays, and says what to do
        tc.inject("supply_sag", voltage=5.0)  # below the firmware's minimum: supply_undervoltage
        r = cinegen(sim, "device", "clear", "--device", sim["url"])
        assert r.returncode == 1, (r.stdout, r.stderr)
        assert "still there, its cause is present: supply_undervoltage: " in r.stdout, r.stdout
    finally:
        tc.request(op="clear")  # the injected faults off
        r = cinegen(sim, "device", "clear", "--device", sim["url"])
        tc.close()


def test_device_counters_agree_with_the_simulators_truth_and_refuse_writes(sim, monkeypatch):
    """The counters over the wire (`cinegen device counters`, Device.read_param) against the
    simulator's own account of the same firmware, read just before and just after."""
    from cinegen.device import Device, DeviceError
    from cinegen.device.counters import COUNTERS, read_counters
    from cinegen.sim.truth_server import TruthClient

    monkeypatch.setenv("XDG_RUNTIME_DIR", sim["env"]["XDG_RUNTIME_DIR"])
    tc = TruthClient(sim["truth"])
    try:
        before = tc.status()
        r = cinegen(sim, "device", "counters", "--device", sim["url"], "--json")
        after = tc.status()
    finally:
        tc.close()
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert list(got) == [c.name for c in COUNTERS]
    assert before["tick_count"] <= got["tick_count"] <= after["tick_count"]
    rx = got["serial_rx_frames"] + got["can_rx_frames"]
    assert before["rx_frames"] < rx <= after["rx_frames"]  # the command's own frames among them
    assert got["serial_rx_frames"] > 0 and got["serial_tx_frames"] > 0  # it came by the serial socket
    r = cinegen(sim, "device", "counters", "rx_bad", "tick_count", "--device", sim["url"])
    assert r.returncode == 0 and [ln.split()[0] for ln in r.stdout.splitlines()] == ["rx_bad", "tick_count"]
    assert "no counter 'rx_badd'; counters: tick_count, " in one_clear_line(
        cinegen(sim, "device", "counters", "rx_badd", "--device", sim["url"]))
    with Device.open(sim["url"]) as dev:
        bad = read_counters(dev, ["rx_bad"])["rx_bad"]
        with pytest.raises(DeviceError, match="read_only"):
            dev.write_param(1009, 0, "u32")  # rx_bad
        assert read_counters(dev, ["rx_bad"])["rx_bad"] == bad


# --- 4/5. bus logs ------------------------------------------------------------------------------
def test_bus_log_without_record_writes_no_task_file_and_a_real_blf(sim):
    import can

    r = cinegen(sim, "teleop", str(ROOT / "raff" / "examples" / "minidelta.raff"), "--device", sim["url"],
                "--duration", "2", "--bus-log", "bus.blf")
    assert r.returncode == 0, r.stderr
    assert not (sim["tmp"] / "task.csv").exists()
    msgs = list(can.LogReader(str(sim["tmp"] / "bus.blf")))
    assert len(msgs) > 500
    r = cinegen(sim, "log", "decode", "bus.blf")
    assert r.returncode == 0 and len(r.stdout.splitlines()) == len(msgs)
    assert "dev_heartbeat" in r.stdout and "host_heartbeat" in r.stdout
    r = cinegen(sim, "log", "replay", "bus.blf", "--device", sim["url"], "--speed", "4")
    assert r.returncode == 0 and r.stdout.startswith("replayed "), r.stderr


def test_protocol_log_honours_the_suffix_or_refuses_it(sim):
    import can

    assert cinegen(sim, "protocol", "log", "-o", "x.blf", "--seconds", "0.01").returncode == 0
    assert len(list(can.LogReader(str(sim["tmp"] / "x.blf")))) == 44
    assert "nothing was written" in one_clear_line(cinegen(sim, "protocol", "log", "-o", "x.mcap"))
    assert not (sim["tmp"] / "x.mcap").exists()


# --- 3 (flash). last: a flash resets the simulated board --------------------------------------
def test_flash_over_the_teleop_url_and_older_is_refused(sim):
    tmp = sim["tmp"]
    (tmp / "app.bin").write_bytes(os.urandom(9000))
    assert cinegen(sim, "flash", "--make-image", "new.img", "--from", "app.bin", "--image-version", "0.2.0").returncode == 0
    assert cinegen(sim, "flash", "--make-image", "old.img", "--from", "app.bin", "--image-version", "0.0.9").returncode == 0
    line = one_clear_line(cinegen(sim, "flash", "old.img", "--device", sim["url"], "--no-progress"))
    assert "older" in line and "nothing was erased" in line
    r = cinegen(sim, "flash", "new.img", "--device", sim["url"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("flashed 0.2.0") and "100.0%" in r.stderr
    assert not list(tmp.glob("*backup*")), "the backup stays out of the working directory"
    r = cinegen(sim, "monitor", "--device", sim["url"], "--once")
    assert r.returncode == 0, r.stderr  # the new application runs and streams


# --- param reset: after the flash (it uncalibrates the board; nothing runs after it) -------------
def test_param_reset_needs_yes_then_loads_the_table_defaults(sim):
    url = sim["url"]
    table = {p["name"]: p for p in json.loads((ROOT / "firmware" / "core" / "cg_params.json").read_text())["parameters"]}
    assert cinegen(sim, "param", "set", "forearm=0.21", "--device", url).returncode == 0
    line = one_clear_line(cinegen(sim, "param", "reset", "--device", url))
    assert "--yes" in line
    assert "forearm = 0.209999993 m" in cinegen(sim, "param", "get", "forearm", "--device", url).stdout
    r = cinegen(sim, "param", "reset", "--device", url, "--yes")
    assert r.returncode == 0 and "NOT calibrated" in r.stdout, r.stderr
    r = cinegen(sim, "param", "dump", "defaults.json", "--device", url)
    assert r.returncode == 0, r.stderr
    dumped = json.loads((sim["tmp"] / "defaults.json").read_text())["params"]
    assert dumped["forearm"]["value"] == pytest.approx(table["forearm"]["default"])
    assert dumped["calibrated"]["value"] == 0
    differ = [n for n, p in table.items() if n in dumped and dumped[n]["value"] != pytest.approx(p["default"], rel=1e-6)]
    assert not differ, differ
    info = json.loads(cinegen(sim, "device", "info", "--device", url, "--json").stdout)
    assert info["calibrated"] is False

