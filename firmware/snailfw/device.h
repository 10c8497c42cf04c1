// The request dispatcher: one message in, a status and the reply fields out; power-up from the EEPROM.
#ifndef SNAILFW_DEVICE_H
#define SNAILFW_DEVICE_H

#include <stdint.h>

#include "imu.h"
#include "link.h"
#include "player.h"
#include "slip.h"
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
  Imu imu;                       // the accelerometer (state NONE until imu_probe finds one)
  Slip slip;                     // the slip detector and the feedback (FEEDBACK)
  uint8_t frame_run[2];          // the frames computed last [0] and the one before [1]: 1 if RUN
  uint16_t frame_phase[2];       // and their tail phase, 2^-16 cycle
  uint8_t feedback[SNAIL_FEEDBACK_REQ_SIZE];  // the last FEEDBACK accepted with a mode other than off (SAVE keeps it)
};

// Power-up state: no table, player IDLE, no EEPROM, boot NONE; counters is the link whose counters
// STATUS reports.
void device_init(Device* dev, const LinkCounters* counters);
// Power-up from the EEPROM (after device_init): remembers eeprom, loads a saved record that passes
// every check into the table in use (boot LOADED) and STARTs it when its autorun flag is set (boot
// AUTORUN); CORRUPT or NONE otherwise. reset_faults (SNAIL_FAULT_WATCHDOG or 0) shows in STATUS.
void device_boot(Device* dev, const Eeprom* eeprom, uint8_t reset_faults);
// After each frame the player computed (next_frame_refill returned 1; run: the player was in RUN, pos: its
// phase then): feeds the readings of the 20 ms just ended, with the phase of the frame the interrupt took at
// their start (computed two frames before), to the slip detector, and in mode adapt applies the controller's
// step as LIVE applies one. A lost sensor turns the feedback off.
void device_frame(Device* dev, uint8_t run, uint32_t pos);

// A LinkHandler (ctx is the Device): executes msg with its payload, writes status and reply
// fields to body and returns their length.
uint8_t device_handle(void* ctx, uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body);

#endif  // SNAILFW_DEVICE_H
