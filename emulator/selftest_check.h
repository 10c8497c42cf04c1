// The harness self-test: runs the self-test firmware and checks that every OCR1A/OCR1B update
// reaches D9/D10 with the exact width, frame after frame.
#ifndef SELFTEST_CHECK_H
#define SELFTEST_CHECK_H

#include <stdio.h>

#include "sim_avr.h"

// Runs the loaded self-test firmware for about 2 s of emulated time and checks the measured
// frames against selftest_pulse_ticks(); prints PASS or the first mismatch to out; 0 if it passed.
int selftest_run(avr_t *avr, FILE *out);

#endif
