"""The qemu-an386 bootloader and its flash file (firmware/boot/ports/qemu-an386/
boot_an386_layout.h): QEMU's 16 MiB PSRAM is backed by a file (memory-backend-file,
share=on), which holds the boot region, so what the bootloader or the application wrote
survives a killed QEMU as flash survives a power cut. `flash_file` makes one (erased,
optionally factory-programmed with an image in slot 0); `qemu_command` is the command
line that boots the bootloader ELF on it with its UART0 on a TCP port of 127.0.0.1.
The application's parameter pages follow slot 1 in the same file (APP_STORE_OFFSET,
BOOT_AN386_APP_STORE), outside the bootloader's pages: a power cycle keeps them too."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from .image import Image

PSRAM_SIZE = 16 * 1024 * 1024
REGION = 0x21000000          # boot region = PSRAM (BOOT_AN386_REGION)
PAGE = 2048
SLOT_SIZE = 128 * PAGE
SLOT_OFFSET = (2 * PAGE, 2 * PAGE + SLOT_SIZE)  # slot 0 / 1 in the file
BOOT_PAGES = 2 + 2 * SLOT_SIZE // PAGE  # what the bootloader may erase: log pages + slots
# the application's parameter-store pages (FLASHSTORE of an386_slot.ld), right after slot 1
APP_STORE_OFFSET = BOOT_PAGES * PAGE
APP_STORE_SIZE = 64 * 1024
# QEMU's virtual time = instructions x 8 ns, never ahead of the wall clock (as the
# application's own tests run it: its timing is defined in that clock)
ICOUNT = "shift=3,align=on"


def flash_file(path: str | Path, factory: Image | None = None) -> Path:
    """An erased flash file (all 0xFF); `factory` is written into slot 0 as a programmer
    would (no state record: the bootloader takes it as confirmed)."""
    blob = bytearray(b"\xff" * PSRAM_SIZE)
    if factory is not None:
        data = factory.data
        if len(data) > SLOT_SIZE:
            raise ValueError(f"image of {len(data)} bytes does not fit the {SLOT_SIZE}-byte slot")
        blob[SLOT_OFFSET[0]:SLOT_OFFSET[0] + len(data)] = data
    p = Path(path)
    p.write_bytes(blob)
    return p


def slot_bytes(path: str | Path, slot: int, n: int) -> bytes:
    """The first n bytes of a slot in the flash file."""
    with open(path, "rb") as f:
        f.seek(SLOT_OFFSET[slot])
        return f.read(n)


def qemu_command(boot_elf: str | Path, flash: str | Path, port: int,
                 timing: Sequence[str] = ("-icount", ICOUNT)) -> list[str]:
    """qemu-system-arm command: the bootloader on the flash file, UART0 on 127.0.0.1:port
    (`timing`: QEMU's clock options, -icount ICOUNT unless measuring them)."""
    return ["qemu-system-arm", "-M", "mps2-an386", "-m", "16M", "-nographic", "-monitor", "none",
            "-object", f"memory-backend-file,id=flash,mem-path={flash},size=16M,share=on",
            "-machine", "memory-backend=flash", *timing, "-kernel", str(boot_elf),
            "-serial", f"tcp:127.0.0.1:{port},server=on,wait=off,nodelay=on"]
