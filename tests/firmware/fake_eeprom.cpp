// The fake EEPROM: cells in RAM (host) or the ATmega328P's EEPROM (AVR), with power cuts and lost writes.
#include "fake_eeprom.h"

#ifdef __AVR__
#include <avr/eeprom.h>
#endif

FakeEeprom fake_ee;

#ifdef __AVR__
uint8_t fake_eeprom_peek(uint16_t addr) { return eeprom_read_byte((const uint8_t*)addr); }
void fake_eeprom_poke(uint16_t addr, uint8_t value) { eeprom_write_byte((uint8_t*)addr, value); }
#else
static uint8_t cells[SNAIL_EEPROM_SIZE];
uint8_t fake_eeprom_peek(uint16_t addr) { return cells[addr]; }
void fake_eeprom_poke(uint16_t addr, uint8_t value) { cells[addr] = value; }
#endif

void fake_eeprom_rearm(void) {
  fake_ee.updates = 0;
  fake_ee.writes = 0;
  fake_ee.power_writes = -1;
  fake_ee.drop_write = -1;
  fake_ee.on_write = 0;
}

void fake_eeprom_erase(void) {
  for (uint16_t i = 0; i < SNAIL_EEPROM_SIZE; i++) {
    if (fake_eeprom_peek(i) != 0xFF) fake_eeprom_poke(i, 0xFF);
  }
  fake_eeprom_rearm();
}

static uint8_t fake_read(void*, uint16_t addr) { return addr < SNAIL_EEPROM_SIZE ? fake_eeprom_peek(addr) : 0xFF; }

static void fake_update(void*, uint16_t addr, uint8_t value) {
  fake_ee.updates++;
  if (addr >= SNAIL_EEPROM_SIZE || fake_eeprom_peek(addr) == value) return;
  if (fake_ee.power_writes == 0) return;  // no power: nothing is written any more
  if (fake_ee.power_writes > 0) fake_ee.power_writes--;
  if ((int32_t)fake_ee.writes != fake_ee.drop_write) fake_eeprom_poke(addr, value);
  fake_ee.writes++;
  if (fake_ee.on_write) fake_ee.on_write();
}

const Eeprom fake_eeprom = {fake_read, fake_update, 0};
