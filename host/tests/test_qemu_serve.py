"""`make qemu` (hil_tests/serve_qemu.py): one command starts the QEMU image and serves it
as a device URL that `cinegen device info` answers on; Ctrl-C stops QEMU and exits 0."""

import json
import socket
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "hil_tests"))
from targets import qemu_missing_reason  # noqa: E402

pytestmark = [pytest.mark.skipif(qemu_missing_reason() is not None, reason=str(qemu_missing_reason())),
              pytest.mark.timing]


def test_one_command_serves_the_qemu_image_until_ctrl_c(tmp_path):
    proc = subprocess.Popen([sys.executable, str(ROOT / "hil_tests" / "serve_qemu.py"), "--json",
                             "--dir", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line, proc.stderr.read()
        url = json.loads(line)["url"]
        assert url.startswith("socket://127.0.0.1:")
        info = subprocess.run([sys.executable, "-m", "cinegen.cli", "device", "info", "--device", url],
                              capture_output=True, text=True, timeout=120)
        assert info.returncode == 0, info.stdout + info.stderr
        assert "Traceback" not in info.stdout + info.stderr
        fields = dict(line.split(None, 1) for line in info.stdout.splitlines() if line.strip())
        assert fields["calibrated"] == "True"  # the factory parameters start_qemu writes
        assert (tmp_path / "an386.flash").exists()
        # one host at a time, as on a serial line: a second connection is closed at once
        # (QEMU alone leaves it in its listen backlog, no byte and no refusal) while the
        # first one goes on receiving the device's stream
        host, port = url.removeprefix("socket://").rsplit(":", 1)
        with socket.create_connection((host, int(port)), timeout=30) as first:
            assert first.recv(4096), "the first host gets the device's stream"
            with socket.create_connection((host, int(port)), timeout=30) as second:
                assert second.recv(4096) == b"", "a second host is refused (closed), not left waiting"
            got = b""
            while len(got) < 4096:
                got += first.recv(4096)
            assert b"\x00" in got  # COBS frame ends: still the stream
        again = subprocess.run([sys.executable, "-m", "cinegen.cli", "device", "info", "--device", url],
                               capture_output=True, text=True, timeout=120)
        assert again.returncode == 0, again.stderr  # the line is free again once the first host left
        qemu = [p for p in Path("/proc").iterdir() if p.name.isdigit() and _ppid(p) == proc.pid]
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert "stopped" in out and "refused 1;" in out, out
        assert all(not p.exists() or _ppid(p) != proc.pid for p in qemu)  # QEMU went with it
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _ppid(p: Path) -> int:
    try:
        return int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return -1
