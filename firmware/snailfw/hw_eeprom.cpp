// EEPROM access through avr-libc (EEAR/EEDR/EECR), feeding the watchdog while a SAVE writes.
#include "hw_eeprom.h"

#include <avr/eeprom.h>

#include "hw_watchdog.h"

static uint8_t hw_read(void*, uint16_t addr) { return eeprom_read_byte((const uint8_t*)addr); }

static void hw_update(void*, uint16_t addr, uint8_t value) {
  eeprom_update_byte((uint8_t*)addr, value);
  watchdog_feed();
}

const Eeprom eeprom_hw = {hw_read, hw_update, 0};
