// SAVE write by write: a power cut after every write, a lost write, bytes that need no write.
#include "check.h"
#include "fake_eeprom.h"
#include "store_fixture.h"
#include "suites.h"

// A power cut after every write of a SAVE of B over a saved A: A, or nothing, until the last write.
static void cut_during(const TableSpec* old_spec, uint8_t old_autorun, const TableSpec* new_spec,
                       uint8_t new_autorun) {
  uint32_t saved;
  fake_eeprom_erase();
  uint32_t crc_old = sx_boot_and_upload(old_spec);
  CHECK_EQ(sx_save(old_autorun, 0, &saved), SNAIL_ST_OK);
  uint32_t crc_new = sx_boot_and_upload(new_spec);
  fake_eeprom_rearm();
  CHECK_EQ(sx_save(new_autorun, 0, &saved), SNAIL_ST_OK);
  const uint32_t total = fake_ee.writes;
  CHECK(total >= 2);
  uint32_t olds = 0;
  uint32_t nones = 0;
  for (uint32_t k = 0; k <= total; k++) {
    fake_eeprom_erase();
    sx_boot_and_upload(old_spec);
    sx_save(old_autorun, 0, &saved);
    sx_boot_and_upload(new_spec);
    fake_eeprom_rearm();
    fake_ee.power_writes = (int32_t)k;
    sx_save(new_autorun, 0, &saved);  // the board is dead after write k: its reply does not matter
    CHECK(fake_ee.writes == k);
    fake_eeprom_rearm();
    sx_reboot(0);
    uint8_t boot = fx_device.boot;
    if (k == total) {
      CHECK_EQ(boot, new_autorun ? SNAIL_BOOT_AUTORUN : SNAIL_BOOT_LOADED);
      CHECK(fx_device.saved_crc32 == crc_new);
      CHECK(sx_in_use_is(new_spec));
    } else if (k == 0) {
      CHECK_EQ(boot, old_autorun ? SNAIL_BOOT_AUTORUN : SNAIL_BOOT_LOADED);
      CHECK(fx_device.saved_crc32 == crc_old);
      CHECK(sx_in_use_is(old_spec));
      olds++;
    } else {
      if (!CHECK_EQ(boot, SNAIL_BOOT_NONE)) sx_say_at(k);  // the magic went first
      sx_check_nothing_loaded();
      nones++;
    }
  }
  CHECK_EQ(olds, 1);
  CHECK_EQ(nones, total - 1);
  check_out_text(TEXT("  power cut after each of "));
  check_out_u32(total);
  check_out_text(TEXT(" writes: old table or none, then the new one\n"));
}

static void power_cuts(void) {
  cut_during(&sx_spec_a, 0, &sx_spec_b, 1);  // a longer table over a shorter one
  cut_during(&sx_spec_b, 1, &sx_spec_a, 0);  // and the other way round
  cut_during(&sx_spec_a, 0, &sx_spec_a, 1);  // the same table, only the flags change
}

// One write lost: SAVE answers EEPROM_FAIL and STATUS shows nothing saved.
static void lost_write(int32_t drop, bool table_byte) {
  uint32_t saved;
  fake_eeprom_erase();
  uint32_t crc_b = sx_boot_and_upload(&sx_spec_b);
  fake_eeprom_rearm();
  fake_ee.drop_write = drop;
  CHECK_EQ(sx_save(1, 0, &saved), SNAIL_ST_EEPROM_FAIL);
  CHECK(table_byte ? saved != crc_b : saved == crc_b);  // the CRC-32 of the table bytes read back
  const uint8_t* f = sx_status_fields();
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == 0);
  CHECK_EQ(f[SNAIL_STATUS_REP_AUTORUN], 0);
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == crc_b);
  fake_eeprom_rearm();
  sx_reboot(0);
  CHECK(fx_device.boot == SNAIL_BOOT_NONE || fx_device.boot == SNAIL_BOOT_CORRUPT);
  sx_check_nothing_loaded();
}

static void eeprom_fail(void) {
  uint32_t saved;
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_b);
  fake_eeprom_rearm();
  CHECK_EQ(sx_save(1, 0, &saved), SNAIL_ST_OK);
  int32_t total = (int32_t)fake_ee.writes;  // on an erased EEPROM: no magic to clear
  lost_write(0, true);                      // the first table byte
  lost_write(total / 2, true);
  lost_write(total - 2, false);             // a byte of the record header
  lost_write(total - 1, false);             // the magic
}

// Re-saving writes only the bytes that change.
static void update_skip(void) {
  uint32_t saved;
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  CHECK_EQ(sx_save(0, 5, &saved), SNAIL_ST_OK);
  fake_eeprom_rearm();
  CHECK_EQ(sx_save(0, 5, &saved), SNAIL_ST_OK);
  CHECK_EQ(fake_ee.writes, 2);  // the magic, cleared and set again
  CHECK_EQ(fake_ee.updates, 1 + SNAIL_TABLE_HEADER_SIZE + 4 * 8 + 15 + 1);
  uint8_t before[SNAIL_EEPROM_RECORD_SIZE];
  for (uint8_t i = 0; i < SNAIL_EEPROM_RECORD_SIZE; i++) before[i] = fake_eeprom_peek(i);
  fake_eeprom_rearm();
  CHECK_EQ(sx_save(1, 5, &saved), SNAIL_ST_OK);
  uint32_t changed = 0;
  for (uint8_t i = 1; i < SNAIL_EEPROM_RECORD_SIZE; i++) changed += before[i] != fake_eeprom_peek(i);
  CHECK(changed >= 1 && changed <= 3);  // flags and record_crc16
  CHECK_EQ(fake_ee.writes, 2 + changed);
}


void suite_store_writes(void) {
  check_suite(TEXT("store writes"));
  power_cuts();
  eeprom_fail();
  update_skip();
}
