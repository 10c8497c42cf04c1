// The fuzz oracle's power-up: PROTOCOL.md's EEPROM record checks, written apart from store.cpp.
#include <string.h>

#include "protocol.h"
#include "ref_model.h"

int ref_record_verdict(const uint8_t* image, uint32_t* crc, int* autorun, uint32_t* cycles) {
  if (image[0] != 0x5E) return SNAIL_BOOT_NONE;
  if (image[1] != 1 || ref_crc16(image, 14) != ref_u16(image + 14)) return SNAIL_BOOT_CORRUPT;
  const uint8_t* table = image + 16;
  size_t length = ref_u16(image + 8);
  if (table[1] > 120 || length != ref_table_len(table[1])) return SNAIL_BOOT_CORRUPT;
  if (ref_crc32(table, length) != ref_u32(image + 10)) return SNAIL_BOOT_CORRUPT;
  if (ref_header_status(table) != SNAIL_ST_OK) return SNAIL_BOOT_CORRUPT;
  for (size_t i = 20; i < length; i += 2) {
    if (ref_u16(table + i) > 40000) return SNAIL_BOOT_CORRUPT;
  }
  *crc = ref_u32(image + 10);
  *autorun = image[2] & 1;
  *cycles = ref_u32(image + 4);
  return SNAIL_BOOT_LOADED;
}

void ref_boot(RefDevice* d, const uint8_t* image, uint8_t reset_faults) {
  ref_init(d);
  d->reset_faults = reset_faults;
  uint32_t crc = 0, cycles = 0;
  int autorun = 0;
  d->boot = (uint8_t)ref_record_verdict(image, &crc, &autorun, &cycles);
  if (d->boot != SNAIL_BOOT_LOADED) return;
  d->has_table = d->has_saved = 1;
  d->in_use_len = ref_table_len(image[16 + 1]);
  memcpy(d->in_use, image + 16, d->in_use_len);
  d->in_use_crc = d->saved_crc = crc;
  d->saved_autorun = autorun;
  ref_table_committed(&d->player, d->in_use);
  if (autorun) {
    ref_start(&d->player, d->in_use, d->in_use_len, crc, cycles);
    d->boot = SNAIL_BOOT_AUTORUN;
  }
}
