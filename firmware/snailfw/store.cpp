// The EEPROM record of the saved table: checked field by field at power-up, written in a power-cut-safe order.
#include "store.h"

#include "crc.h"
#include "le_bytes.h"

static uint8_t at(const Eeprom* ee, uint16_t addr) { return ee->read(ee->ctx, addr); }

static void read_bytes(const Eeprom* ee, uint16_t addr, uint8_t* dst, uint16_t len) {
  for (uint16_t i = 0; i < len; i++) dst[i] = at(ee, (uint16_t)(addr + i));
}

uint32_t store_table_crc32(const Eeprom* ee, uint16_t len) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc32_update(crc, at(ee, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + i)));
  return crc32_final(crc);
}

uint8_t store_check(const Eeprom* ee, StoredRecord* rec) {
  uint8_t head[SNAIL_EEPROM_RECORD_SIZE];
  read_bytes(ee, 0, head, sizeof head);
  if (head[SNAIL_EEPROM_REC_MAGIC] != SNAIL_EEPROM_MAGIC) return SNAIL_BOOT_NONE;
  uint8_t version = head[SNAIL_EEPROM_REC_VERSION];
  if (version != SNAIL_EEPROM_VERSION && version != SNAIL_EEPROM_VERSION_FEEDBACK) return SNAIL_BOOT_CORRUPT;
  if (crc16(head, SNAIL_EEPROM_REC_RECORD_CRC16) != le_u16(head + SNAIL_EEPROM_REC_RECORD_CRC16)) {
    return SNAIL_BOOT_CORRUPT;
  }
  uint8_t samples = at(ee, SNAIL_EEPROM_TABLE_OFFSET + SNAIL_HDR_SAMPLES);
  uint16_t length = le_u16(head + SNAIL_EEPROM_REC_LENGTH);
  if (samples > SNAILFW_TABLE_CAPACITY || length != SNAIL_TABLE_HEADER_SIZE + 4u * samples) {
    return SNAIL_BOOT_CORRUPT;
  }
  uint32_t table_crc = store_table_crc32(ee, length);
  if (table_crc != le_u32(head + SNAIL_EEPROM_REC_TABLE_CRC32)) return SNAIL_BOOT_CORRUPT;
  rec->feedback = version == SNAIL_EEPROM_VERSION_FEEDBACK;
  rec->feedback_crc16 = 0;
  if (rec->feedback) {
    uint16_t at_block = (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + length);
    uint16_t crc = CRC16_INIT;
    for (uint8_t i = 0; i < STORE_FEEDBACK_BYTES; i++) crc = crc16_update(crc, at(ee, (uint16_t)(at_block + i)));
    uint16_t stored = (uint16_t)(at(ee, (uint16_t)(at_block + STORE_FEEDBACK_BYTES)) |
                                 (at(ee, (uint16_t)(at_block + STORE_FEEDBACK_BYTES + 1)) << 8));
    if (crc != stored) return SNAIL_BOOT_CORRUPT;
    rec->feedback_crc16 = crc;
  }
  rec->autorun = head[SNAIL_EEPROM_REC_FLAGS] & STORE_FLAG_AUTORUN;
  rec->cycles = le_u32(head + SNAIL_EEPROM_REC_CYCLES);
  rec->length = length;
  rec->table_crc32 = table_crc;
  return SNAIL_BOOT_LOADED;
}

void store_read_feedback(const Eeprom* ee, uint16_t len, uint8_t* dst) {
  read_bytes(ee, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + len), dst, STORE_FEEDBACK_BYTES);
}

void store_read_table(const Eeprom* ee, uint8_t* dst, uint16_t len) {
  read_bytes(ee, SNAIL_EEPROM_TABLE_OFFSET, dst, len);
}

// Writes the record of table in PROTOCOL.md's power-cut-safe order. A function of its own, so that its
// 16-byte record image and store_check's are never on the stack together (SAVE while RUN: 242 B high-water).
static void write_record(const Eeprom* ee, const uint8_t* table, uint16_t len, uint32_t crc32, uint8_t autorun,
                         uint32_t cycles, const uint8_t* feedback) {
  uint8_t head[SNAIL_EEPROM_RECORD_SIZE];
  head[SNAIL_EEPROM_REC_MAGIC] = SNAIL_EEPROM_MAGIC;
  head[SNAIL_EEPROM_REC_VERSION] = feedback ? SNAIL_EEPROM_VERSION_FEEDBACK : SNAIL_EEPROM_VERSION;
  head[SNAIL_EEPROM_REC_FLAGS] = autorun ? STORE_FLAG_AUTORUN : 0;
  head[SNAIL_EEPROM_REC_RESERVED] = 0;
  le_put_u32(head + SNAIL_EEPROM_REC_CYCLES, cycles);
  le_put_u16(head + SNAIL_EEPROM_REC_LENGTH, len);
  le_put_u32(head + SNAIL_EEPROM_REC_TABLE_CRC32, crc32);
  crc16_append(head, SNAIL_EEPROM_REC_RECORD_CRC16);

  ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, STORE_MAGIC_CLEARED);
  for (uint16_t i = 0; i < len; i++) ee->update(ee->ctx, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + i), table[i]);
  if (feedback) {
    uint16_t at_block = (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + len);
    uint16_t crc = crc16(feedback, STORE_FEEDBACK_BYTES);
    for (uint8_t i = 0; i < STORE_FEEDBACK_BYTES; i++) ee->update(ee->ctx, (uint16_t)(at_block + i), feedback[i]);
    ee->update(ee->ctx, (uint16_t)(at_block + STORE_FEEDBACK_BYTES), (uint8_t)crc);
    ee->update(ee->ctx, (uint16_t)(at_block + STORE_FEEDBACK_BYTES + 1), (uint8_t)(crc >> 8));
  }
  for (uint8_t i = 1; i < SNAIL_EEPROM_RECORD_SIZE; i++) ee->update(ee->ctx, i, head[i]);
  ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, SNAIL_EEPROM_MAGIC);
}

uint8_t store_save(const Eeprom* ee, const uint8_t* table, uint16_t len, uint32_t crc32, uint8_t autorun,
                   uint32_t cycles, const uint8_t* feedback, uint32_t* readback) {
  write_record(ee, table, len, crc32, autorun, cycles, feedback);
  StoredRecord rec;
  if (store_check(ee, &rec) != SNAIL_BOOT_LOADED || rec.length != len) {
    *readback = store_table_crc32(ee, len);
    return SNAIL_ST_EEPROM_FAIL;
  }
  *readback = rec.table_crc32;  // store_check read the table bytes back
  uint8_t same = rec.table_crc32 == crc32 && rec.autorun == (autorun ? 1 : 0) && rec.cycles == cycles &&
                 rec.feedback == (feedback ? 1 : 0) &&
                 (!feedback || rec.feedback_crc16 == crc16(feedback, STORE_FEEDBACK_BYTES));
  return same ? SNAIL_ST_OK : SNAIL_ST_EEPROM_FAIL;
}

void store_forget(const Eeprom* ee) { ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, STORE_MAGIC_CLEARED); }
