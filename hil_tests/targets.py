"""What the HIL suite runs against: the simulator, the QEMU firmware image, or a real device.

A target gives a device URL and says what it can do beyond the protocol. Only the
simulator has ground truth and fault injection; the simulator and QEMU (the bootloader
and the application on a file-backed flash: kill QEMU, restart it on the file) can cut
and restore the power (`Target.power_cycle`). The suite's cases that need what a target
lacks are skipped there, with the reason (`requires(...)` in conftest.py).
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# capability -> why a target without it skips the case
CAPABILITIES = {
    "truth": "needs the simulator's ground truth",
    "faults": "needs fault injection (simulator only)",
    "power": "needs control of the supply (power loss and restore)",
    "hand": "needs a scripted operator hand (simulator only)",
    "physics": "needs a physical plant closing the loop",
}


# what each kind of target can do beyond the protocol
TARGET_CAPABILITIES = {
    "sim": frozenset({"truth", "faults", "power", "hand", "physics"}),
    # the sim's plant is linked into the image (an386_plant_sim.c); power: QEMU killed and
    # restarted on its flash file, which holds the bootloader's region and the parameter pages
    "qemu": frozenset({"physics", "power"}),
    "device": frozenset({"physics"}),
}

# why a particular target lacks a capability, where more can be said than CAPABILITIES
WHY_NOT = {
    ("qemu", "truth"): "the plant runs inside the emulated MCU and is seen only through the firmware's "
                       "own sensors (the image has no ground-truth side channel)",
    ("qemu", "hand"): "the emulated plant's hand rests on the handle; nothing scripts it from outside",
    ("qemu", "faults"): "faults are injected into the simulator's plant and bus, which the QEMU image "
                        "does not expose; the host-silence reaction runs on every target "
                        "(test_silent_host_ramps_the_force_to_zero_within_the_firmware_spec)",
}


def missing_reason(target: str, capability: str) -> str:
    return WHY_NOT.get((target, capability), CAPABILITIES[capability])


@dataclass
class Target:
    name: str
    url: str
    capabilities: set[str] = field(default_factory=set)
    truth: object | None = None  # cinegen.sim.TruthClient for the simulator
    _proc: subprocess.Popen | None = None
    clock: str = "realtime"  # the simulator's: "realtime" (own process) or "virtual" (this one)
    _closers: list = field(default_factory=list)
    _power_cycle: object | None = None  # callable, for the targets with the "power" capability
    flash_file: Path | None = None  # QEMU: the board's whole flash (cinegen.flashing.qemu layout)
    board: object | None = None  # QEMU: its _QemuBoard (proc.kill() cuts the power, restart())

    def power_cycle(self) -> None:
        """Cut the supply, restore it: the device boots as at power-on, its flash kept.
        Returns once the supply is back (the device may still be booting)."""
        if self._power_cycle is None:
            raise RuntimeError(f"target {self.name}: {missing_reason(self.name, 'power')}")
        self._power_cycle()

    def close(self) -> None:
        for close in reversed(self._closers):
            close()
        self._closers.clear()
        if self._proc is not None and self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()


def start_sim(seed: int = 1, extra: tuple[str, ...] = ()) -> Target:
    """`cinegen sim` in its own process, paced to the wall clock, on loopback sockets."""
    from cinegen.sim import TruthClient

    cmd = [sys.executable, "-m", "cinegen.cli", "sim", "--json", "--no-pty", "--hand", "hold",
           "--seed", str(seed), *extra]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    line = proc.stdout.readline()
    if not line:
        proc.wait(5)
        raise RuntimeError(f"cinegen sim exited with {proc.returncode} before listening")
    info = json.loads(line)
    target = Target("sim", info["serial_socket"], set(TARGET_CAPABILITIES["sim"]),
                    TruthClient(info["truth"]), proc)
    target._power_cycle = lambda: _sim_power_cycle(target.truth)
    return target


def _sim_power_cycle(truth) -> None:
    """The simulator's supply through its truth channel: off (the device state says so), on."""
    truth.inject("power_loss")
    time.sleep(0.2)
    state = truth.status()["state_name"]
    if state != "off":
        raise AssertionError(f"the simulated device is {state!r} 0.2 s after the power loss, not 'off'")
    truth.inject("power_restore")
    deadline = time.monotonic() + 3.0
    while truth.status()["state_name"] not in ("idle", "ready"):
        if time.monotonic() > deadline:
            raise AssertionError("the simulated device did not boot within 3 s of the power restore")
        time.sleep(0.01)


_VIRTUAL_NAMES = itertools.count()


def start_sim_virtual(seed: int = 1, plant: dict | None = None) -> Target:
    """The simulator in this process on its virtual clock, for cases not about real time.

    Device time advances only while the host's client waits on the link, so a host the
    machine's load starves for 100 ms stalls the device with it: the firmware cannot see a
    silence the host never had, and its heartbeat timeout, which guards real time, is
    judged by the cases that run in real time. Same device (`SimDevice`, `--hand hold`,
    serial transport: the COBS byte stream of the socket), same truth server as `cinegen
    sim`; the URL names a shared device so that it survives the client's reconnects."""
    from cinegen.sim import TruthClient, open_sim_link
    from cinegen.sim.truth_server import TruthServer

    url = f"sim:hil-{os.getpid()}-{next(_VIRTUAL_NAMES)}?clock=virtual&transport=serial&hand=hold&seed={seed}"
    closers = []
    if plant:  # plant parameters for this case (marker sim_plant): a file the URL names
        folder = tempfile.mkdtemp(prefix="cinegen-hil-plant-")
        path = Path(folder) / "plant.json"
        path.write_text(json.dumps(plant))
        url += f"&params={path}"
        closers.append(lambda: shutil.rmtree(folder, ignore_errors=True))
    holder = open_sim_link(url)
    for name, value in (plant or {}).items():  # the case runs on the plant it asked for
        if holder.device.params[name] != float(value):
            holder.close()
            raise RuntimeError(f"sim_plant: {name} is {holder.device.params[name]}, not {value}")
    server = TruthServer(holder.device)
    server.start()
    truth = TruthClient(server.address)
    return Target("sim", url, set(TARGET_CAPABILITIES["sim"]), truth, clock="virtual",
                  _closers=[holder.close, server.close, truth.close, *closers],
                  _power_cycle=lambda: _sim_power_cycle(truth))


def qemu_build_dir() -> Path:
    """Where the qemu-an386 images are: $CINEGEN_AN386_BUILD_DIR if set (as for
    firmware/tests/test_qemu_boot_app.py), else the one `make arm-images` builds."""
    return Path(os.environ.get("CINEGEN_AN386_BUILD_DIR") or ROOT / "build" / "qemu-an386").resolve()


def qemu_images() -> tuple[Path, list[Path]] | None:
    """(the bootloader ELF, [the application linked for slot 0, for slot 1]), or None when
    they are not built."""
    build = qemu_build_dir()
    boot = build / "firmware" / "boot" / "ports" / "qemu-an386" / "boot_an386.elf"
    app = build / "firmware" / "ports" / "qemu-an386"
    slots = [app / "cinegen_an386_slot0.elf", app / "cinegen_an386_slot1.elf"]
    return (boot, slots) if boot.exists() and all(p.exists() for p in slots) else None


def qemu_missing_reason() -> str | None:
    """Why the QEMU target cannot run here (what to do), or None when it can."""
    if shutil.which("qemu-system-arm") is None or qemu_images() is None:
        return "qemu-system-arm or the an386 images missing (make arm-images)"
    return None


QEMU_BOARD = 71  # BOOT_AN386_BOARD_ID (firmware/boot/ports/qemu-an386/boot_an386_layout.h)
QEMU_FACTORY_VERSION = "0.1.0"  # the version the factory programs into slot 0

# Virtual time = instructions x 8 ns (a 125 MHz core), never ahead of the wall clock.
# Without -icount the emulated timers follow the host clock: whenever QEMU's vCPU thread
# is descheduled or behind, several Timer0 periods expire at once and the NVIC merges
# them into one interrupt (measured: 23-35 % of the 1 kHz ticks lost at load 5, 1 % on a
# quiet machine; with -icount none in 3 s). `nodelay=on`: QEMU's TCP chardev otherwise
# leaves Nagle on, and Nagle with the host's delayed ACK batched the state stream into
# ~48 ms bursts (host->echo round trip 42-56 ms), which starved the host's keepalive
# and tripped the device's 50 ms heartbeat timeout.
QEMU_TIMING = ("-icount", "shift=3,align=on")


def start_qemu(timing: tuple[str, ...] = QEMU_TIMING, workdir: str | Path | None = None) -> Target:
    """What a board runs, in QEMU mps2-an386: the bootloader (boot_an386.elf, -kernel: the
    write-protected boot sector) on a flash file in `workdir` (a new temporary folder if
    None) holding the factory image (the application linked for slot 0, version
    QEMU_FACTORY_VERSION) and the application's parameter pages; its UART on a loopback
    TCP port. `timing`: the clock options, QEMU_TIMING unless measuring them (see
    qemu_timing.py). Then the factory parameters (QEMU_FACTORY), once for this file.
    `Target.power_cycle()` kills QEMU and restarts it on the same file and port;
    `Target.flash_file` is the file (the board's whole flash)."""
    from cinegen.flashing import build_image, parse_version
    from cinegen.flashing import qemu as an386

    why = qemu_missing_reason()
    if why is not None:
        raise RuntimeError(why)
    boot_elf, slot_elfs = qemu_images()
    own_dir = workdir is None
    folder = Path(tempfile.mkdtemp(prefix="cinegen-hil-qemu-") if own_dir else workdir)
    factory = build_image(slot_elfs[0].read_bytes(), parse_version(QEMU_FACTORY_VERSION), QEMU_BOARD)
    flash = an386.flash_file(folder / "an386.flash", factory=factory)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    board = _QemuBoard(an386.qemu_command(boot_elf, flash, port, timing), port)
    target = Target("qemu", f"socket://127.0.0.1:{port}", set(TARGET_CAPABILITIES["qemu"]), None,
                    _power_cycle=board.restart, flash_file=flash, board=board)
    if own_dir:
        target._closers.append(lambda: shutil.rmtree(folder, ignore_errors=True))
    target._closers.append(board.kill)  # closers run last first: QEMU stops before the rmtree
    try:
        board.start()
        _factory_setup(target.url)
    except BaseException:
        target.close()
        raise
    return target


class _QemuBoard:
    """One QEMU process at a time on the flash file; kill() is a power cut (SIGKILL: QEMU
    writes nothing more, the file keeps what was written)."""

    def __init__(self, cmd: list[str], port: int) -> None:
        self.cmd, self.port, self.proc = cmd, port, None

    def start(self) -> None:
        self.proc = subprocess.Popen(self.cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE)
        deadline = time.monotonic() + 10
        while True:  # QEMU listens once it has set the machine up
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return
            except OSError:
                if self.proc.poll() is not None:
                    raise RuntimeError(f"qemu-system-arm exited with {self.proc.returncode}: "
                                       f"{self.proc.stderr.read().decode(errors='replace').strip()}")
                if time.monotonic() > deadline:
                    self.kill()
                    raise RuntimeError(f"QEMU did not listen on 127.0.0.1:{self.port} within 10 s")
                time.sleep(0.05)

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
        if self.proc is not None:
            self.proc.wait()
            self.proc.stderr.close()

    def restart(self) -> None:
        """Power cycle: cut, then back on the same file and port."""
        self.kill()
        self.start()


# What the factory writes into a new board before it ships (the simulator's flash starts
# calibrated the same way). The QEMU image's mechanics rest in their dock at 0.3 rad, and
# its emulated core runs the plant model at 5 kHz, not at the 10 kHz default.
QEMU_FACTORY = {1: (1, "u32"), 300: (5000.0, "f32"), 140: (0.3, "f32"), 141: (0.3, "f32"), 142: (0.3, "f32")}


def _factory_setup(url: str) -> None:
    from cinegen.device import Device

    with Device.open(url, handshake_timeout=10.0) as dev:
        for pid, (value, vtype) in QEMU_FACTORY.items():
            dev.write_param(pid, value, vtype)
        dev.persist_params()
        dev.set_mode("reset")  # the current-loop rate is taken at power-on
