// Shared by the store suites: two tables, SAVE / FORGET requests, power-ups on the fake EEPROM.
#ifndef SNAILFW_TEST_STORE_FIXTURE_H
#define SNAILFW_TEST_STORE_FIXTURE_H

#include <stdint.h>

#include "fixture.h"

// Table A: 8 samples, 16 frames a cycle, home (2000, 3000). Table B: 12 samples, other limits,
// home and samples throughout.
extern const TableSpec sx_spec_a;
extern const TableSpec sx_spec_b;

// Sample k of channel ch of table A (1/8 tick).
uint16_t sx_ramp_samples(const void* ctx, uint8_t ch, uint8_t k);
// SAVE(autorun, cycles) through the dispatcher; returns the status, *saved the reply's saved_crc32.
uint8_t sx_save(uint8_t autorun, uint32_t cycles, uint32_t* saved);
// FORGET through the dispatcher; returns the status.
uint8_t sx_forget(void);
// The STATUS reply fields (checks the status is OK); valid until the next call.
const uint8_t* sx_status_fields(void);
// Prints "  at <where>" after a failed check (an address or a write index).
void sx_say_at(uint32_t where);
// A power-up on what the fake EEPROM holds: fx_reset, then device_boot with reset_faults.
void sx_reboot(uint8_t reset_faults);
// A power-up, STOP (an autorun would make COMMIT BUSY), then an upload of spec; returns its CRC-32.
uint32_t sx_boot_and_upload(const TableSpec* spec);
// True when the table in use is exactly spec's bytes.
bool sx_in_use_is(const TableSpec* spec);
// Ticks the player `frames` times; the CRC-32 of the pulses (0, 0 for a frame without pulses).
uint32_t sx_pulse_hash(uint16_t frames);
// Checks what a NONE or CORRUPT power-up leaves: no table, no pulses, nothing saved, START NO_TABLE.
void sx_check_nothing_loaded(void);

#endif  // SNAILFW_TEST_STORE_FIXTURE_H
