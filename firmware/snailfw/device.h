// The request dispatcher: one message in, a status and the reply fields out; power-up from the EEPROM.
#ifndef SNAILFW_DEVICE_H
#define SNAILFW_DEVICE_H

#include <stdint.h>

#include "link.h"
#include "player.h"
#include "store.h"
#include "table.h"

struct Device {
  TableStore tables;
  Player player;                 // also driven by the frame interrupt (player_tick)
  uint8_t link_faults;           // SNAIL_FAULT_RX_OVERFLOW once the receive ring lost a byte
  uint8_t reset_faults;          // SNAIL_FAULT_WATCHDOG when the watchdog caused the last reset
  const LinkCounters* counters;  // reported by STATUS
  const Eeprom* eeprom;          // where SAVE writes (0: none, SAVE and FORGET give EEPROM_FAIL)
  uint8_t boot;                  // SNAIL_BOOT_*: what power-up made of the saved record
  uint8_t saved_autorun;         // the valid saved record's autorun flag, 0 if none
  uint32_t saved_crc32;          // the valid saved record's table CRC-32, 0 if none
  uint8_t hang;                  // 1 after TEST_HANG (SNAILFW_TEST_HOOKS builds): the main loop hangs
};

// Power-up state: no table, player IDLE, no EEPROM, boot NONE; counters is the link whose counters
// STATUS reports.
void device_init(Device* dev, const LinkCounters* counters);
// Power-up from the EEPROM (after device_init): remembers eeprom, loads a saved record that passes
// every check into the table in use (boot LOADED) and STARTs it when its autorun flag is set (boot
// AUTORUN); CORRUPT or NONE otherwise. reset_faults (SNAIL_FAULT_WATCHDOG or 0) shows in STATUS.
void device_boot(Device* dev, const Eeprom* eeprom, uint8_t reset_faults);
// A LinkHandler (ctx is the Device): executes msg with its payload, writes status and reply
// fields to body and returns their length.
uint8_t device_handle(void* ctx, uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body);

#endif  // SNAILFW_DEVICE_H
