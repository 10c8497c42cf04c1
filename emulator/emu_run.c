// MCU loading and bounded running on top of libsimavr.
#include "emu_run.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "sim_elf.h"
#include "timer_fix.h"
#include "watchdog_fix.h"

static int log_level = LOG_ERROR;

static void log_to_stderr(avr_t *avr, const int level, const char *format, va_list ap)
{
	(void)avr;
	if (level <= log_level)
		vfprintf(stderr, format, ap);
}

static void sleep_not(avr_t *avr, avr_cycle_count_t how_long)
{
	(void)avr;
	(void)how_long;
}

static avr_cycle_count_t wake_up(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)avr;
	(void)when;
	(void)param;
	return 0;
}

avr_t *emu_load(const char *elf_path, int fix_timer1, int verbose)
{
	static elf_firmware_t fw;

	log_level = verbose ? LOG_TRACE : LOG_ERROR;
	avr_global_logger_set(log_to_stderr);
	memset(&fw, 0, sizeof(fw));
	if (elf_path && elf_read_firmware(elf_path, &fw) != 0) {
		fprintf(stderr, "snail-emu: cannot read firmware ELF %s\n", elf_path);
		return NULL;
	}
	avr_t *avr = avr_make_mcu_by_name("atmega328p");
	if (!avr) {
		fprintf(stderr, "snail-emu: simavr has no atmega328p core\n");
		return NULL;
	}
	avr_init(avr);
	avr->log = (uint8_t)log_level;
	strncpy(fw.mmcu, "atmega328p", sizeof(fw.mmcu) - 1);
	fw.frequency = EMU_CPU_HZ;
	if (elf_path)
		avr_load_firmware(avr, &fw);
	avr->frequency = EMU_CPU_HZ;
	avr->sleep = sleep_not;
	if (fix_timer1 && (timer_fix_mode14(avr) != 0 || timer_fix_disconnect(avr) != 0)) {
		fprintf(stderr, "snail-emu: no Timer1 found to patch\n");
		return NULL;
	}
	if (watchdog_fix_prescaler(avr) != 0) {
		fprintf(stderr, "snail-emu: no watchdog found to patch\n");
		return NULL;
	}
	return avr;
}

int emu_run_until(avr_t *avr, uint64_t end_cycle)
{
	int state = avr->state;
	if (avr->cycle >= end_cycle)
		return state;
	avr_cycle_timer_register(avr, end_cycle - avr->cycle, wake_up, NULL);
	while (avr->cycle < end_cycle) {
		state = avr_run(avr);
		if (emu_state_is_final(state))
			break;
	}
	return state;
}

int emu_state_is_final(int state)
{
	return state == cpu_Done || state == cpu_Crashed;
}
