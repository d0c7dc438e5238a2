/* an386_slot.ld - the QEMU mps2-an386 application linked behind the bootloader, for the
 * slot at __cg_slot_base (set by an386_slot0.ld / an386_slot1.ld). The boot region
 * (firmware/boot/ports/qemu-an386/boot_an386_layout.h) is in PSRAM at 0x21000000, which
 * QEMU backs with the flash file: 2 log pages, then two 256 KiB slots. The slot's first
 * 64 bytes are the image header; the vector table is 0x200 into the slot (VTOR's
 * alignment), then the code. The parameter-store pages (.flashstore) follow slot 1 in
 * the same file-backed PSRAM (BOOT_AN386_APP_STORE), outside the bootloader's pages (it
 * never erases past BOOT_AN386_PAGES), so a power cycle (QEMU killed and restarted on
 * the file) keeps them as a board's flash does. RAM as an386.ld, minus its top 256
 * bytes: the reset handoff word between application and bootloader lives there,
 * outside both images. */
MEMORY
{
  FLASH (rx)      : ORIGIN = __cg_slot_base + 0x200, LENGTH = 0x00040000 - 0x200
  FLASHSTORE (rw) : ORIGIN = 0x21081000, LENGTH = 0x00010000
  RAM (rw)        : ORIGIN = 0x20000000, LENGTH = 0x00400000 - 0x100
}

CG_STACK_SIZE = 0x4000;
INCLUDE cm4_sections.ld

SECTIONS
{
  .flashstore (NOLOAD) : { KEEP(*(.flashstore)) } > FLASHSTORE
}

/* boot_an386_layout.h: the region ends after slot 1 at 0x21081000 */
ASSERT(ORIGIN(FLASHSTORE) >= 0x21000000 + (2 + 2 * 128) * 2048,
       "an386_slot.ld: the parameter pages overlap the bootloader's region")
