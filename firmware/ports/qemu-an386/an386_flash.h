/* an386_flash.h - the parameter store's flash pages, emulated in memory with NOR rules:
 * erase sets a page to 0xFF, programming works on erased 8-byte double-words only (as
 * on the STM32G4, whose PROGERR this mirrors with CG_HAL_EIO). The pages live outside
 * the ELF image (.flashstore), so they survive a warm reset (the firmware's own reset
 * request, the watchdog). Where: the plain image (an386.ld) keeps them in SSRAM1, which
 * every QEMU start erases (a power cycle with erased flash); the images behind the
 * bootloader (an386_slot.ld) keep them in the file-backed PSRAM after slot 1, which a
 * QEMU restart on the same file keeps (a power cycle with flash). */
#ifndef AN386_FLASH_H
#define AN386_FLASH_H

#include <stdint.h>

#define AN386_FLASH_PAGE_SIZE 2048u
#define AN386_FLASH_PAGE_COUNT 4u

/* Power-on: erase every page unless the store was already formatted before a warm reset. */
void an386_flash_init(void);
/* HAL contract (cg_hal.h): erase page p. */
int an386_flash_erase(uint32_t p);
/* HAL contract: program n bytes at page p offset off (multiples of 8, erased bytes). */
int an386_flash_write(uint32_t p, uint32_t off, const void *src, uint32_t n);
/* HAL contract: read n bytes at page p offset off. */
int an386_flash_read(uint32_t p, uint32_t off, void *dst, uint32_t n);

#endif /* AN386_FLASH_H */
