// EEPROM access through avr-libc (EEAR/EEDR/EECR); the main loop's frame work runs while a write is busy.
#include "hw_eeprom.h"

#include <avr/eeprom.h>

#include "hw_watchdog.h"

static void (*busy_hook)(void*);
static void* busy_ctx;

void eeprom_set_busy_hook(void (*hook)(void* ctx), void* ctx) {
  busy_hook = hook;
  busy_ctx = ctx;
}

// Waits for the write in progress (3.3 ms on hardware), running the busy hook meanwhile.
static void wait_ready(void) {
  while (!eeprom_is_ready()) {
    watchdog_feed();
    if (busy_hook) busy_hook(busy_ctx);
  }
}

static uint8_t hw_read(void*, uint16_t addr) {
  wait_ready();
  return eeprom_read_byte((const uint8_t*)addr);
}

static void hw_update(void*, uint16_t addr, uint8_t value) {
  wait_ready();
  eeprom_update_byte((uint8_t*)addr, value);
  watchdog_feed();
}

const Eeprom eeprom_hw = {hw_read, hw_update, 0};
