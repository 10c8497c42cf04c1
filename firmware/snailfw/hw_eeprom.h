// The ATmega328P's 1 KB EEPROM as the store's Eeprom: avr-libc byte reads and updates.
#ifndef SNAILFW_HW_EEPROM_H
#define SNAILFW_HW_EEPROM_H

#include "store.h"

// Reads with eeprom_read_byte; updates with eeprom_update_byte (which skips a byte that already
// holds the value; a write takes 3.3 ms) and feeds the watchdog after each byte.
extern const Eeprom eeprom_hw;

#endif  // SNAILFW_HW_EEPROM_H
