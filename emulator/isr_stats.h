// Cycle counts of one interrupt vector's handler, from the vector being taken to the end of its RETI.
#ifndef ISR_STATS_H
#define ISR_STATS_H

#include <stdint.h>
#include <stdio.h>

#include "sim_avr.h"

#define ISR_TIMER1_OVF_VECTOR 13u /* ATmega328P TIMER1_OVF_vect: byte address 13 * 4 = 0x34 */
#define ISR_RESPONSE_CYCLES 4u    /* the hardware's interrupt response (PC push), not charged by simavr */

typedef struct isr_stats_t {
	avr_t *avr;
	uint8_t vector;
	int running;          /* between the vector taken and its RETI */
	uint64_t entry_cycle; /* avr->cycle when simavr took the vector */
	uint64_t count;
	uint64_t sum, min, max; /* per occurrence: ISR_RESPONSE_CYCLES + vector JMP + body + RETI */
} isr_stats_t;

// Hooks the vector's RUNNING irq (raised when simavr takes it, lowered at its RETI); 0, or -1 if the
// MCU has no such vector.
int isr_stats_attach(isr_stats_t *s, avr_t *avr, uint8_t vector);

// Writes "ISR <count> <min> <mean> <max>" (cycles; all 0 before the first occurrence) to out.
void isr_stats_report(const isr_stats_t *s, FILE *out);

#endif
