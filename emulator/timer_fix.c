// Two corrections of simavr 1.6's Timer1. It lists mode 14 as phase-correct PWM, so OCR1x writes never
// reach the pins (mode 14 is fast PWM with TOP = ICR1, what AVR_TIMER_WGM_ICFASTPWM() declares upstream);
// and when COM1x is cleared it leaves OC1x at its last level, where the pin falls back to PORTB.
#include "timer_fix.h"

#include <string.h>

#include "avr_ioport.h"
#include "avr_timer.h"
#include "sim_io.h"

#define TCCR1A_ADDR 0x80   // ATmega328P
#define COM1A1_BIT 7
#define COM1B1_BIT 5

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

static void on_tccr1a(struct avr_irq_t *irq, uint32_t value, void *param)
{
	avr_t *avr = param;
	(void)irq;
	uint8_t port = avr->data[0x25];   // PORTB (ATmega328P)
	static const int pins[2] = {IOPORT_IRQ_PIN1, IOPORT_IRQ_PIN2};
	static const int com_bits[2] = {COM1A1_BIT, COM1B1_BIT};
	for (int ch = 0; ch < 2; ch++) {
		if (value & (1u << com_bits[ch]))
			continue;   // connected: the timer drives the pin
		avr_irq_t *pin = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), pins[ch]);
		uint32_t level = (port >> (pins[ch] - IOPORT_IRQ_PIN0)) & 1u;
		if (pin && pin->value != level)
			avr_raise_irq(pin, level);
	}
}

int timer_fix_disconnect(avr_t *avr)
{
	avr_irq_t *irq = avr_iomem_getirq(avr, TCCR1A_ADDR, NULL, AVR_IOMEM_IRQ_ALL);
	if (!irq)
		return -1;
	avr_irq_register_notify(irq, on_tccr1a, avr);
	return 0;
}
