// Store suite helpers: the two tables, SAVE / FORGET / STATUS requests, power-ups on the fake EEPROM.
#include "store_fixture.h"

#include "check.h"
#include "crc.h"
#include "le_bytes.h"
#include "fake_eeprom.h"

uint16_t sx_ramp_samples(const void*, uint8_t ch, uint8_t k) {
  return (uint16_t)(8u * (ch ? 2600u - 40u * k : 2400u + 40u * k));
}

static uint16_t other_samples(const void*, uint8_t ch, uint8_t k) {
  return (uint16_t)(8u * (ch ? 1700u + 25u * k : 3900u - 30u * k) + k % 8);
}

// Table A: 8 samples, 16 frames a cycle. Table B: 12 samples, other limits and samples throughout.
const TableSpec sx_spec_a = {8, 1UL << 23, 25, {1000, 1000}, {5000, 5000}, {2000, 3000}, sx_ramp_samples, 0};
const TableSpec sx_spec_b = {12, 3UL << 22, 40, {1100, 1200}, {4800, 4900}, {3500, 1500}, other_samples, 0};

uint8_t sx_save(uint8_t autorun, uint32_t cycles, uint32_t* saved) {
  uint8_t payload[SNAIL_SAVE_REQ_SIZE_MIN];  // the 5-byte form, feedback left off (as hosts before it send)
  payload[SNAIL_SAVE_REQ_AUTORUN] = autorun;
  le_put_u32(payload + SNAIL_SAVE_REQ_CYCLES, cycles);
  uint8_t body[LINK_REPLY_BODY_MAX];
  uint8_t n = fx_request(SNAIL_MSG_SAVE, payload, sizeof payload, body);
  *saved = n == 1 + SNAIL_SAVE_REP_SIZE ? le_u32(body + 1) : 0xDEADBEEFUL;
  return body[0];
}

uint8_t sx_forget(void) {
  uint8_t body[LINK_REPLY_BODY_MAX];
  uint8_t n = fx_request(SNAIL_MSG_FORGET, 0, 0, body);
  return n == 1 ? body[0] : 0xFF;
}

// The STATUS reply fields (status OK checked).
const uint8_t* sx_status_fields(void) {
  static uint8_t body[LINK_REPLY_BODY_MAX];
  CHECK_EQ(fx_request(SNAIL_MSG_STATUS, 0, 0, body), 1 + SNAIL_STATUS_REP_SIZE);
  CHECK_EQ(body[0], SNAIL_ST_OK);
  return body + 1;
}

// Names the address or write index of the check that just failed.
void sx_say_at(uint32_t where) {
  check_out_text(TEXT("  at "));
  check_out_u32(where);
  check_out("\n");
}

// A power-up on what the fake EEPROM holds: a fresh device, then device_boot.
void sx_reboot(uint8_t reset_faults) {
  fx_reset();
  device_boot(&fx_device, &fake_eeprom, reset_faults);
}

// Uploads spec on a fresh device booted from the fake EEPROM; returns the table's CRC-32.
uint32_t sx_boot_and_upload(const TableSpec* spec) {
  sx_reboot(0);
  fx_stop();  // an autorun START would make the COMMIT BUSY
  TableSource src = fx_spec_source(spec);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  return fx_source_crc32(&src);
}

// 1 when the table in use is exactly spec's bytes.
bool sx_in_use_is(const TableSpec* spec) {
  TableSource src = fx_spec_source(spec);
  const uint8_t* t = table_in_use(&fx_device.tables);
  if (!t || table_in_use_length(&fx_device.tables) != src.len) return false;
  for (uint16_t i = 0; i < src.len; i++) {
    if (t[i] != src.byte_at(src.ctx, i)) return false;
  }
  return true;
}

// CRC-32 of the pulses of `frames` player frames (0, 0 for a frame without pulses).
uint32_t sx_pulse_hash(uint16_t frames) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t k = 0; k < frames; k++) {
    uint16_t out[2];
    fx_tick(out);
    for (uint8_t ch = 0; ch < 2; ch++) {
      crc = crc32_update(crc, (uint8_t)out[ch]);
      crc = crc32_update(crc, (uint8_t)(out[ch] >> 8));
    }
  }
  return crc32_final(crc);
}

// No table, no pulses, nothing saved: what a CORRUPT or NONE power-up must leave.
void sx_check_nothing_loaded(void) {
  CHECK(table_in_use(&fx_device.tables) == 0);
  uint16_t out[2];
  CHECK(!player_tick(&fx_device.player, out));
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_IDLE);
  const uint8_t* f = sx_status_fields();
  CHECK(le_u32(f + SNAIL_STATUS_REP_SAVED_CRC32) == 0);
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == 0);
  CHECK_EQ(f[SNAIL_STATUS_REP_AUTORUN], 0);
  CHECK_EQ(fx_start(0), SNAIL_ST_NO_TABLE);
}

