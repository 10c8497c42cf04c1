// Dispatcher: checks each message's length, runs it on the tables and the player, builds the reply.
#include "device.h"

#include "config.h"

static void put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t* p, uint32_t v) {
  put_u16(p, (uint16_t)v);
  put_u16(p + 2, (uint16_t)(v >> 16));
}

void device_init(Device* dev, const LinkCounters* counters) {
  table_init(&dev->tables);
  player_init(&dev->player);
  dev->link_faults = 0;
  dev->counters = counters;
}

// The request payload size a message must have (CHUNK: its fixed part), or -1 if unknown.
static int8_t request_size(uint8_t msg) {
  switch (msg) {
    case SNAIL_MSG_IDENTIFY: return SNAIL_IDENTIFY_REQ_SIZE;
    case SNAIL_MSG_BEGIN: return SNAIL_BEGIN_REQ_SIZE;
    case SNAIL_MSG_CHUNK: return SNAIL_CHUNK_REQ_SIZE;
    case SNAIL_MSG_COMMIT: return SNAIL_COMMIT_REQ_SIZE;
    case SNAIL_MSG_START: return SNAIL_START_REQ_SIZE;
    case SNAIL_MSG_STOP: return SNAIL_STOP_REQ_SIZE;
    case SNAIL_MSG_STATUS: return SNAIL_STATUS_REQ_SIZE;
    default: return -1;
  }
}

static uint8_t length_ok(uint8_t msg, uint8_t len, int8_t size) {
  if (msg == SNAIL_MSG_CHUNK) return len > size && len <= size + SNAIL_CHUNK_DATA_MAX;
  return len == size;
}

static uint8_t identify(uint8_t* f) {
  put_u32(f + SNAIL_IDENTIFY_REP_MAGIC, SNAIL_MAGIC);
  f[SNAIL_IDENTIFY_REP_PROTO_VERSION] = SNAIL_PROTO_VERSION;
  put_u32(f + SNAIL_IDENTIFY_REP_BUILD_ID, (uint32_t)SNAILFW_BUILD_ID);
  put_u16(f + SNAIL_IDENTIFY_REP_TABLE_CAPACITY, SNAILFW_TABLE_CAPACITY);
  put_u16(f + SNAIL_IDENTIFY_REP_TABLE_MAX_BYTES, SNAILFW_TABLE_BYTES_MAX);
  put_u16(f + SNAIL_IDENTIFY_REP_TICK_NS, SNAIL_TICK_NS);
  put_u16(f + SNAIL_IDENTIFY_REP_FRAME_US, SNAIL_FRAME_US);
  put_u32(f + SNAIL_IDENTIFY_REP_BAUD, SNAIL_BAUD);
  f[SNAIL_IDENTIFY_REP_CHUNK_DATA_MAX] = SNAIL_CHUNK_DATA_MAX;
  f[SNAIL_IDENTIFY_REP_CHANNELS] = SNAIL_TABLE_CHANNELS;
  return SNAIL_IDENTIFY_REP_SIZE;
}

static uint8_t status(const Device* dev, uint8_t* f) {
  PlayerSnapshot snap;
  player_snapshot(&dev->player, &snap);
  f[SNAIL_STATUS_REP_STATE] = snap.state;
  f[SNAIL_STATUS_REP_FAULTS] = (uint8_t)(snap.faults | dev->link_faults);
  put_u32(f + SNAIL_STATUS_REP_CYCLES_DONE, snap.cycles_done);
  put_u16(f + SNAIL_STATUS_REP_FRAME_IN_CYCLE, snap.frame_in_cycle);
  put_u16(f + SNAIL_STATUS_REP_CH0_TICKS, snap.ticks[0]);
  put_u16(f + SNAIL_STATUS_REP_CH1_TICKS, snap.ticks[1]);
  put_u16(f + SNAIL_STATUS_REP_FRAMES_OK, dev->counters->frames_ok);
  put_u16(f + SNAIL_STATUS_REP_CRC_ERRORS, dev->counters->crc_errors);
  put_u16(f + SNAIL_STATUS_REP_RESYNCS, dev->counters->resyncs);
  put_u16(f + SNAIL_STATUS_REP_DUPLICATES, dev->counters->duplicates);
  put_u32(f + SNAIL_STATUS_REP_TABLE_CRC32, dev->tables.committed ? dev->tables.in_use_crc32 : 0);
  return SNAIL_STATUS_REP_SIZE;
}

uint8_t device_handle(void* ctx, uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body) {
  Device* dev = (Device*)ctx;
  uint8_t* fields = body + 1;
  int8_t size = request_size(msg);
  uint8_t st = SNAIL_ST_OK;
  uint8_t n = 0;  // reply field bytes
  if (size < 0) {
    st = SNAIL_ST_UNKNOWN_MSG;
  } else if (!length_ok(msg, len, size)) {
    st = SNAIL_ST_BAD_LENGTH;
  } else if (msg == SNAIL_MSG_IDENTIFY) {
    n = identify(fields);
  } else if (msg == SNAIL_MSG_BEGIN) {
    uint16_t chunks = 0;
    st = table_begin(&dev->tables, table_u32(payload + SNAIL_BEGIN_REQ_TABLE_CRC32),
                     payload + SNAIL_BEGIN_REQ_HEADER, &chunks);
    put_u16(fields + SNAIL_BEGIN_REP_CHUNKS, chunks);
    n = SNAIL_BEGIN_REP_SIZE;
  } else if (msg == SNAIL_MSG_CHUNK) {
    st = table_chunk(&dev->tables, table_u16(payload + SNAIL_CHUNK_REQ_INDEX),
                     payload + SNAIL_CHUNK_REQ_DATA, (uint8_t)(len - SNAIL_CHUNK_REQ_DATA));
  } else if (msg == SNAIL_MSG_COMMIT) {
    uint32_t crc = 0;
    st = table_commit(&dev->tables, player_busy(&dev->player), &crc);
    put_u32(fields + SNAIL_COMMIT_REP_TABLE_CRC32, crc);
    body[0] = st;
    return 1 + SNAIL_COMMIT_REP_SIZE;  // table_crc32 is sent with any status
  } else if (msg == SNAIL_MSG_START) {
    st = player_start(&dev->player, table_in_use(&dev->tables),
                      table_u32(payload + SNAIL_START_REQ_CYCLES));
  } else if (msg == SNAIL_MSG_STOP) {
    player_stop(&dev->player);
  } else {
    n = status(dev, fields);
  }
  body[0] = st;
  return (uint8_t)(st == SNAIL_ST_OK ? 1 + n : 1);
}
