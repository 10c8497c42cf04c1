// The EEPROM record of the saved table: checked field by field at power-up, written in a power-cut-safe order.
#include "store.h"

#include "crc.h"
#include "le_bytes.h"

static uint8_t at(const Eeprom* ee, uint16_t addr) { return ee->read(ee->ctx, addr); }

static uint16_t at_u16(const Eeprom* ee, uint16_t addr) {
  return (uint16_t)(at(ee, addr) | ((uint16_t)at(ee, (uint16_t)(addr + 1)) << 8));
}

static uint32_t at_u32(const Eeprom* ee, uint16_t addr) {
  return (uint32_t)at_u16(ee, addr) | ((uint32_t)at_u16(ee, (uint16_t)(addr + 2)) << 16);
}

uint32_t store_table_crc32(const Eeprom* ee, uint16_t len) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc32_update(crc, at(ee, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + i)));
  return crc32_final(crc);
}

uint8_t store_check(const Eeprom* ee, StoredRecord* rec) {
  if (at(ee, SNAIL_EEPROM_REC_MAGIC) != SNAIL_EEPROM_MAGIC) return SNAIL_BOOT_NONE;
  if (at(ee, SNAIL_EEPROM_REC_VERSION) != SNAIL_EEPROM_VERSION) return SNAIL_BOOT_CORRUPT;
  uint16_t crc = CRC16_INIT;
  for (uint8_t i = 0; i < SNAIL_EEPROM_REC_RECORD_CRC16; i++) crc = crc16_update(crc, at(ee, i));
  if (crc != at_u16(ee, SNAIL_EEPROM_REC_RECORD_CRC16)) return SNAIL_BOOT_CORRUPT;
  uint8_t samples = at(ee, SNAIL_EEPROM_TABLE_OFFSET + SNAIL_HDR_SAMPLES);
  uint16_t length = at_u16(ee, SNAIL_EEPROM_REC_LENGTH);
  if (samples > SNAILFW_TABLE_CAPACITY || length != SNAIL_TABLE_HEADER_SIZE + 4u * samples) {
    return SNAIL_BOOT_CORRUPT;
  }
  uint32_t table_crc = store_table_crc32(ee, length);
  if (table_crc != at_u32(ee, SNAIL_EEPROM_REC_TABLE_CRC32)) return SNAIL_BOOT_CORRUPT;
  rec->autorun = at(ee, SNAIL_EEPROM_REC_FLAGS) & STORE_FLAG_AUTORUN;
  rec->cycles = at_u32(ee, SNAIL_EEPROM_REC_CYCLES);
  rec->length = length;
  rec->table_crc32 = table_crc;
  return SNAIL_BOOT_LOADED;
}

void store_read_table(const Eeprom* ee, uint8_t* dst, uint16_t len) {
  for (uint16_t i = 0; i < len; i++) dst[i] = at(ee, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + i));
}

uint8_t store_save(const Eeprom* ee, const uint8_t* table, uint16_t len, uint32_t crc32, uint8_t autorun,
                   uint32_t cycles, uint32_t* readback) {
  uint8_t head[SNAIL_EEPROM_RECORD_SIZE];
  head[SNAIL_EEPROM_REC_MAGIC] = SNAIL_EEPROM_MAGIC;
  head[SNAIL_EEPROM_REC_VERSION] = SNAIL_EEPROM_VERSION;
  head[SNAIL_EEPROM_REC_FLAGS] = autorun ? STORE_FLAG_AUTORUN : 0;
  head[SNAIL_EEPROM_REC_RESERVED] = 0;
  le_put_u32(head + SNAIL_EEPROM_REC_CYCLES, cycles);
  le_put_u16(head + SNAIL_EEPROM_REC_LENGTH, len);
  le_put_u32(head + SNAIL_EEPROM_REC_TABLE_CRC32, crc32);
  le_put_u16(head + SNAIL_EEPROM_REC_RECORD_CRC16, crc16(head, SNAIL_EEPROM_REC_RECORD_CRC16));

  ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, STORE_MAGIC_CLEARED);
  for (uint16_t i = 0; i < len; i++) ee->update(ee->ctx, (uint16_t)(SNAIL_EEPROM_TABLE_OFFSET + i), table[i]);
  for (uint8_t i = 1; i < SNAIL_EEPROM_RECORD_SIZE; i++) ee->update(ee->ctx, i, head[i]);
  ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, SNAIL_EEPROM_MAGIC);

  StoredRecord rec;
  if (store_check(ee, &rec) != SNAIL_BOOT_LOADED || rec.length != len) {
    *readback = store_table_crc32(ee, len);
    return SNAIL_ST_EEPROM_FAIL;
  }
  *readback = rec.table_crc32;  // store_check read the table bytes back
  uint8_t same = rec.table_crc32 == crc32 && rec.autorun == (autorun ? 1 : 0) && rec.cycles == cycles;
  return same ? SNAIL_ST_OK : SNAIL_ST_EEPROM_FAIL;
}

void store_forget(const Eeprom* ee) { ee->update(ee->ctx, SNAIL_EEPROM_REC_MAGIC, STORE_MAGIC_CLEARED); }
