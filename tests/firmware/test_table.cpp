// Uploads: a good one commits; interrupted, corrupt or invalid ones are rejected, table untouched.
#include "check.h"
#include "fixture.h"
#include "suites.h"

// Sample k of channel ch: a ramp, plus 'poison' in sample 'poison_k' of channel 1 when set.
struct RampCtx {
  uint16_t base;
  uint16_t poison;
  uint8_t poison_k;
};

static uint16_t ramp_sample(const void* ctx, uint8_t ch, uint8_t k) {
  const RampCtx* r = (const RampCtx*)ctx;
  if (ch == 1 && r->poison && k == r->poison_k) return r->poison;
  return (uint16_t)(8u * (r->base + 10u * k + 300u * ch));
}

static TableSpec make_spec(uint8_t n, const RampCtx* ctx) {
  TableSpec s = {n, ((uint32_t)n << 24) / 10, 10, {1000, 1000}, {5000, 5000}, {3000, 3000},
                 ramp_sample, ctx};
  return s;
}

static uint32_t status_crc32(void) {
  uint8_t body[LINK_REPLY_BODY_MAX];
  fx_request(SNAIL_MSG_STATUS, 0, 0, body);
  return le_u32(body + 1 + SNAIL_STATUS_REP_TABLE_CRC32);
}

// The first pulse START would ramp to on channel 0 (the table in use's sample 0).
static uint16_t first_pulse(void) {
  const uint8_t* t = table_in_use(&fx_device.tables);
  return t ? (uint16_t)(le_u16(t + SNAIL_TABLE_HEADER_SIZE) / 8) : 0;
}

static void good_uploads(void) {
  static const RampCtx ctx = {2000, 0, 0};
  const uint8_t sizes[] = {2, 3, 12, 13, 100, 119, 120};
  for (uint8_t i = 0; i < sizeof sizes; i++) {
    fx_reset();
    TableSpec spec = make_spec(sizes[i], &ctx);
    TableSource src = fx_spec_source(&spec);
    uint32_t crc = fx_source_crc32(&src);
    uint16_t chunks = 0;
    CHECK_EQ(fx_begin(&src, crc, &chunks), SNAIL_ST_OK);
    CHECK_EQ(chunks, (4u * sizes[i] + 47u) / 48u);  // 20 + 4N bytes: ceil(4N / 48) chunks
    for (uint16_t k = 0; k < chunks; k++) CHECK_EQ(fx_chunk(&src, k), SNAIL_ST_OK);
    CHECK_EQ(status_crc32(), 0);
    uint32_t got = 0;
    CHECK_EQ(fx_commit(&got), SNAIL_ST_OK);
    CHECK(got == crc);
    CHECK(status_crc32() == crc);
    const uint8_t* t = table_in_use(&fx_device.tables);
    bool same = t != 0;
    for (uint16_t k = 0; same && k < src.len; k++) same = t[k] == src.byte_at(src.ctx, k);
    CHECK(same);
  }
}

// Uploads table A (base 2000), then runs `bad` on an upload of table B; A must stay in use.
static void keeps_previous(uint8_t (*bad)(const TableSource* b), uint8_t want) {
  static const RampCtx a_ctx = {2000, 0, 0};
  static const RampCtx b_ctx = {2500, 0, 0};
  fx_reset();
  TableSpec a = make_spec(120, &a_ctx);
  TableSource a_src = fx_spec_source(&a);
  CHECK_EQ(fx_upload(&a_src), SNAIL_ST_OK);
  uint32_t a_crc = fx_source_crc32(&a_src);
  TableSpec b = make_spec(120, &b_ctx);
  TableSource b_src = fx_spec_source(&b);
  CHECK_EQ(bad(&b_src), want);
  CHECK(status_crc32() == a_crc);
  CHECK_EQ(first_pulse(), 2000);
  uint32_t got;
  CHECK_EQ(fx_commit(&got), SNAIL_ST_NO_UPLOAD);  // a failed COMMIT ended the upload
  CHECK_EQ(fx_start(1), SNAIL_ST_OK);
  CHECK_EQ(fx_device.player.target[0], 2000);
}

static uint8_t half_then_commit(const TableSource* b) {
  uint16_t chunks;
  fx_begin(b, fx_source_crc32(b), &chunks);
  for (uint16_t k = 0; k < chunks / 2; k++) fx_chunk(b, k);
  uint32_t got;
  return fx_commit(&got);
}

static uint8_t half_then_begin(const TableSource* b) {
  uint16_t chunks;
  fx_begin(b, fx_source_crc32(b), &chunks);
  for (uint16_t k = 0; k < chunks / 2; k++) fx_chunk(b, k);
  fx_begin(b, fx_source_crc32(b), &chunks);  // restarts: the chunks sent so far are gone
  if (fx_chunk(b, (uint16_t)(chunks / 2)) != SNAIL_ST_BAD_CHUNK) return 0xFF;
  uint32_t got;
  return fx_commit(&got);
}

static uint8_t wrong_crc(const TableSource* b) {
  uint16_t chunks;
  uint32_t crc = fx_source_crc32(b);
  fx_begin(b, crc ^ 0x00010000UL, &chunks);
  for (uint16_t k = 0; k < chunks; k++) fx_chunk(b, k);
  uint32_t got;
  uint8_t st = fx_commit(&got);
  return got == crc ? st : 0xFF;  // the reply carries the CRC-32 the device computed
}

static uint8_t poisoned(const TableSource*) {
  static const RampCtx p_ctx = {2500, 40001, 77};
  TableSpec p = make_spec(120, &p_ctx);
  TableSource src = fx_spec_source(&p);
  return fx_upload(&src);
}

static uint8_t limit_sample(const TableSource*) {
  static const RampCtx p_ctx = {2500, 40000, 77};  // the largest sample is fine
  TableSpec p = make_spec(120, &p_ctx);
  TableSource src = fx_spec_source(&p);
  return fx_upload(&src) == SNAIL_ST_OK ? SNAIL_ST_OK : 0xFF;
}

static uint8_t commit_while_running(const TableSource* b) {
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  uint8_t st = fx_upload(b);
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  return st;
}

static uint8_t __attribute__((noinline)) header_status(TableSpec s) {
  TableSource src = fx_spec_source(&s);
  uint16_t chunks;
  return fx_begin(&src, 0, &chunks);
}

static void __attribute__((noinline)) bad_format(void) {
  uint8_t payload[SNAIL_BEGIN_REQ_SIZE] = {0};
  uint8_t body[LINK_REPLY_BODY_MAX];
  payload[4] = 2;  // format 2
  payload[5] = 4;
  fx_request(SNAIL_MSG_BEGIN, payload, SNAIL_BEGIN_REQ_SIZE, body);
  CHECK_EQ(body[0], SNAIL_ST_BAD_HEADER);
}

static void __attribute__((noinline)) bad_limits(const TableSpec* s) {
  const uint16_t lims[][3] = {{999, 5000, 3000}, {1000, 5001, 3000}, {2000, 1999, 2000},
                              {2000, 3000, 1999}, {2000, 3000, 3001}, {0, 0, 0}};
  for (uint8_t i = 0; i < 6; i++) {
    for (uint8_t ch = 0; ch < 2; ch++) {
      TableSpec t = *s;
      t.min[ch] = lims[i][0];
      t.max[ch] = lims[i][1];
      t.home[ch] = lims[i][2];
      CHECK_EQ(header_status(t), SNAIL_ST_BAD_LIMITS);
    }
  }
  TableSpec t = *s;
  t.min[1] = t.home[1] = t.max[1] = 1000;  // a fixed pulse is allowed
  CHECK_EQ(header_status(t), SNAIL_ST_OK);
}

static void bad_headers(void) {
  static const RampCtx ctx = {2000, 0, 0};
  fx_reset();
  TableSpec s = make_spec(120, &ctx);
  CHECK_EQ(header_status(s), SNAIL_ST_OK);
  bad_format();
  TableSpec t = s;
  t.n = 1;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t.n = 145;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t = s;
  t.step = (((uint32_t)120 << 24) + 65534UL) / 65535UL;  // 65535 frames a cycle
  CHECK_EQ(header_status(t), SNAIL_ST_OK);
  t.step--;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t.step = (uint32_t)120 << 23;  // two frames a cycle
  CHECK_EQ(header_status(t), SNAIL_ST_OK);
  t.step++;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t = s;
  t.ramp = 0;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t.ramp = 51;
  CHECK_EQ(header_status(t), SNAIL_ST_BAD_HEADER);
  t.ramp = 50;
  CHECK_EQ(header_status(t), SNAIL_ST_OK);
  bad_limits(&s);
}

static void bad_chunks(void) {
  static const RampCtx ctx = {2000, 0, 0};
  fx_reset();
  TableSpec s = make_spec(13, &ctx);  // 52 body bytes: chunks of 48 and 4
  TableSource src = fx_spec_source(&s);
  uint32_t got;
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_NO_UPLOAD);
  CHECK_EQ(fx_commit(&got), SNAIL_ST_NO_UPLOAD);
  uint16_t chunks;
  CHECK_EQ(fx_begin(&src, fx_source_crc32(&src), &chunks), SNAIL_ST_OK);
  CHECK_EQ(chunks, 2);
  CHECK_EQ(fx_chunk(&src, 1), SNAIL_ST_BAD_CHUNK);  // out of order
  uint8_t payload[2 + SNAIL_CHUNK_DATA_MAX] = {2, 0, 1, 2, 3, 4};
  uint8_t body[LINK_REPLY_BODY_MAX];
  fx_request(SNAIL_MSG_CHUNK, payload, 6, body);
  CHECK_EQ(body[0], SNAIL_ST_BAD_CHUNK);  // out of range
  payload[0] = 0;
  fx_request(SNAIL_MSG_CHUNK, payload, 5, body);
  CHECK_EQ(body[0], SNAIL_ST_BAD_CHUNK);  // a short chunk that is not the last
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_OK);
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_OK);  // a repeat is accepted
  CHECK_EQ(fx_commit(&got), SNAIL_ST_INCOMPLETE);
  CHECK_EQ(fx_begin(&src, fx_source_crc32(&src), &chunks), SNAIL_ST_OK);
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_OK);
  payload[0] = 1;
  fx_request(SNAIL_MSG_CHUNK, payload, 2 + 5, body);
  CHECK_EQ(body[0], SNAIL_ST_BAD_CHUNK);  // the last chunk holds 4 bytes, not 5
  CHECK_EQ(fx_chunk(&src, 1), SNAIL_ST_OK);
  CHECK_EQ(fx_chunk(&src, 1), SNAIL_ST_OK);
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_BAD_CHUNK);  // only the previous one may repeat
  CHECK_EQ(fx_commit(&got), SNAIL_ST_OK);
  CHECK(got == fx_source_crc32(&src));
  CHECK_EQ(fx_begin(&src, 0, &chunks), SNAIL_ST_OK);
  TableSpec bad = s;
  bad.ramp = 0;
  TableSource bad_src = fx_spec_source(&bad);
  CHECK_EQ(fx_begin(&bad_src, 0, &chunks), SNAIL_ST_BAD_HEADER);
  CHECK_EQ(fx_chunk(&src, 0), SNAIL_ST_NO_UPLOAD);  // a rejected BEGIN ends the upload
}

void suite_table(void) {
  check_suite(TEXT("table"));
  good_uploads();
  keeps_previous(half_then_commit, SNAIL_ST_INCOMPLETE);
  keeps_previous(half_then_begin, SNAIL_ST_INCOMPLETE);
  keeps_previous(wrong_crc, SNAIL_ST_CRC_MISMATCH);
  keeps_previous(poisoned, SNAIL_ST_BAD_SAMPLES);
  keeps_previous(commit_while_running, SNAIL_ST_BUSY);
  fx_reset();
  static const RampCtx ctx = {2000, 0, 0};
  TableSpec s = make_spec(120, &ctx);
  TableSource src = fx_spec_source(&s);
  CHECK_EQ(limit_sample(&src), SNAIL_ST_OK);
  bad_headers();
  bad_chunks();
}
