// Corrects simavr 1.6's Timer1 waveform mode table (issue #579) before the firmware runs.
#ifndef TIMER_FIX_H
#define TIMER_FIX_H

#include "sim_avr.h"

// Files Timer1 mode 14 (fast PWM, TOP = ICR1) under the fast-PWM kind; 0 if patched, -1 if no timer '1'.
int timer_fix_mode14(avr_t *avr);

// Makes OC1A/OC1B (D9/D10) fall to their PORTB level when the firmware disconnects them (COM1x1 cleared),
// as the hardware does; simavr leaves the pin at its last compare-output level. 0 if hooked.
int timer_fix_disconnect(avr_t *avr);

#endif
