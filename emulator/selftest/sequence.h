// The pulse sequence the self-test firmware plays and the harness self-test expects.
#ifndef SELFTEST_SEQUENCE_H
#define SELFTEST_SEQUENCE_H

#include <stdint.h>

// Pulse width in ticks (0.5 us) of channel ch (0 = D9, 1 = D10) in sequence frame k:
// a different width almost every frame, always within 1500..4500 ticks.
static inline uint16_t selftest_pulse_ticks(uint8_t ch, uint16_t k)
{
	uint32_t kk = k;
	if (ch == 0)
		return (uint16_t)(1500u + (kk * 397u) % 3001u);
	return (uint16_t)(4500u - (kk * 211u) % 3001u);
}

#endif
