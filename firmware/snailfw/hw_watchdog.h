// The AVR watchdog: off early at boot (the reset cause kept), 250 ms once set up, fed by the main loop.
#ifndef SNAILFW_HW_WATCHDOG_H
#define SNAILFW_HW_WATCHDOG_H

#include <stdint.h>

// 1 if the watchdog caused the last reset (MCUSR.WDRF, saved and cleared in .init3 before main).
uint8_t watchdog_caused_reset(void);
// Starts the watchdog in system-reset mode with a 250 ms timeout (WDTO_250MS).
void watchdog_start(void);
// Feeds the watchdog (wdr); the main loop calls it every pass, the EEPROM layer after every byte.
void watchdog_feed(void);
#ifdef SNAILFW_TEST_HOOKS
// TEST_HANG: loops forever with interrupts on (pulses continue) until the watchdog resets the MCU.
void watchdog_hang(void) __attribute__((noreturn));
#endif

#endif  // SNAILFW_HW_WATCHDOG_H
