// simavr 1.6 lists Timer1 mode 14 as phase-correct PWM, so OCR1x writes never reach the pins;
// mode 14 is fast PWM with TOP = ICR1 (what AVR_TIMER_WGM_ICFASTPWM() declares upstream).
#include "timer_fix.h"

#include <string.h>

#include "avr_timer.h"
#include "sim_io.h"

int timer_fix_mode14(avr_t *avr)
{
	for (avr_io_t *io = avr->io_port; io; io = io->next) {
		if (!io->kind || strcmp(io->kind, "timer") != 0)
			continue;
		avr_timer_t *timer = (avr_timer_t *)io;
		if (timer->name != '1')
			continue;
		timer->wgm_op[14].kind = avr_timer_wgm_fast_pwm;
		timer->wgm_op[14].top = avr_timer_wgm_reg_icr;
		return 0;
	}
	return -1;
}
