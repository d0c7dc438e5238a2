/* boot_an386_layout.h - where the bootloader and the application meet on QEMU mps2-an386.
 *
 *   0x00000000  bootloader image (SSRAM1; QEMU loads it with -kernel at every start,
 *               like a write-protected boot sector; the region below cannot reach it)
 *   0x21000000  boot region in PSRAM (16 MiB, QEMU's "mps.ram"): run QEMU with
 *               -object memory-backend-file,id=fl,mem-path=FLASH_FILE,size=16M,share=on
 *               -machine memory-backend=fl, and every write lands in FLASH_FILE (a
 *               killed QEMU loses nothing already written: power loss, not erasure)
 *       + 0x000000  2 log pages of 2 KiB
 *       + 0x001000  slot 0, 256 KiB (128 pages)   application linked by an386_slot0.ld
 *       + 0x041000  slot 1, 256 KiB               application linked by an386_slot1.ld
 *       + 0x081000  the application's parameter-store pages (FLASHSTORE of
 *                   an386_slot.ld, 64 KiB): past BOOT_AN386_PAGES, so the bootloader
 *                   never erases them, and in the file, so they survive a power cycle
 *   0x203FFF00  reset handoff word (top of SSRAM2/3, outside both images' RAM): the
 *               application writes BOOT_AN386_STAY before it resets to ask the
 *               bootloader to stay; the bootloader clears it.
 * An application's vector table is BOOT_AN386_VECTOR_OFFSET into its slot (the 64-byte
 * header padded to VTOR's alignment). */
#ifndef BOOT_AN386_LAYOUT_H
#define BOOT_AN386_LAYOUT_H

#include <stdint.h>

#define BOOT_AN386_REGION 0x21000000u
#define BOOT_AN386_PAGE 2048u
#define BOOT_AN386_SLOT_PAGES 128u
#define BOOT_AN386_PAGES (2u + 2u * BOOT_AN386_SLOT_PAGES)
#define BOOT_AN386_SLOT0 (BOOT_AN386_REGION + 2u * BOOT_AN386_PAGE)
#define BOOT_AN386_SLOT1 (BOOT_AN386_SLOT0 + BOOT_AN386_SLOT_PAGES * BOOT_AN386_PAGE)
#define BOOT_AN386_APP_STORE (BOOT_AN386_REGION + BOOT_AN386_PAGES * BOOT_AN386_PAGE)
#define BOOT_AN386_VECTOR_OFFSET 0x200u
#define BOOT_AN386_BOARD_ID 0x47u
#define BOOT_AN386_HANDOFF (*(volatile uint32_t *)0x203FFF00u)
#define BOOT_AN386_STAY 0xB007B007u

#endif /* BOOT_AN386_LAYOUT_H */
