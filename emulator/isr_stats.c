// Interrupt handler timing through simavr's per-vector RUNNING irq.
//
// simavr 1.6 raises RUNNING when it takes the vector (PC pushed, PC = vector address) without
// charging any cycles for it, and lowers it while executing RETI, before RETI's own cycles are
// added. The end of RETI is caught by a one-cycle timer, which fires right after that instruction.
// An occurrence is therefore counted as: 4 (hardware interrupt response) + the cycles simavr runs
// from the vector (its JMP, 3) through the end of RETI (4). The 4 extra cycles the hardware adds
// when the interrupt wakes the CPU from sleep are not included.
#include "isr_stats.h"

#include <string.h>

#include "sim_cycle_timers.h"
#include "sim_interrupts.h"
#include "sim_irq.h"

static avr_cycle_count_t on_reti_done(avr_t *avr, avr_cycle_count_t when, void *param)
{
	isr_stats_t *s = param;
	uint64_t cycles = ISR_RESPONSE_CYCLES + (avr->cycle - s->entry_cycle);
	(void)when;
	if (s->count == 0 || cycles < s->min)
		s->min = cycles;
	if (cycles > s->max)
		s->max = cycles;
	s->sum += cycles;
	s->count++;
	return 0;
}

static void on_running(struct avr_irq_t *irq, uint32_t value, void *param)
{
	isr_stats_t *s = param;
	(void)irq;
	if (value) {
		s->running = 1;
		s->entry_cycle = s->avr->cycle;
	} else if (s->running) {
		s->running = 0;
		avr_cycle_timer_register(s->avr, 1, on_reti_done, s);
	}
}

int isr_stats_attach(isr_stats_t *s, avr_t *avr, uint8_t vector)
{
	memset(s, 0, sizeof(*s));
	s->avr = avr;
	s->vector = vector;
	avr_irq_t *irq = avr_get_interrupt_irq(avr, vector);
	if (!irq)
		return -1;
	avr_irq_register_notify(irq + AVR_INT_IRQ_RUNNING, on_running, s);
	return 0;
}

void isr_stats_report(const isr_stats_t *s, FILE *out)
{
	double mean = s->count ? (double)s->sum / (double)s->count : 0.0;
	fprintf(out, "ISR %llu %llu %.1f %llu\n", (unsigned long long)s->count,
			(unsigned long long)s->min, mean, (unsigned long long)s->max);
}
