"""docs/examples/minimal_client.py, the reference client a third party starts from (issue
18 item 8): only pyserial and cantools, no project import, under 150 lines; it brings
`cinegen sim` up over socket://, and the QEMU image as `make qemu` serves it, holds 1 N for
a second and releases it."""

from __future__ import annotations

import ast
import contextlib
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLIENT = ROOT / "docs" / "examples" / "minimal_client.py"
sys.path.insert(0, str(ROOT / "hil_tests"))
from serve_qemu import served  # noqa: E402
from targets import qemu_missing_reason  # noqa: E402

pytestmark = pytest.mark.timing


def test_the_reference_client_uses_only_pyserial_cantools_and_the_standard_library():
    tree = ast.parse(CLIENT.read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or "").split(".")[0])
    assert imported - set(sys.stdlib_module_names) == {"serial", "cantools"}
    assert len(CLIENT.read_text(encoding="utf-8").splitlines()) < 150


def _holds_1_n(url: str, timeout: float) -> None:
    """Run the client on `url`: it exits 0 and the device's echo is 1 N + its gravity
    compensation (moving_mass 0.150 kg, the default the simulator and the image share)."""
    run = subprocess.run([sys.executable, str(CLIENT), url], capture_output=True, text=True, timeout=timeout)
    assert run.returncode == 0, run.stdout + run.stderr
    applied = float(re.search(r"applied_force_z ([-0-9.]+) N", run.stdout).group(1))
    assert applied == pytest.approx(1.0 + 0.150 * 9.81, abs=0.01)


@contextlib.contextmanager
def cinegen_sim(speed: float = 1.0):
    """`cinegen sim` over loopback for a `with` block: its JSON line (serial_socket, truth)."""
    with tempfile.TemporaryFile("w+") as err:  # a file: a pipe nobody reads would fill and block it
        sim = subprocess.Popen([sys.executable, "-m", "cinegen.cli", "sim", "--json", "--no-pty", "--duration", "600",
                                "--speed", str(speed)],
                               stdout=subprocess.PIPE, stderr=err, text=True)
        try:
            line = sim.stdout.readline()
            if not line:
                sim.wait(30)
                err.seek(0)
            assert line, err.read()
            yield json.loads(line)
        finally:
            sim.terminate()
            sim.wait(timeout=30)


def test_the_reference_client_brings_the_simulator_up_holds_1_N_and_releases(cosim):
    with cinegen_sim() as info:
        _holds_1_n(info["serial_socket"], timeout=300)


def test_the_reference_client_stops_at_once_when_a_fault_ends_its_hold(cosim):
    """#18 (the QEMU soak held 600 s against a faulted device): a supply sag injected while
    the client holds 1 N; it exits 1 with the device's state, and the state it names is
    one of the first without forces (its device time within 50 ms of the injection's, on
    the device's clock), not the end of a 60 s hold. The injection is scheduled at a
    device time (exact, where reading the time first then injecting was off by the
    requests' round trip), and the device runs at a quarter of real time: 50 ms of its
    time is then 200 ms for a client that a loaded machine leaves off the CPU (54 ms seen
    at real time in the timing loop)."""
    import time

    from cinegen.sim.truth_server import TruthClient

    with cinegen_sim(speed=0.25) as info:
        tc = TruthClient(info["truth"])
        client = subprocess.Popen([sys.executable, str(CLIENT), info["serial_socket"], "--hold", "60"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 120
            while tc.status()["state_name"] != "forces_enabled" and time.monotonic() < deadline:
                time.sleep(0.01)
            assert tc.status()["state_name"] == "forces_enabled", "the client did not bring the device up"
            time.sleep(0.3)  # (wall time: the client is into its hold)
            t_inject = tc.request(op="stats")["stats"]["time"] + 0.05  # device time, ahead of it
            tc.inject("supply_sag", voltage=5.0, at=t_inject)  # below supply_min: supply_undervoltage, forces off
            out, err = client.communicate(timeout=60)
        finally:
            if client.poll() is None:
                client.kill()
                client.wait()
        assert client.returncode == 1, (out, err)
        line = err.strip().splitlines()[-1]
        assert "left forces_enabled while holding" in line, err
        state = ast.literal_eval(line.split("holding: ", 1)[1])
        faulted = tc.status()
        assert state["state"] == 5 and state["active_faults"] != 0  # fault, with its bits
        assert faulted["state_name"] == "fault" and "supply_undervoltage" in faulted["fault_names"]
        print(f"the client's last state {state['timestamp'] - t_inject:.4f} s (device time) after the injection")
        assert 0.0 <= state["timestamp"] - t_inject < 0.05


@pytest.mark.skipif(qemu_missing_reason() is not None, reason=str(qemu_missing_reason()))
def test_the_reference_client_brings_the_qemu_image_up_holds_1_N_and_releases(tmp_path):
    """The same client, unchanged, against the Cortex-M4F image as `make qemu` serves it
    (the bootloader, the factory image and its factory parameters)."""
    with served(tmp_path) as board:
        _holds_1_n(board["url"], timeout=600)  # QEMU runs at a fraction of real time
