// The UNO around the ATmega328P: optiboot in the boot section, the UNO's fuses and lock bits (SPM
// cannot write the boot section), its resets (power-on, the DTR pulse when the port opens, the
// watchdog) and what the bootloader read.
#ifndef UNO_BOARD_H
#define UNO_BOARD_H

#include <stdint.h>
#include <stdio.h>

#include "sim_avr.h"

#define UNO_BOOTLOADER_HEX "optiboot_atmega328.hex"  /* default: beside the snail-emu program (make harness) */
#define UNO_FUSE_LOW 0xFFu   /* boards.txt uno.bootloader.low_fuses: 16 MHz crystal, SUT 65 ms */
#define UNO_FUSE_HIGH 0xDEu  /* BOOTSZ = 256 words (512 bytes at 0x7E00), BOOTRST: reset starts the bootloader */
#define UNO_FUSE_EXT 0xFDu   /* brown-out at 2.7 V */
#define UNO_LOCK_BITS 0x0Fu  /* boards.txt uno.bootloader.lock_bits, set after the bootloader is burnt (unlock
                                0x3F): BLB1 mode 3 (BLB12 = BLB11 = 0: SPM cannot write the boot section), BLB0
                                mode 1 (the application section is free), LB mode 1 */
#define UNO_BOOT_START 0x7E00u   /* where BOOTSZ of UNO_FUSE_HIGH puts the boot section */
#define UNO_RESET_HOLD_US 65000u   /* start-up time after an external reset (SUT_CKSEL = 11_1111: 14 CK + 65 ms) */
#define UNO_BOOT_LOG_BYTES 64u

typedef struct uno_board_t {
	avr_t *avr;
	FILE *log;                     /* RESET and BOOT lines */
	uint32_t hold_cycles;          /* held in reset this long after an external reset */
	uint64_t hold_until;           /* the CPU runs again at this cycle */
	int external;                  /* the reset in progress is the DTR pulse */
	int in_boot;                   /* since the last external reset, the CPU has not left the boot section */
	int halted;                    /* the CPU crashed: it stays halted until the next external reset */
	uint64_t boot_read;            /* bytes the bootloader read from UDR0 since then */
	uint64_t boot_lost;            /* bytes that reached the UART while it was held in reset or off */
	uint8_t boot_bytes[UNO_BOOT_LOG_BYTES];
	void (*core_reset)(avr_t *avr);/* the core's own reset hook, which ours wraps */
	avr_io_read_t udr_read;        /* simavr's UDR0 read handler, which ours wraps */
	void *udr_param;
	struct avr_flash_t *flash;     /* simavr's self-programming module, whose SPM handler ours wraps */
	int (*flash_ioctl)(struct avr_io_t *io, uint32_t ctl, void *param);
	uint64_t spm_refused;          /* SPM erases and writes the fuses and lock bits did not let through */
	void (*on_reset)(void *ctx);   /* told after every reset (the pty bridge reopens its input) */
	void *on_reset_ctx;
} uno_board_t;

// Loads the bootloader's Intel hex into the boot section, sets the UNO fuses and lock bits, BOOTRST and a
// power-on reset (MCUSR = PORF); from then on an SPM does what the chip lets it (see uno_board.c); later
// resets and boots are logged to `log`. 0, or -1 with a message on stderr.
int uno_board_attach(uno_board_t *u, avr_t *avr, const char *bootloader_hex, uint32_t hold_us, FILE *log);

// Writes the RESET line of the power-on (once the log's reader knows the pty).
void uno_board_report_power_on(uno_board_t *u);

// The DTR pulse: resets the chip now with MCUSR = EXTRF and holds it in reset for hold_us.
void uno_board_external_reset(uno_board_t *u);

// The cycle up to which the chip is held in reset or halted (<= avr->cycle when it runs).
uint64_t uno_board_held_until(const uno_board_t *u);

// The CPU crashed (an empty flash slides into the bootloader, which jumps back to 0 each time with
// its stack growing until simavr gives up): on a board that is no end, so it halts until the next
// external reset, with a line "HALT <cycle> crashed".
void uno_board_halt(uno_board_t *u);

// Called between runs: reports the CPU leaving the boot section (one BOOT line).
void uno_board_poll(uno_board_t *u);

// CRC-32 of the application section (flash below the boot section) and the length up to its last
// programmed (non-0xFF) byte.
void uno_board_app_flash(const avr_t *avr, uint32_t *crc32, uint32_t *used);

// CRC-32 of the boot section (0x7E00 to the end of the flash), where optiboot lives.
uint32_t uno_board_boot_flash(const avr_t *avr);

#endif
