// Table upload validation exactly as PROTOCOL.md says; the table in use is only ever swapped.
#include "table.h"

#include "crc.h"

void table_init(TableStore* store) {
  store->in_use = 0;
  store->committed = 0;
  store->uploading = 0;
  store->in_use_crc32 = 0;
  store->declared_crc32 = 0;
  store->body_len = 0;
  store->chunks = 0;
  store->next_chunk = 0;
}

static uint8_t limits_ok(const uint8_t* header, uint8_t min_at) {
  uint16_t lo = le_u16(header + min_at);
  uint16_t hi = le_u16(header + min_at + 2);
  uint16_t home = le_u16(header + min_at + 4);
  return SNAIL_TABLE_PULSE_MIN_TICKS <= lo && lo <= home && home <= hi &&
         hi <= SNAIL_TABLE_PULSE_MAX_TICKS;
}

uint8_t table_check_header(const uint8_t* header) {
  uint8_t n = header[SNAIL_HDR_SAMPLES];
  if (header[SNAIL_HDR_FORMAT] != SNAIL_TABLE_FORMAT) return SNAIL_ST_BAD_HEADER;
  if (n < SNAIL_TABLE_SAMPLES_MIN || n > SNAILFW_TABLE_CAPACITY) return SNAIL_ST_BAD_HEADER;
  if (!table_step_ok(n, le_u32(header + SNAIL_HDR_STEP))) return SNAIL_ST_BAD_HEADER;
  uint16_t ramp = le_u16(header + SNAIL_HDR_RAMP_TICKS);
  if (ramp < SNAIL_TABLE_RAMP_MIN || ramp > SNAIL_TABLE_RAMP_MAX) return SNAIL_ST_BAD_HEADER;
  if (!limits_ok(header, SNAIL_HDR_CH0_MIN_TICKS) || !limits_ok(header, SNAIL_HDR_CH1_MIN_TICKS)) {
    return SNAIL_ST_BAD_LIMITS;
  }
  return SNAIL_ST_OK;
}

uint8_t table_begin(TableStore* store, uint32_t table_crc32, const uint8_t* header, uint16_t* chunks) {
  uint8_t status = table_check_header(header);
  store->uploading = 0;
  if (status != SNAIL_ST_OK) return status;
  uint8_t* staging = store->bytes[store->in_use ^ 1];
  for (uint16_t i = 0; i < SNAILFW_TABLE_BYTES_MAX; i++) staging[i] = 0;
  for (uint8_t i = 0; i < SNAIL_TABLE_HEADER_SIZE; i++) staging[i] = header[i];
  store->declared_crc32 = table_crc32;
  store->body_len = (uint16_t)(4u * header[SNAIL_HDR_SAMPLES]);
  store->chunks = (uint16_t)((store->body_len + (SNAIL_CHUNK_DATA_MAX - 1)) / SNAIL_CHUNK_DATA_MAX);
  store->next_chunk = 0;
  store->uploading = 1;
  *chunks = store->chunks;
  return SNAIL_ST_OK;
}

uint8_t table_chunk(TableStore* store, uint16_t index, const uint8_t* data, uint8_t len) {
  if (!store->uploading) return SNAIL_ST_NO_UPLOAD;
  if (index >= store->chunks) return SNAIL_ST_BAD_CHUNK;
  if (index != store->next_chunk && (uint16_t)(index + 1) != store->next_chunk) {
    return SNAIL_ST_BAD_CHUNK;
  }
  uint16_t offset = (uint16_t)(index * (uint16_t)SNAIL_CHUNK_DATA_MAX);
  uint16_t want = (uint16_t)(store->body_len - offset);
  if (want > SNAIL_CHUNK_DATA_MAX) want = SNAIL_CHUNK_DATA_MAX;
  if (len != want) return SNAIL_ST_BAD_CHUNK;
  uint8_t* body = store->bytes[store->in_use ^ 1] + SNAIL_TABLE_HEADER_SIZE + offset;
  for (uint8_t i = 0; i < len; i++) body[i] = data[i];
  if (index == store->next_chunk) store->next_chunk++;
  return SNAIL_ST_OK;
}

static uint8_t samples_ok(const uint8_t* body, uint16_t body_len) {
  for (uint16_t i = 0; i < body_len; i = (uint16_t)(i + 2)) {
    if (le_u16(body + i) > SNAIL_TABLE_SAMPLE_MAX) return 0;
  }
  return 1;
}

static void swap_in(TableStore* store, uint32_t crc32) {
  store->in_use ^= 1;
  store->in_use_crc32 = crc32;
  store->committed = 1;
}

uint8_t table_commit(TableStore* store, uint8_t busy, uint32_t* crc32_out) {
  *crc32_out = 0;
  if (!store->uploading) return SNAIL_ST_NO_UPLOAD;
  store->uploading = 0;
  if (busy) return SNAIL_ST_BUSY;
  if (store->next_chunk != store->chunks) return SNAIL_ST_INCOMPLETE;
  const uint8_t* staging = store->bytes[store->in_use ^ 1];
  uint32_t crc = crc32(staging, (uint16_t)(SNAIL_TABLE_HEADER_SIZE + store->body_len));
  *crc32_out = crc;
  if (crc != store->declared_crc32) return SNAIL_ST_CRC_MISMATCH;
  if (!samples_ok(staging + SNAIL_TABLE_HEADER_SIZE, store->body_len)) return SNAIL_ST_BAD_SAMPLES;
  swap_in(store, crc);
  return SNAIL_ST_OK;
}

uint8_t* table_staging(TableStore* store) {
  store->uploading = 0;
  return store->bytes[store->in_use ^ 1];
}

uint8_t table_install(TableStore* store, uint32_t crc32) {
  const uint8_t* staging = table_staging(store);
  uint8_t status = table_check_header(staging);
  if (status != SNAIL_ST_OK) return status;
  if (!samples_ok(staging + SNAIL_TABLE_HEADER_SIZE, (uint16_t)(4u * staging[SNAIL_HDR_SAMPLES]))) {
    return SNAIL_ST_BAD_SAMPLES;
  }
  swap_in(store, crc32);
  return SNAIL_ST_OK;
}

uint16_t table_in_use_length(const TableStore* store) {
  if (!store->committed) return 0;
  return (uint16_t)(SNAIL_TABLE_HEADER_SIZE + 4u * store->bytes[store->in_use][SNAIL_HDR_SAMPLES]);
}

const uint8_t* table_in_use(const TableStore* store) {
  return store->committed ? store->bytes[store->in_use] : 0;
}
