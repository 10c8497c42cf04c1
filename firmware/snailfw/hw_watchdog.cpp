// Watchdog registers: MCUSR saved and the watchdog disabled in .init3, WDTO_250MS, wdr.
#include "hw_watchdog.h"

#include <avr/io.h>
#include <avr/wdt.h>

// MCUSR as it was at reset; .noinit, so the C runtime's .bss clearing does not erase it.
static uint8_t reset_mcusr __attribute__((section(".noinit")));

// Runs before main and before .data/.bss are set up (avr-libc's recommended place): after a
// watchdog reset the watchdog stays on at its shortest timeout (16 ms), which would keep resetting
// the MCU during start-up. WDRF must be cleared before WDE can be.
extern "C" void watchdog_off_at_reset(void) __attribute__((naked, used, section(".init3")));
extern "C" void watchdog_off_at_reset(void) {
  reset_mcusr = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

uint8_t watchdog_caused_reset(void) { return (reset_mcusr & (1 << WDRF)) != 0; }

void watchdog_start(void) { wdt_enable(WDTO_250MS); }

void watchdog_feed(void) { wdt_reset(); }

#ifdef SNAILFW_TEST_HOOKS
void watchdog_hang(void) {
  for (;;) {
  }
}
#endif
