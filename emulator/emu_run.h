// Runs the emulated MCU for a bounded number of cycles, sleeping firmware included.
#ifndef EMU_RUN_H
#define EMU_RUN_H

#include <stdint.h>

#include "sim_avr.h"

#define EMU_CPU_HZ 16000000u
#define EMU_CYCLES_PER_US (EMU_CPU_HZ / 1000000u)

// Loads an ELF as an ATmega328P at 16 MHz with a no-op sleep (time is the harness's business),
// patching the Timer1 mode-14 entry unless fix_timer1 is 0 and the watchdog's prescaler change always; NULL (message on stderr) on failure.
// elf_path NULL: an empty chip (every flash byte 0xFF), as it leaves the factory.
avr_t *emu_load(const char *elf_path, int fix_timer1, int verbose);

// Runs until avr->cycle >= end_cycle (a wake-up timer stops a sleeping CPU there);
// returns the final simavr state (cpu_Done or cpu_Crashed end the firmware).
int emu_run_until(avr_t *avr, uint64_t end_cycle);

// 1 if the state means the firmware will never run again.
int emu_state_is_final(int state);

#endif
