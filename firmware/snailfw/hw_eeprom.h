// The ATmega328P's 1 KB EEPROM as the store's Eeprom: avr-libc byte reads and updates.
#ifndef SNAILFW_HW_EEPROM_H
#define SNAILFW_HW_EEPROM_H

#include "store.h"

// Reads with eeprom_read_byte; updates with eeprom_update_byte (which skips a byte that already
// holds the value; a write takes 3.3 ms). While the EEPROM is busy with the previous write, both
// feed the watchdog and run the busy hook: the main loop's frame work goes on during a SAVE.
extern const Eeprom eeprom_hw;
// Sets the function run (with ctx) again and again while an EEPROM access waits for a write.
void eeprom_set_busy_hook(void (*hook)(void* ctx), void* ctx);

#endif  // SNAILFW_HW_EEPROM_H
