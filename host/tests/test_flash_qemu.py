"""The bootloader image of the qemu-an386 port (firmware/boot/ports/qemu-an386) in QEMU,
on an erased flash file: over its UART (COBS serial) it says it has no image, takes a new
one block by block, verifies it (device CRC = file CRC), and on `boot` jumps to it (the
image is a tiny Cortex-M program that spins: the bootloader's heartbeat stops). The real
application behind the bootloader: firmware/tests/test_qemu_boot_app.py."""

from __future__ import annotations

import os
import random
import shutil
import socket
import struct
import subprocess
import time
import zlib
from pathlib import Path

import pytest

from cinegen.flashing import Image
from cinegen.flashing import qemu as an386
from cinegen.flashing.flasher import BootSession, STATUS, _write_block, FlashReport
from cinegen.protocol import links

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("CINEGEN_AN386_BUILD_DIR") or REPO / "build" / "qemu-an386")
ELF = BUILD / "firmware" / "boot" / "ports" / "qemu-an386" / "boot_an386.elf"
BOOT_REGION, PAGE = an386.REGION, an386.PAGE
SLOT0 = BOOT_REGION + 2 * PAGE
VECTOR_OFFSET = 0x200

pytestmark = [
    pytest.mark.skipif(shutil.which("qemu-system-arm") is None,
                       reason="qemu-system-arm not installed: cannot run the ARM bootloader"),
    pytest.mark.skipif(not ELF.exists(), reason=f"{ELF.name} not built (make arm-images)"),
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def qemu(tmp_path):
    port = _free_port()
    flash = an386.flash_file(tmp_path / "an386.flash")
    proc = subprocess.Popen(an386.qemu_command(ELF, flash, port),
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 10
    while True:
        try:
            link = links.open_link(f"socket://127.0.0.1:{port}")
            break
        except Exception:
            if time.monotonic() > deadline or proc.poll() is not None:
                proc.kill()
                raise
            time.sleep(0.05)
    yield proc, link
    link.close()
    proc.kill()
    proc.wait()


UART0_DATA = 0x40004000
# Thumb: r0 = UART0 data register; write 0x00 'A' 'P' 'P' 0x00; spin. On the host side
# that is one packet the COBS decoder drops ("APP" is no valid COBS): the proof that
# our code runs after the jump.
APP_CODE = struct.pack("<11H", 0x4805, 0x2100, 0x6001, 0x2141, 0x6001, 0x2150, 0x6001,
                       0x6001, 0x2100, 0x6001, 0xE7FE) + struct.pack("<HI", 0xBF00, UART0_DATA)


def spinning_app(slot_addr: int, extra: int) -> Image:
    """Payload: padding so the vector table lands VECTOR_OFFSET into the slot, the table
    (initial SP, reset vector -> APP_CODE), the code, then `extra` random bytes."""
    pad = b"\xff" * (VECTOR_OFFSET - 64)
    reset = slot_addr + VECTOR_OFFSET + 8
    code = struct.pack("<II", 0x20010000, reset | 1) + APP_CODE
    rnd = random.Random(5)
    return Image(version=0x010000, board_id=0x47,
                 payload=pad + code + bytes(rnd.getrandbits(8) for _ in range(extra)))


def test_qemu_bootloader_takes_an_image_over_the_uart_verifies_and_jumps(qemu):
    proc, link = qemu
    s = BootSession(link, timeout=1.0)
    assert s.device_state(3.0) == 6  # heartbeat: state bootloader
    info = s.info()
    assert (info.why, info.image_state, info.board_id) == ("no_image", "none", 0x47)
    assert info.page_size == PAGE and info.slot_size == 128 * PAGE
    img = spinning_app(SLOT0, 9000)
    data = img.data
    padded = data + b"\xff" * (-len(data) % 8)
    for off in range(0, len(padded), PAGE):
        assert STATUS[int(s.boot_cmd("erase", length=PAGE, value=off, timeout=2.0)["status"])] == "ok"
    rep = FlashReport()
    for off in range(0, len(padded), PAGE):
        _write_block(s, off, padded[off:off + PAGE], rep)
    assert rep.blocks_written == -(-len(padded) // PAGE)
    r = s.boot_cmd("verify", length=len(data), value=0x12345678, timeout=2.0)
    assert STATUS[int(r["status"])] == "crc_mismatch" and int(r["value"]) == zlib.crc32(data)
    r = s.boot_cmd("verify", length=len(data), value=zlib.crc32(data), timeout=2.0)
    assert STATUS[int(r["status"])] == "ok"
    info = s.info()
    assert info.image_state == "trial" and info.image_crc == zlib.crc32(data)
    assert info.image_size == len(data) and info.image_version == 0x010000
    dropped = link.stats.dropped_total
    r = s.boot_cmd("boot", value=0x5AFE, timeout=2.0)
    assert STATUS[int(r["status"])] == "ok"
    t_end = time.monotonic() + 0.3  # frames the bootloader queued before it jumped
    while time.monotonic() < t_end:
        link.recv(0.05)
    # the bootloader jumped: no more heartbeats, our code wrote its marker, QEMU runs on
    assert s.device_state(1.0) is None
    assert link.stats.dropped_total == dropped + 1
    assert proc.poll() is None


SLOT_ELFS = [BUILD / "firmware" / "ports" / "qemu-an386" / f"cinegen_an386_slot{i}.elf" for i in (0, 1)]


@pytest.mark.skipif(not all(p.exists() for p in SLOT_ELFS), reason="slot images not built (make arm-images)")
def test_the_slot_builds_keep_their_parameter_pages_in_the_flash_file_after_both_slots():
    """Where the linker put `.flashstore` (an386_slot.ld) is where cinegen.flashing.qemu says
    the parameter pages are: in the file-backed PSRAM, past the bootloader's pages (both
    slots), inside the 64 KiB it reserves - so a power cycle keeps them and no erase of the
    bootloader reaches them."""
    from elftools.elf.elffile import ELFFile

    for elf in SLOT_ELFS:
        with open(elf, "rb") as f:
            sec = ELFFile(f).get_section_by_name(".flashstore")
            addr, size = sec["sh_addr"], sec["sh_size"]
        assert addr == an386.REGION + an386.APP_STORE_OFFSET, (elf.name, hex(addr))
        assert an386.APP_STORE_OFFSET >= an386.SLOT_OFFSET[1] + an386.SLOT_SIZE == an386.BOOT_PAGES * PAGE
        assert 4 * PAGE < size <= an386.APP_STORE_SIZE, size  # four 2 KiB pages + the format word
        assert an386.APP_STORE_OFFSET + an386.APP_STORE_SIZE <= an386.PSRAM_SIZE
