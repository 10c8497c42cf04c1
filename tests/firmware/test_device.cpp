// The dispatcher: message lengths, unknown messages, START/STOP/COMMIT states, reply fields.
#include "check.h"
#include "fixture.h"
#include "suites.h"

static uint8_t status_of(uint8_t msg, uint8_t len) {
  uint8_t payload[SNAIL_PAYLOAD_MAX] = {0};
  uint8_t body[LINK_REPLY_BODY_MAX];
  uint8_t n = fx_request(msg, payload, len, body);
  return n >= 1 ? body[0] : 0xFF;
}

// Without a sensor (the fixture probes none), a mode other than off is refused whatever else it says.
static void payload_mode_detect_is_no_imu(void) {
  uint8_t payload[SNAIL_FEEDBACK_REQ_SIZE] = {0};
  uint8_t body[LINK_REPLY_BODY_MAX];
  for (uint8_t mode = 1; mode < 4; mode++) {
    payload[SNAIL_FEEDBACK_REQ_MODE] = mode;
    CHECK_EQ(fx_request(SNAIL_MSG_FEEDBACK, payload, sizeof payload, body), 1);
    CHECK_EQ(body[0], SNAIL_ST_NO_IMU);
  }
}

static void lengths(void) {
  fx_reset();
  const uint8_t fixed[][2] = {{SNAIL_MSG_IDENTIFY, 0}, {SNAIL_MSG_BEGIN, 24}, {SNAIL_MSG_COMMIT, 0},
                              {SNAIL_MSG_START, 4}, {SNAIL_MSG_STOP, 0}, {SNAIL_MSG_STATUS, 0},
                              {SNAIL_MSG_FORGET, 0}, {SNAIL_MSG_RELEASE, 0},
                              {SNAIL_MSG_LIVE, 12}, {SNAIL_MSG_LIVE_STATUS, 0}, {SNAIL_MSG_FEEDBACK, 23},
                              {SNAIL_MSG_FEEDBACK_STATUS, 0}};
  for (uint8_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) {
    uint8_t msg = fixed[i][0];
    uint8_t size = fixed[i][1];
    CHECK_EQ(status_of(msg, (uint8_t)(size + 1)), SNAIL_ST_BAD_LENGTH);
    if (size) CHECK_EQ(status_of(msg, (uint8_t)(size - 1)), SNAIL_ST_BAD_LENGTH);
    CHECK_EQ(status_of(msg, SNAIL_PAYLOAD_MAX), SNAIL_ST_BAD_LENGTH);
  }
  CHECK_EQ(status_of(SNAIL_MSG_SAVE, 4), SNAIL_ST_BAD_LENGTH);    // 5 bytes, or 6 with feedback
  CHECK_EQ(status_of(SNAIL_MSG_SAVE, 7), SNAIL_ST_BAD_LENGTH);
  CHECK_EQ(status_of(SNAIL_MSG_SAVE, 5), SNAIL_ST_NO_TABLE);
  CHECK_EQ(status_of(SNAIL_MSG_SAVE, 6), SNAIL_ST_NO_TABLE);
  CHECK_EQ(status_of(SNAIL_MSG_CHUNK, 2), SNAIL_ST_BAD_LENGTH);   // no data
  CHECK_EQ(status_of(SNAIL_MSG_CHUNK, 51), SNAIL_ST_BAD_LENGTH);  // 49 bytes of data
  CHECK_EQ(status_of(SNAIL_MSG_CHUNK, 3), SNAIL_ST_NO_UPLOAD);
  CHECK_EQ(status_of(SNAIL_MSG_CHUNK, 50), SNAIL_ST_NO_UPLOAD);
  CHECK_EQ(status_of(0x00, 0), SNAIL_ST_UNKNOWN_MSG);
  CHECK_EQ(status_of(0x0F, 0), SNAIL_ST_UNKNOWN_MSG);
  CHECK_EQ(status_of(SNAIL_MSG_FEEDBACK, 23), SNAIL_ST_OK);  // mode off, always
  payload_mode_detect_is_no_imu();
  CHECK_EQ(status_of(SNAIL_MSG_LIVE, 12), SNAIL_ST_NO_TABLE);
  CHECK_EQ(status_of(SNAIL_MSG_TEST_HANG, 0), SNAIL_ST_UNKNOWN_MSG);  // not a SNAILFW_TEST_HOOKS build
  CHECK_EQ(status_of(0x81, 0), SNAIL_ST_UNKNOWN_MSG);
  uint8_t body[LINK_REPLY_BODY_MAX];
  CHECK_EQ(fx_request(0x42, 0, 0, body), 1);  // status only
  CHECK_EQ(fx_request(SNAIL_MSG_BEGIN, body, 3, body), 1);
}

static void identify(void) {
  fx_reset();
  uint8_t body[LINK_REPLY_BODY_MAX];
  CHECK_EQ(fx_request(SNAIL_MSG_IDENTIFY, 0, 0, body), 1 + SNAIL_IDENTIFY_REP_SIZE);
  const uint8_t* f = body + 1;
  CHECK_EQ(body[0], SNAIL_ST_OK);
  CHECK(le_u32(f + SNAIL_IDENTIFY_REP_MAGIC) == SNAIL_MAGIC);
  CHECK_EQ(f[0], 'S');
  CHECK_EQ(f[3], 'F');
  CHECK_EQ(f[SNAIL_IDENTIFY_REP_PROTO_VERSION], SNAIL_PROTO_VERSION);
  CHECK(le_u32(f + SNAIL_IDENTIFY_REP_BUILD_ID) == (uint32_t)SNAILFW_BUILD_ID);
  CHECK_EQ(le_u16(f + SNAIL_IDENTIFY_REP_TABLE_CAPACITY), 120);
  CHECK_EQ(le_u16(f + SNAIL_IDENTIFY_REP_TABLE_MAX_BYTES), 20 + 4 * 120);
  CHECK_EQ(le_u16(f + SNAIL_IDENTIFY_REP_TICK_NS), 500);
  CHECK_EQ(le_u16(f + SNAIL_IDENTIFY_REP_FRAME_US), 20000);
  CHECK(le_u32(f + SNAIL_IDENTIFY_REP_BAUD) == 115200UL);
  CHECK_EQ(f[SNAIL_IDENTIFY_REP_CHUNK_DATA_MAX], 48);
  CHECK_EQ(f[SNAIL_IDENTIFY_REP_CHANNELS], 2);
}

static uint16_t sine_ish(const void*, uint8_t ch, uint8_t k) {
  return (uint16_t)(8u * (ch ? 2600u - 40u * k : 2400u + 40u * k));
}

static void states(void) {
  fx_reset();
  uint8_t body[LINK_REPLY_BODY_MAX];
  CHECK_EQ(fx_start(0), SNAIL_ST_NO_TABLE);
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_IDLE);
  CHECK_EQ(fx_request(SNAIL_MSG_STATUS, 0, 0, body), 1 + SNAIL_STATUS_REP_SIZE);
  CHECK_EQ(body[1 + SNAIL_STATUS_REP_STATE], SNAIL_STATE_IDLE);
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_CH0_TICKS), 0);
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_CH1_TICKS), 0);

  TableSpec spec = {8, 1UL << 23, 25, {1000, 1000}, {5000, 5000}, {2000, 3000},
                    sine_ish, 0};
  TableSource src = fx_spec_source(&spec);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(2), SNAIL_ST_OK);
  CHECK_EQ(fx_start(2), SNAIL_ST_BUSY);  // RAMP
  uint32_t ramp = fx_ramp_to_run(100);
  CHECK_EQ(ramp, 16);  // 2000 -> 2400 and 3000 -> 2600 at 25 ticks a frame
  CHECK_EQ(fx_start(2), SNAIL_ST_BUSY);  // RUN
  uint32_t crc;
  CHECK_EQ(fx_commit(&crc), SNAIL_ST_NO_UPLOAD);
  uint16_t out[2];
  fx_tick(out);
  fx_tick(out);
  fx_tick(out);
  CHECK_EQ(fx_request(SNAIL_MSG_STATUS, 0, 0, body), 1 + SNAIL_STATUS_REP_SIZE);
  const uint8_t* f = body + 1;
  CHECK_EQ(f[SNAIL_STATUS_REP_STATE], SNAIL_STATE_RUN);
  CHECK_EQ(f[SNAIL_STATUS_REP_FAULTS], 0);
  CHECK_EQ(le_u16(f + SNAIL_STATUS_REP_FRAME_IN_CYCLE), 3);
  CHECK_EQ(le_u16(f + SNAIL_STATUS_REP_CH0_TICKS), out[0]);
  CHECK_EQ(le_u16(f + SNAIL_STATUS_REP_CH1_TICKS), out[1]);
  CHECK_EQ(out[0], 2400 + 40 / 2 * 2);  // third RUN frame: phase 2 * 1/2 sample
  CHECK(le_u32(f + SNAIL_STATUS_REP_TABLE_CRC32) == fx_source_crc32(&src));
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_HOLD);
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(fx_start(1), SNAIL_ST_OK);  // from HOLD
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_RAMP);
  fx_device.link_faults = SNAIL_FAULT_RX_OVERFLOW;
  fx_request(SNAIL_MSG_STATUS, 0, 0, body);
  CHECK_EQ(body[1 + SNAIL_STATUS_REP_FAULTS], SNAIL_FAULT_RX_OVERFLOW);
}

// Whole frames through the link into the dispatcher: counters in STATUS, duplicate STARTs.
static void over_the_link(void) {
  fx_reset();
  uint8_t frame[SNAIL_FRAME_WIRE_MAX];
  uint8_t wire[LINK_WIRE_MAX];
  uint8_t n = link_encode(1, SNAIL_MSG_STOP, 0, 0, frame);
  uint8_t r = 0;
  for (uint8_t i = 0; i < n; i++) r = link_process(&fx_link, frame[i], device_handle, &fx_device, wire);
  CHECK(r > 0);
  for (uint8_t i = 0; i < n; i++) link_process(&fx_link, frame[i], device_handle, &fx_device, wire);
  frame[2] ^= 0x40;
  for (uint8_t i = 0; i < n; i++) link_process(&fx_link, frame[i], device_handle, &fx_device, wire);
  n = link_encode(2, SNAIL_MSG_STATUS, 0, 0, frame);
  for (uint8_t i = 0; i < n; i++) r = link_process(&fx_link, frame[i], device_handle, &fx_device, wire);
  Link* rx = &fx_rx;
  link_init(rx);
  uint8_t ev = LINK_NONE;
  for (uint8_t i = 0; i < r; i++) {
    uint8_t e = link_rx_byte(rx, wire[i]);
    if (e != LINK_NONE) ev = e;
  }
  CHECK_EQ(ev, LINK_FRAME);
  CHECK_EQ(link_msg(rx), SNAIL_MSG_STATUS | SNAIL_REPLY_FLAG);
  uint8_t len;
  const uint8_t* body = link_payload(rx, &len);
  CHECK_EQ(len, 1 + SNAIL_STATUS_REP_SIZE);
  CHECK_EQ(body[0], SNAIL_ST_OK);
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_FRAMES_OK), 2);  // STOP and this STATUS
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_DUPLICATES), 1);
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_CRC_ERRORS), 1);
  CHECK_EQ(le_u16(body + 1 + SNAIL_STATUS_REP_RESYNCS), 0);
}

void suite_device(void) {
  check_suite(TEXT("device"));
  lengths();
  identify();
  states();
  over_the_link();
}
