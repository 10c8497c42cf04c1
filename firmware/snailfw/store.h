// The saved table: the EEPROM record of PROTOCOL.md, written so that a power cut leaves the old record or none.
#ifndef SNAILFW_STORE_H
#define SNAILFW_STORE_H

#include <stdint.h>

#include "config.h"

// The value of a cleared magic byte (the erased state of an EEPROM cell).
#define STORE_MAGIC_CLEARED 0xFF
#define STORE_FLAG_AUTORUN 0x01

// The EEPROM as the store sees it (the AVR's in hw_eeprom.cpp, a RAM fake in the tests).
struct Eeprom {
  uint8_t (*read)(void* ctx, uint16_t addr);                // the byte at addr
  void (*update)(void* ctx, uint16_t addr, uint8_t value);  // writes value unless addr holds it
  void* ctx;
};

// What a record that passed its checks says.
struct StoredRecord {
  uint8_t autorun;       // 1: play the table at power-up
  uint32_t cycles;       // autorun cycles, 0 = until STOP
  uint16_t length;       // table bytes (header and body)
  uint32_t table_crc32;  // CRC-32 of the table bytes, as read back
  uint8_t feedback;      // 1: a record of version_feedback, the feedback block after the table passed its CRC-16
  uint16_t feedback_crc16;  // that block's CRC-16
};

// FEEDBACK's request payload as the feedback block stores it.
#define STORE_FEEDBACK_BYTES (SNAIL_EEPROM_FEEDBACK_BLOCK_SIZE - 2)

// Checks the record's magic, version, record_crc16, length (20 + 4N, within the table capacity) and
// the CRC-32 of its table bytes: SNAIL_BOOT_NONE (no magic), SNAIL_BOOT_LOADED (fills *rec) or
// SNAIL_BOOT_CORRUPT; a record of version_feedback also needs its feedback block's CRC-16 right. The table's header
// and sample checks are the table module's (table_install).
uint8_t store_check(const Eeprom* ee, StoredRecord* rec);
// Copies the feedback block's STORE_FEEDBACK_BYTES (FEEDBACK's payload) of a record whose table has len bytes.
void store_read_feedback(const Eeprom* ee, uint16_t len, uint8_t* dst);
// Copies len table bytes of the record (from table_offset) to dst.
void store_read_table(const Eeprom* ee, uint8_t* dst, uint16_t len);
// The CRC-32 of the len bytes at table_offset, read from the EEPROM.
uint32_t store_table_crc32(const Eeprom* ee, uint16_t len);
// SAVE: writes the record of table (len bytes, CRC-32 crc32) in PROTOCOL.md's order (magic cleared,
// the table at table_offset, then, with feedback (STORE_FEEDBACK_BYTES, or 0 for none), the feedback block, bytes
// 1..15, the magic; bytes that hold their value already are skipped), then reads it back: *readback is the CRC-32
// of the table bytes read back. OK when the record passes store_check with that CRC-32 equal to crc32 and the
// same length, autorun, cycles and feedback block; else EEPROM_FAIL.
uint8_t store_save(const Eeprom* ee, const uint8_t* table, uint16_t len, uint32_t crc32, uint8_t autorun,
                   uint32_t cycles, const uint8_t* feedback, uint32_t* readback);
// Clears the magic byte: no record any more.
void store_forget(const Eeprom* ee);

#endif  // SNAILFW_STORE_H
