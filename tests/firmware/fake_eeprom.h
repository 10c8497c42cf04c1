// A fake EEPROM for the store tests: counts its writes, loses power after N of them, or drops one.
#ifndef SNAILFW_TEST_FAKE_EEPROM_H
#define SNAILFW_TEST_FAKE_EEPROM_H

#include <stdint.h>

#include "store.h"

struct FakeEeprom {
  uint32_t updates;      // update calls
  uint32_t writes;       // bytes actually written (the cell held another value)
  int32_t power_writes;  // writes left before the power fails, then every update is lost (-1: never)
  int32_t drop_write;    // the index (0-based, among writes) of one write that is silently lost (-1: none)
  void (*on_write)(void);  // run after each byte written (0: none): what the time of a write lets happen
};

// Its state, and the Eeprom that reaches it. The cells are RAM on the host and the real EEPROM on
// the AVR (through avr-libc, in simavr), so that the store tests fit the AVR's 2 KB of RAM.
extern FakeEeprom fake_ee;
extern const Eeprom fake_eeprom;

// Every cell erased (0xFF), then fake_eeprom_rearm().
void fake_eeprom_erase(void);
// Counters cleared, power on for good, no dropped write; the cells are kept.
void fake_eeprom_rearm(void);
// The cell at addr, read directly (not counted).
uint8_t fake_eeprom_peek(uint16_t addr);
// Sets the cell at addr directly (not counted, whatever the power).
void fake_eeprom_poke(uint16_t addr, uint8_t value);

#endif  // SNAILFW_TEST_FAKE_EEPROM_H
