// Stamps every edge on D9 (OC1A) and D10 (OC1B) with the CPU cycle and groups them into servo frames.
#ifndef PIN_TIMING_H
#define PIN_TIMING_H

#include <stdint.h>

#include "protocol.h"  // SNAIL_FRAME_US, the servo frame (firmware/snailfw, generated)
#include "sim_avr.h"

#define PIN_TIMING_CHANNELS 2

// Receives one finished frame: its first rising edge and each channel's high time, in cycles.
typedef void (*frame_sink_t)(void *ctx, uint64_t start_cycle, const uint32_t high_cycles[2]);

typedef struct pin_timing_t {
	avr_t *avr;
	frame_sink_t sink;
	void *ctx;
	uint64_t frame_cycles;       /* nominal servo frame length */
	int open;                    /* a frame has started and is not yet reported */
	uint64_t frame_start;
	uint32_t high[PIN_TIMING_CHANNELS];
	int level[PIN_TIMING_CHANNELS];
	uint64_t rise[PIN_TIMING_CHANNELS];
} pin_timing_t;

// Hooks port B pins 1 and 2; every finished frame goes to sink(ctx, ...).
void pin_timing_attach(pin_timing_t *t, avr_t *avr, frame_sink_t sink, void *ctx);

// Reports the open frame once a whole frame has passed with both pins low (pulses stopped).
void pin_timing_poll(pin_timing_t *t);

#endif
