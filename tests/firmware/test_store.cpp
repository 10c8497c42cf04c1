// The saved table: SAVE / FORGET / power-up through the real dispatcher on a fake EEPROM.
#include "check.h"
#include "crc.h"
#include "fake_eeprom.h"
#include "store_fixture.h"
#include "suites.h"

static void round_trip(void) {
  fake_eeprom_erase();
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_NONE);
  sx_check_nothing_loaded();
  uint32_t crc_a = sx_boot_and_upload(&sx_spec_a);
  uint32_t saved = 0;
  CHECK_EQ(sx_save(0, 0, &saved), SNAIL_ST_OK);
  CHECK(saved == crc_a);
  const uint8_t* f = sx_status_fields();
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == crc_a);
  CHECK_EQ(f[SNAIL_STATUS_REP_AUTORUN], 0);
  CHECK_EQ(f[SNAIL_STATUS_REP_BOOT], SNAIL_BOOT_NONE);  // how this power-up went
  CHECK_EQ(fake_eeprom_peek(0), SNAIL_EEPROM_MAGIC);
  CHECK_EQ(fake_eeprom_peek(SNAIL_EEPROM_TABLE_OFFSET + SNAIL_HDR_SAMPLES), 8);

  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_LOADED);
  CHECK(sx_in_use_is(&sx_spec_a));
  f = sx_status_fields();
  CHECK_EQ(f[SNAIL_STATUS_REP_BOOT], SNAIL_BOOT_LOADED);
  CHECK_EQ(f[SNAIL_STATUS_REP_STATE], SNAIL_STATE_IDLE);
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == crc_a);
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == crc_a);
  CHECK_EQ(f[SNAIL_STATUS_REP_FAULTS], 0);
  uint16_t out[2];
  CHECK(!player_tick(&fx_device.player, out));  // loaded, not started: no pulses
  CHECK_EQ(fx_start(1), SNAIL_ST_OK);

  // A new upload replaces the table in use, not the saved one.
  TableSource src_b = fx_spec_source(&sx_spec_b);
  fx_stop();
  CHECK_EQ(fx_upload(&src_b), SNAIL_ST_OK);
  f = sx_status_fields();
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == fx_source_crc32(&src_b));
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == crc_a);
}

static void autorun(void) {
  fake_eeprom_erase();
  uint32_t crc_a = sx_boot_and_upload(&sx_spec_a);
  uint32_t saved;
  CHECK_EQ(sx_save(1, 2, &saved), SNAIL_ST_OK);
  CHECK(saved == crc_a);
  CHECK_EQ(sx_status_fields()[SNAIL_STATUS_REP_AUTORUN], 1);
  const uint16_t frames = 16 + 2 * 16 + 10;  // ramp from home (16 frames), 2 cycles, HOLD

  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_AUTORUN);
  const uint8_t* f = sx_status_fields();
  CHECK_EQ(f[SNAIL_STATUS_REP_BOOT], SNAIL_BOOT_AUTORUN);
  CHECK_EQ(f[SNAIL_STATUS_REP_STATE], SNAIL_STATE_RAMP);
  CHECK_EQ(f[SNAIL_STATUS_REP_AUTORUN], 1);
  CHECK_EQ(le_u16(f + SNAIL_STATUS_REP_CH0_TICKS), 2000);  // the ramp starts from home
  CHECK_EQ(le_u16(f + SNAIL_STATUS_REP_CH1_TICKS), 3000);
  uint32_t autorun_hash = sx_pulse_hash(frames);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_HOLD);
  CHECK_EQ(fx_device.player.cycles_done, 2);

  // The same pulses as uploading the table and starting it for 2 cycles after power-up.
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  CHECK_EQ(fx_start(2), SNAIL_ST_OK);
  CHECK(sx_pulse_hash(frames) == autorun_hash);

  // Endless autorun (cycles 0) keeps playing.
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(sx_save(1, 0, &saved), SNAIL_ST_OK);
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_AUTORUN);
  sx_pulse_hash(16 + 5 * 16);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_RUN);
  CHECK_EQ(fx_device.player.cycles_done, 5);
}

// Every byte of the record header and of the table, changed: boot CORRUPT, nothing loaded.
static void corrupt(void) {
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  uint32_t saved;
  CHECK_EQ(sx_save(1, 3, &saved), SNAIL_ST_OK);
  const uint16_t end = SNAIL_EEPROM_TABLE_OFFSET + SNAIL_TABLE_HEADER_SIZE + 4 * 8;
  const uint8_t masks[] = {0x01, 0x80, 0xFF};
  uint16_t corrupt_boots = 0;
  for (uint16_t addr = 0; addr < end; addr++) {
    uint8_t was = fake_eeprom_peek(addr);
    for (uint8_t m = 0; m < sizeof masks; m++) {
      fake_eeprom_poke(addr, (uint8_t)(was ^ masks[m]));
      sx_reboot(0);
      uint8_t want = addr == 0 ? SNAIL_BOOT_NONE : SNAIL_BOOT_CORRUPT;
      if (!CHECK_EQ(fx_device.boot, want)) sx_say_at(addr);
      corrupt_boots += fx_device.boot == SNAIL_BOOT_CORRUPT;
      CHECK_EQ(sx_status_fields()[SNAIL_STATUS_REP_BOOT], want);
      sx_check_nothing_loaded();
    }
    fake_eeprom_poke(addr, was);
  }
  CHECK_EQ(corrupt_boots, (end - 1) * 3);
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_AUTORUN);  // restored: valid again
}

static void fix_record_crc16(void) {
  uint8_t head[SNAIL_EEPROM_RECORD_SIZE];
  for (uint8_t i = 0; i < SNAIL_EEPROM_RECORD_SIZE; i++) head[i] = fake_eeprom_peek(i);
  crc16_append(head, SNAIL_EEPROM_REC_RECORD_CRC16);
  for (uint8_t i = SNAIL_EEPROM_REC_RECORD_CRC16; i < SNAIL_EEPROM_RECORD_SIZE; i++) fake_eeprom_poke(i, head[i]);
}

static uint8_t forged_bytes[SNAIL_TABLE_HEADER_SIZE + 4 * 4];

// Records whose CRCs are right but whose contents power-up must refuse (version, length, header, samples).
static void forged(void) {
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  uint32_t saved;
  CHECK_EQ(sx_save(0, 0, &saved), SNAIL_ST_OK);
  fake_eeprom_poke(SNAIL_EEPROM_REC_VERSION, SNAIL_EEPROM_VERSION + 1);
  fix_record_crc16();
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_CORRUPT);
  sx_check_nothing_loaded();
  fake_eeprom_poke(SNAIL_EEPROM_REC_VERSION, SNAIL_EEPROM_VERSION);
  fix_record_crc16();
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_LOADED);
  fake_eeprom_poke(SNAIL_EEPROM_REC_LENGTH, (uint8_t)(SNAIL_TABLE_HEADER_SIZE + 4 * 8 - 4));
  fix_record_crc16();
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_CORRUPT);

  // Tables with valid CRC-32s that BEGIN or COMMIT would refuse, written by the store itself.
  TableSpec spec = {4, 1UL << 23, 10, {1000, 1000}, {5000, 5000}, {2000, 3000}, sx_ramp_samples, 0};
  for (uint8_t flaw = 0; flaw < 4; flaw++) {
    TableSource src = fx_spec_source(&spec);
    for (uint16_t i = 0; i < src.len; i++) forged_bytes[i] = src.byte_at(src.ctx, i);
    if (flaw == 0) forged_bytes[SNAIL_HDR_RAMP_TICKS] = 0;                    // BAD_HEADER
    if (flaw == 1) forged_bytes[SNAIL_HDR_FORMAT] = 2;                        // BAD_HEADER
    if (flaw == 2) forged_bytes[SNAIL_HDR_CH0_MAX_TICKS + 1] = 0x20;          // BAD_LIMITS: 8192
    if (flaw == 3) forged_bytes[SNAIL_TABLE_HEADER_SIZE + 3] = 0x9C;          // BAD_SAMPLES: 40000 + ...
    if (flaw == 3) forged_bytes[SNAIL_TABLE_HEADER_SIZE + 2] = 0x41;
    uint32_t readback;
    uint32_t crc = crc32(forged_bytes, src.len);
    CHECK_EQ(store_save(&fake_eeprom, forged_bytes, src.len, crc, 1, 0, 0, &readback), SNAIL_ST_OK);
    CHECK(readback == crc);
    sx_reboot(0);
    CHECK_EQ(fx_device.boot, SNAIL_BOOT_CORRUPT);
    sx_check_nothing_loaded();
  }
}

static void forget_and_args(void) {
  uint32_t saved = 1;
  fake_eeprom_erase();
  sx_reboot(0);
  CHECK_EQ(sx_save(0, 0, &saved), SNAIL_ST_NO_TABLE);
  CHECK(saved == 0);
  CHECK_EQ(sx_save(2, 0, &saved), SNAIL_ST_BAD_ARG);  // the argument is checked before the table
  uint32_t crc_a = sx_boot_and_upload(&sx_spec_a);
  CHECK_EQ(sx_save(1, 7, &saved), SNAIL_ST_OK);
  fake_eeprom_rearm();
  CHECK_EQ(sx_save(2, 0, &saved), SNAIL_ST_BAD_ARG);
  CHECK(saved == crc_a);  // the valid saved table's CRC-32 goes with any status
  CHECK_EQ(sx_save(0xFF, 0, &saved), SNAIL_ST_BAD_ARG);
  CHECK_EQ(fake_ee.updates, 0);
  uint8_t body[LINK_REPLY_BODY_MAX];
  uint8_t payload[SNAIL_SAVE_REQ_SIZE + 1] = {0};
  CHECK_EQ(fx_request(SNAIL_MSG_SAVE, payload, SNAIL_SAVE_REQ_SIZE_MIN - 1, body), 1);
  CHECK_EQ(body[0], SNAIL_ST_BAD_LENGTH);
  CHECK_EQ(fx_request(SNAIL_MSG_SAVE, payload, SNAIL_SAVE_REQ_SIZE + 1, body), 1);
  CHECK_EQ(body[0], SNAIL_ST_BAD_LENGTH);
  payload[SNAIL_SAVE_REQ_FEEDBACK] = 2;  // the 6-byte form: feedback 0 or 1 only
  CHECK_EQ(fx_request(SNAIL_MSG_SAVE, payload, SNAIL_SAVE_REQ_SIZE, body), 1 + SNAIL_SAVE_REP_SIZE);
  CHECK_EQ(body[0], SNAIL_ST_BAD_ARG);
  payload[SNAIL_SAVE_REQ_FEEDBACK] = 1;  // keep the feedback: the fixture has no sensor
  CHECK_EQ(fx_request(SNAIL_MSG_SAVE, payload, SNAIL_SAVE_REQ_SIZE, body), 1 + SNAIL_SAVE_REP_SIZE);
  CHECK_EQ(body[0], SNAIL_ST_NO_IMU);
  CHECK_EQ(fx_request(SNAIL_MSG_FORGET, payload, 1, body), 1);
  CHECK_EQ(body[0], SNAIL_ST_BAD_LENGTH);
  CHECK_EQ(fake_ee.updates, 0);

  CHECK_EQ(sx_forget(), SNAIL_ST_OK);
  CHECK_EQ(fake_ee.writes, 1);
  CHECK_EQ(fake_eeprom_peek(0), STORE_MAGIC_CLEARED);
  const uint8_t* f = sx_status_fields();
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == 0);
  CHECK_EQ(f[SNAIL_STATUS_REP_AUTORUN], 0);
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == crc_a);  // the table in use stays
  CHECK_EQ(sx_forget(), SNAIL_ST_OK);
  CHECK_EQ(fake_ee.writes, 1);  // already cleared: not written again
  sx_reboot(0);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_NONE);
  sx_check_nothing_loaded();

  fx_reset();  // a device without an EEPROM
  CHECK_EQ(sx_forget(), SNAIL_ST_EEPROM_FAIL);
  TableSource src = fx_spec_source(&sx_spec_a);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(sx_save(0, 0, &saved), SNAIL_ST_EEPROM_FAIL);
}

// SAVE while playing leaves the player and the table in use alone; a watchdog reset shows in STATUS.
static void save_while_playing(void) {
  uint32_t saved;
  fake_eeprom_erase();
  uint32_t crc_a = sx_boot_and_upload(&sx_spec_a);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  sx_pulse_hash(16 + 5);
  Player before = fx_device.player;
  CHECK_EQ(sx_save(1, 0, &saved), SNAIL_ST_OK);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_RUN);
  CHECK(fx_device.player.pos == before.pos);
  CHECK_EQ(fx_device.player.frame_in_cycle, before.frame_in_cycle);
  CHECK_EQ(fx_device.player.cur[0], before.cur[0]);
  CHECK(fx_device.tables.in_use_crc32 == crc_a && sx_in_use_is(&sx_spec_a));

  sx_reboot(SNAIL_FAULT_WATCHDOG);
  CHECK_EQ(fx_device.boot, SNAIL_BOOT_AUTORUN);
  CHECK_EQ(sx_status_fields()[SNAIL_STATUS_REP_FAULTS], SNAIL_FAULT_WATCHDOG);
  fx_stop();
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);  // START clears CLAMPED only
  CHECK_EQ(sx_status_fields()[SNAIL_STATUS_REP_FAULTS], SNAIL_FAULT_WATCHDOG);
  sx_reboot(0);
  CHECK_EQ(sx_status_fields()[SNAIL_STATUS_REP_FAULTS], 0);
}

void suite_store(void) {
  check_suite(TEXT("store"));
  round_trip();
  autorun();
  corrupt();
  forged();
  forget_and_args();
  save_while_playing();
}

