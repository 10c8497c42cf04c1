// Corrects simavr 1.6's watchdog, which ignores a new prescaler written with the WDCE sequence until
// the next WDR (it compares the new WDP bits with themselves), so optiboot's 16 ms exit took 1 s.
#ifndef WATCHDOG_FIX_H
#define WATCHDOG_FIX_H

#include "sim_avr.h"

// Wraps the WDTCSR write handler: a timed write that changes WDP restarts the watchdog's count with
// the new timeout, as if a WDR followed it (hardware keeps counting from the last WDR: the same to
// within the time since then). 0, or -1 if simavr has no WDTCSR handler.
int watchdog_fix_prescaler(avr_t *avr);

#endif
