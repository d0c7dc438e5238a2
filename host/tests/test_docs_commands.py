"""Every command line of README.md, docs/getting-started.md and docs/teleop-network.md,
run as a user types it.

The fenced ```sh blocks are extracted and each line is run verbatim, in order, by bash
in a fresh folder that has the checkout's `raff/`, `build/`, `host/` and `.venv` (as a
clone has), against a fresh `cinegen sim` per document, after `source
.venv/bin/activate` (what both documents tell the reader to do first). One
substitution: `PORT` is the port of that simulator's serial socket (`cinegen sim` prints
it; the documents write `socket://127.0.0.1:PORT`).

Not run here, and why (the list is checked, so a new line cannot slip in unrun):
- `make test`, `make demo`, `git clone`: the whole suite and the checkout itself;
- `cinegen demo`: `make demo`, tested by host/tests/test_demo.py.
Commands that run until Ctrl-C (`cinegen sim`, `ui`, `monitor`, `teleop ROBOT`) get
SIGINT once they show they are up, and must then stop cleanly. A robot endpoint
(`cinegen robot`, "in one terminal") stays up while the document's next lines run (the
other terminal) and gets its SIGINT after the last one. Every command must exit
0 without a traceback. The flash lines need the ARM images (`make arm-images`, part
of `make test`); without arm-none-eabi-gcc they are skipped, saying so.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from cinegen.sim import _native
from cinegen.stalls import MachinePauses

ROOT = Path(__file__).resolve().parents[2]
DOCS = ["README.md", "docs/getting-started.md", "docs/teleop-network.md"]
NOT_RUN = {
    "make test": "the whole suite",
    "make demo": "tested by test_demo.py",
    "git clone": "the checkout itself",
    "apt-get install": "the system packages (test_the_documented_packages_are_the_ones_ci_installs)",
    "cinegen demo": "tested by test_demo.py",
}
# until Ctrl-C: what each prints once it is up
LONG = {"cinegen sim": r"Ctrl-C stops", "cinegen ui": r"http://", "cinegen monitor": r"CINEGEN monitor",
        "cinegen teleop raff": r"teleoperating"}
# up for the rest of the document once it prints this
BACKGROUND = {"cinegen robot": r"robot \S+ \(.*\) on "}
BUDGET_S = 300.0  # per command, on a loaded 2-core machine
STALLS = "stalls.txt"  # every teleop session's stall trace (cinegen.stalls): shown when a command fails

try:
    _native.load()
    HAVE_SIM, WHY = True, ""
except _native.SimUnavailable as exc:  # pragma: no cover
    HAVE_SIM, WHY = False, str(exc)

pytestmark = [pytest.mark.skipif(not HAVE_SIM, reason=f"simulator not built: {WHY}"), pytest.mark.slow]


def doc_commands(path: Path) -> list[str]:
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", path.read_text(), flags=re.S):
        block = re.sub(r"\\\n\s*", "", block)  # a backslash continuation is one command line
        lines += [ln.strip() for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    return lines


def _skipped(line: str) -> str | None:
    for prefix, why in NOT_RUN.items():
        if line.startswith(prefix):
            return why
    return None


def _long(line: str) -> str | None:
    if "--once" in line or "--duration" in line:
        return None
    for prefix, ready in LONG.items():
        if line.startswith(prefix):
            return ready
    return None


def test_the_documented_packages_are_the_ones_ci_installs():
    """getting-started's apt-get line names what .ci/run installs, no more, no less."""
    def packages(text):
        line = re.sub(r"\\\n\s*", "", text)
        found = re.search(r"apt-get install[^\n]*", line).group(0)
        return {w for w in found.split()[2:] if not w.startswith("-") and re.fullmatch(r"[a-z0-9][a-z0-9.+-]+", w)}
    documented = packages("\n".join(doc_commands(ROOT / "docs/getting-started.md")))
    assert documented == packages((ROOT / ".ci/run").read_text())


def test_the_documents_have_command_lines_and_the_not_run_list_is_used():
    lines = [ln for d in DOCS for ln in doc_commands(ROOT / d)]
    assert len(lines) >= 25
    used = {p for p in NOT_RUN if any(ln.startswith(p) for ln in lines)}
    assert used == set(NOT_RUN), f"stale entries in NOT_RUN: {set(NOT_RUN) - used}"
    assert all(ln.startswith(("cinegen", "source", "make", "git", ".venv/bin/cinegen", "apt-get")) for ln in lines), lines


@pytest.fixture
def workdir(tmp_path):
    for name in ("raff", "build", "host", ".venv"):
        (tmp_path / name).symlink_to(ROOT / name)
    env = dict(os.environ)
    env.update(XDG_RUNTIME_DIR=str(tmp_path / "run"), XDG_STATE_HOME=str(tmp_path / "state"),
               PYTHONUNBUFFERED="1", CINEGEN_STALL_TRACE=str(tmp_path / STALLS))
    env.pop("VIRTUAL_ENV", None)
    return tmp_path, env


def _bash(line: str, cwd: Path, env: dict) -> subprocess.Popen:
    run = f"exec {line}" if line.startswith("cinegen") else line  # exec: Ctrl-C reaches cinegen itself
    return subprocess.Popen(["bash", "-c", f"source .venv/bin/activate && {run}"], cwd=cwd, env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _wait_for(proc: subprocess.Popen, pattern: str, limit: float) -> str:
    """stdout + stderr lines until `pattern` shows (or the process ends, or `limit` s)."""
    import selectors

    sel = selectors.DefaultSelector()
    for f in (proc.stdout, proc.stderr):
        os.set_blocking(f.fileno(), False)
        sel.register(f.fileno(), selectors.EVENT_READ)
    seen, t_end = b"", time.monotonic() + limit
    while time.monotonic() < t_end and not re.search(pattern, seen.decode(errors="replace")):
        for key, _ in sel.select(0.2):
            try:
                seen += os.read(key.fd, 65536)  # raw reads: no text buffer hides a line
            except BlockingIOError:
                pass
        if proc.poll() is not None:
            break
    sel.close()
    for f in (proc.stdout, proc.stderr):
        os.set_blocking(f.fileno(), True)
    return seen.decode(errors="replace")


def _stop(proc: subprocess.Popen) -> tuple[int, str, str]:
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C sends: the whole foreground group
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return -9, out, err
    return proc.returncode, out, err


@pytest.fixture
def fresh_sim(workdir):
    tmp, env = workdir
    proc = subprocess.Popen(["bash", "-c", "source .venv/bin/activate && exec cinegen sim --json"], cwd=tmp,
                            env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        endpoints = json.loads(proc.stdout.readline())
        yield tmp, env, int(endpoints["serial_socket"].rsplit(":", 1)[1])
    finally:
        _stop(proc)


# the network document's teleop runs against a real-time device and robot: paced by the wall clock
@pytest.mark.parametrize("doc", [pytest.param(d, marks=pytest.mark.timing) if d == "docs/teleop-network.md" else d
                                 for d in DOCS])
def test_every_command_line_runs_verbatim_against_a_fresh_sim(fresh_sim, doc):
    tmp, env, port = fresh_sim
    have_arm = (ROOT / "build" / "qemu-an386" / "firmware" / "ports" / "qemu-an386" / "cinegen_an386_slot0.elf").exists()
    failures, skipped, background = [], [], []
    machine = None
    with MachinePauses() as pauses:
        for line in doc_commands(ROOT / doc):
            if _skipped(line):
                continue
            cmd = line.replace("PORT", str(port))
            if "qemu-an386" in cmd or (cmd.startswith("cinegen flash app.img") and not have_arm):
                if not have_arm:
                    if shutil.which("arm-none-eabi-gcc") is not None:
                        failures.append(f"{line}\n  the ARM images are not built: make arm-images")
                    skipped.append(line)
                    continue
            t0 = time.monotonic()
            proc = _bash(cmd, tmp, env)
            ready = _long(line)
            stays = next((r for p, r in BACKGROUND.items() if line.startswith(p)), None)
            if stays is not None:
                seen = _wait_for(proc, stays, 120.0)
                if proc.poll() is None and re.search(stays, seen):
                    background.append((line, proc, seen))
                else:
                    failures.append(f"{line}\n  did not come up: {seen[-800:]}")
                    _stop(proc)
                continue
            if ready is not None:
                seen = _wait_for(proc, ready, 120.0)
                if proc.poll() is None:
                    time.sleep(10.0 if line.startswith("cinegen ui") else 2.0)  # its loop processes start after the URL
                    rc, out, err = _stop(proc)
                    ok = rc in (0, 130) and re.search(ready, seen)
                else:
                    rc, (out, err) = proc.returncode, proc.communicate()
                    ok = False
                out, err = seen + out, err
            else:
                try:
                    out, err = proc.communicate(timeout=BUDGET_S)
                    rc = proc.returncode
                except subprocess.TimeoutExpired:
                    rc, out, err = _stop(proc)
                    err += f"\n(still running after {BUDGET_S:.0f} s)"
                ok = rc == 0
            if not ok or "Traceback" in out + err:
                failures.append(f"{line}\n  exit {rc} after {time.monotonic() - t0:.1f} s\n  stdout: "
                                f"{out[-800:]}\n  stderr: {err[-1500:]}")
                machine = pauses.explain_heartbeat_loss(out + err, t0, what=f"`{line}`")
                if machine is not None:
                    failures.pop()  # not the command's fault, and the device latched it: the
                    break  # document's next lines would find it, so they are not run
    for line, proc, seen in background:
        rc, out, err = _stop(proc)
        if rc not in (0, 130) or "Traceback" in out + err:
            failures.append(f"{line}\n  exit {rc} at the end\n  stdout: {(seen + out)[-800:]}\n  stderr: {err[-1500:]}")
    if machine is not None and not failures:
        pytest.skip(machine)
    if machine is not None:
        failures.append(f"(then {machine})")
    if skipped:
        print(f"skipped without the ARM toolchain: {skipped}")
    stalls = tmp / STALLS
    if failures and stalls.exists() and "Timeout" in stalls.read_text():
        # where a teleop session's threads were when it fell silent (a heartbeat loss)
        failures.append(f"stall traces ({STALLS}):\n{stalls.read_text()[-6000:]}")
    assert not failures, "\n\n".join(failures)
