// Dispatcher: checks each message's length, runs it on the tables, the player and the store, builds the reply.
#include "device.h"

#include "config.h"
#include "le_bytes.h"

void device_init(Device* dev, const LinkCounters* counters) {
  table_init(&dev->tables);
  player_init(&dev->player);
  dev->link_faults = 0;
  dev->reset_faults = 0;
  dev->counters = counters;
  dev->eeprom = 0;
  dev->boot = SNAIL_BOOT_NONE;
  dev->saved_autorun = 0;
  dev->saved_crc32 = 0;
  dev->hang = 0;
  imu_probe(&dev->imu, 0);  // no sensor until setup probes the bus
  slip_init(&dev->slip);
  for (uint8_t i = 0; i < 2; i++) {
    dev->frame_run[i] = 0;
    dev->frame_phase[i] = 0;
  }
  for (uint8_t i = 0; i < SNAIL_FEEDBACK_REQ_SIZE; i++) dev->feedback[i] = 0;
}

void device_frame(Device* dev, uint8_t run, uint32_t pos) {
  int16_t a[SNAIL_FB_SAMPLES_PER_FRAME];
  uint8_t sensed = imu_take_frame(&dev->imu, a);
  if (!sensed) dev->slip.p.mode = SNAIL_FB_MODE_OFF;  // LOST: detection and feedback stop
  if (sensed && dev->frame_run[1] && slip_frame(&dev->slip, dev->frame_phase[1], a) &&
      dev->slip.p.mode == SNAIL_FB_MODE_ADAPT) {
    dev->player.step = slip_adapt(&dev->slip, dev->player.step);  // as LIVE: delay and slew unchanged
  }
  dev->frame_run[1] = dev->frame_run[0];
  dev->frame_phase[1] = dev->frame_phase[0];
  dev->frame_run[0] = run;
  dev->frame_phase[0] = run ? slip_phase(pos, dev->player.n) : 0;
}

// What the EEPROM holds now: a valid record sets saved_crc32 and saved_autorun, anything else clears them.
static uint8_t recheck_saved(Device* dev, StoredRecord* rec) {
  uint8_t found = store_check(dev->eeprom, rec);
  uint8_t valid = found == SNAIL_BOOT_LOADED;
  dev->saved_crc32 = valid ? rec->table_crc32 : 0;
  dev->saved_autorun = valid ? rec->autorun : 0;
  return found;
}

// The saved FEEDBACK, as FEEDBACK would take it (its checks passed when it was given; a table of the same samples).
static void __attribute__((noinline)) boot_feedback(Device* dev, const StoredRecord* rec) {
  store_read_feedback(dev->eeprom, rec->length, dev->feedback);
  SlipParams p;
  slip_parse(dev->feedback, &p);
  if (p.mode != SNAIL_FB_MODE_OFF && slip_params_ok(&p, table_in_use(&dev->tables)[SNAIL_HDR_SAMPLES])) {
    slip_set(&dev->slip, &p);
  }
}

void device_boot(Device* dev, const Eeprom* eeprom, uint8_t reset_faults) {
  dev->eeprom = eeprom;
  dev->reset_faults = reset_faults;
  if (!eeprom) return;
  StoredRecord rec;
  uint8_t found = recheck_saved(dev, &rec);
  dev->boot = found;
  if (found != SNAIL_BOOT_LOADED) return;
  store_read_table(eeprom, table_staging(&dev->tables), rec.length);
  if (table_install(&dev->tables, rec.table_crc32) != SNAIL_ST_OK) {
    dev->boot = SNAIL_BOOT_CORRUPT;
    dev->saved_crc32 = 0;
    dev->saved_autorun = 0;
    return;
  }
  player_table_changed(&dev->player, table_in_use(&dev->tables));
  if (rec.feedback && dev->imu.state == SNAIL_IMU_OK) boot_feedback(dev, &rec);  // without a sensor: the table alone
  if (rec.autorun && player_start(&dev->player, table_in_use(&dev->tables), rec.cycles) == SNAIL_ST_OK) {
    dev->boot = SNAIL_BOOT_AUTORUN;
  }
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
    case SNAIL_MSG_SAVE: return SNAIL_SAVE_REQ_SIZE_MIN;  // feedback may be left off
    case SNAIL_MSG_FORGET: return SNAIL_FORGET_REQ_SIZE;
    case SNAIL_MSG_RELEASE: return SNAIL_RELEASE_REQ_SIZE;
    case SNAIL_MSG_LIVE: return SNAIL_LIVE_REQ_SIZE;
    case SNAIL_MSG_LIVE_STATUS: return SNAIL_LIVE_STATUS_REQ_SIZE;
    case SNAIL_MSG_FEEDBACK: return SNAIL_FEEDBACK_REQ_SIZE;
    case SNAIL_MSG_FEEDBACK_STATUS: return SNAIL_FEEDBACK_STATUS_REQ_SIZE;
#ifdef SNAILFW_TEST_HOOKS
    case SNAIL_MSG_TEST_HANG: return SNAIL_TEST_HANG_REQ_SIZE;
#endif
    default: return -1;
  }
}

static uint8_t length_ok(uint8_t msg, uint8_t len, int8_t size) {
  if (msg == SNAIL_MSG_CHUNK) return len > size && len <= size + SNAIL_CHUNK_DATA_MAX;
  if (msg == SNAIL_MSG_SAVE) return len == size || len == SNAIL_SAVE_REQ_SIZE;
  return len == size;
}

static uint8_t identify(uint8_t* f, uint8_t sensors) {
  le_put_u32(f + SNAIL_IDENTIFY_REP_MAGIC, SNAIL_MAGIC);
  f[SNAIL_IDENTIFY_REP_PROTO_VERSION] = SNAIL_PROTO_VERSION;
  le_put_u32(f + SNAIL_IDENTIFY_REP_BUILD_ID, (uint32_t)SNAILFW_BUILD_ID);
  le_put_u16(f + SNAIL_IDENTIFY_REP_TABLE_CAPACITY, SNAILFW_TABLE_CAPACITY);
  le_put_u16(f + SNAIL_IDENTIFY_REP_TABLE_MAX_BYTES, SNAILFW_TABLE_BYTES_MAX);
  le_put_u16(f + SNAIL_IDENTIFY_REP_TICK_NS, SNAIL_TICK_NS);
  le_put_u16(f + SNAIL_IDENTIFY_REP_FRAME_US, SNAIL_FRAME_US);
  le_put_u32(f + SNAIL_IDENTIFY_REP_BAUD, SNAIL_BAUD);
  f[SNAIL_IDENTIFY_REP_CHUNK_DATA_MAX] = SNAIL_CHUNK_DATA_MAX;
  f[SNAIL_IDENTIFY_REP_CHANNELS] = SNAIL_TABLE_CHANNELS;
  f[SNAIL_IDENTIFY_REP_SENSORS] = sensors;
  return SNAIL_IDENTIFY_REP_SIZE;
}

static uint8_t status(const Device* dev, uint8_t* f) {
  PlayerSnapshot snap;
  player_snapshot(&dev->player, &snap);
  f[SNAIL_STATUS_REP_STATE] = snap.state;
  f[SNAIL_STATUS_REP_FAULTS] = (uint8_t)(snap.faults | dev->link_faults | dev->reset_faults);
  le_put_u32(f + SNAIL_STATUS_REP_CYCLES_DONE, snap.cycles_done);
  le_put_u16(f + SNAIL_STATUS_REP_FRAME_IN_CYCLE, snap.frame_in_cycle);
  le_put_u16(f + SNAIL_STATUS_REP_CH0_TICKS, snap.ticks[0]);
  le_put_u16(f + SNAIL_STATUS_REP_CH1_TICKS, snap.ticks[1]);
  le_put_u16(f + SNAIL_STATUS_REP_FRAMES_OK, dev->counters->frames_ok);
  le_put_u16(f + SNAIL_STATUS_REP_CRC_ERRORS, dev->counters->crc_errors);
  le_put_u16(f + SNAIL_STATUS_REP_RESYNCS, dev->counters->resyncs);
  le_put_u16(f + SNAIL_STATUS_REP_DUPLICATES, dev->counters->duplicates);
  le_put_u32(f + SNAIL_STATUS_REP_TABLE_CRC32, dev->tables.committed ? dev->tables.in_use_crc32 : 0);
  le_put_u32(f + SNAIL_STATUS_REP_SAVED_CRC32, dev->saved_crc32);
  f[SNAIL_STATUS_REP_AUTORUN] = dev->saved_autorun;
  f[SNAIL_STATUS_REP_BOOT] = dev->boot;
  f[SNAIL_STATUS_REP_IMU] = dev->imu.state;
  le_put_u16(f + SNAIL_STATUS_REP_SLIP_EVENTS, dev->slip.events);
  le_put_u32(f + SNAIL_STATUS_REP_SLIP_UM, dev->slip.slip_um);
  return SNAIL_STATUS_REP_SIZE;
}

// FEEDBACK: mode off always OK; otherwise NO_IMU without a sensor that answers, NO_TABLE without a table,
// BAD_FEEDBACK out of range (PROTOCOL.md), else the detector (and the controller) from the next frame on.
static uint8_t __attribute__((noinline)) feedback(Device* dev, const uint8_t* payload) {
  SlipParams p;
  slip_parse(payload, &p);
  if (p.mode != SNAIL_FB_MODE_OFF) {
    if (dev->imu.state != SNAIL_IMU_OK) return SNAIL_ST_NO_IMU;
    const uint8_t* table = table_in_use(&dev->tables);
    if (!table) return SNAIL_ST_NO_TABLE;
    if (!slip_params_ok(&p, table[SNAIL_HDR_SAMPLES])) return SNAIL_ST_BAD_FEEDBACK;
  }
  slip_set(&dev->slip, &p);
  if (p.mode != SNAIL_FB_MODE_OFF) {
    for (uint8_t i = 0; i < SNAIL_FEEDBACK_REQ_SIZE; i++) dev->feedback[i] = payload[i];
  }
  return SNAIL_ST_OK;
}

static uint8_t feedback_status(const Device* dev, uint8_t* f) {
  const Slip* s = &dev->slip;
  f[SNAIL_FEEDBACK_STATUS_REP_MODE] = dev->imu.state == SNAIL_IMU_OK ? s->p.mode : SNAIL_FB_MODE_OFF;
  f[SNAIL_FEEDBACK_STATUS_REP_IMU] = dev->imu.state;
  le_put_u32(f + SNAIL_FEEDBACK_STATUS_REP_SAMPLES, dev->imu.samples);
  le_put_u16(f + SNAIL_FEEDBACK_STATUS_REP_ACCEL, (uint16_t)dev->imu.last);
  le_put_u16(f + SNAIL_FEEDBACK_STATUS_REP_BIAS, (uint16_t)(int16_t)s->bias);
  le_put_u32(f + SNAIL_FEEDBACK_STATUS_REP_CYCLES, s->cycles);
  le_put_u32(f + SNAIL_FEEDBACK_STATUS_REP_LAST_SLIP_UM, (uint32_t)s->last_slip_um);
  le_put_u16(f + SNAIL_FEEDBACK_STATUS_REP_SLIP_EVENTS, s->events);
  le_put_u32(f + SNAIL_FEEDBACK_STATUS_REP_SLIP_UM, s->slip_um);
  le_put_u32(f + SNAIL_FEEDBACK_STATUS_REP_STEP, dev->player.step);
  return SNAIL_FEEDBACK_STATUS_REP_SIZE;
}

// LIVE: the player's verdict on the new step, delay and slew for the table in use.
static uint8_t live(Device* dev, const uint8_t* payload) {
  return player_live(&dev->player, table_in_use(&dev->tables), le_u32(payload + SNAIL_LIVE_REQ_STEP),
                     le_u32(payload + SNAIL_LIVE_REQ_DELAY), le_u32(payload + SNAIL_LIVE_REQ_SLEW));
}

static uint8_t live_status(const Device* dev, uint8_t* f) {
  const Player* p = &dev->player;
  le_put_u32(f + SNAIL_LIVE_STATUS_REP_STEP, p->step);
  le_put_u32(f + SNAIL_LIVE_STATUS_REP_DELAY, p->delay);
  le_put_u32(f + SNAIL_LIVE_STATUS_REP_DELAY_TARGET, p->delay_target);
  le_put_u32(f + SNAIL_LIVE_STATUS_REP_SLEW, p->slew);
  le_put_u32(f + SNAIL_LIVE_STATUS_REP_POS, p->pos);
  return SNAIL_LIVE_STATUS_REP_SIZE;
}

// SAVE: BAD_ARG, NO_TABLE (*saved is then the valid saved record's CRC-32), or the store's verdict
// (*saved is the CRC-32 read back). The table in use and the player are not touched.
static uint8_t save(Device* dev, const uint8_t* payload, uint8_t len, uint32_t* saved) {
  *saved = dev->saved_crc32;
  uint8_t autorun = payload[SNAIL_SAVE_REQ_AUTORUN];
  uint8_t keep = len > SNAIL_SAVE_REQ_FEEDBACK ? payload[SNAIL_SAVE_REQ_FEEDBACK] : 0;
  if (autorun > 1 || keep > 1) return SNAIL_ST_BAD_ARG;
  const uint8_t* table = table_in_use(&dev->tables);
  if (!table) return SNAIL_ST_NO_TABLE;
  if (keep && dev->imu.state != SNAIL_IMU_OK) return SNAIL_ST_NO_IMU;
  if (keep && dev->slip.p.mode == SNAIL_FB_MODE_OFF) return SNAIL_ST_BAD_FEEDBACK;
  if (!dev->eeprom) return SNAIL_ST_EEPROM_FAIL;
  uint8_t st = store_save(dev->eeprom, table, table_in_use_length(&dev->tables), dev->tables.in_use_crc32,
                          autorun, le_u32(payload + SNAIL_SAVE_REQ_CYCLES), keep ? dev->feedback : 0, saved);
  if (st == SNAIL_ST_OK) {
    dev->saved_crc32 = *saved;
    dev->saved_autorun = autorun;
  } else {
    StoredRecord rec;
    recheck_saved(dev, &rec);  // whatever the EEPROM holds now
  }
  return st;
}

// FORGET: clears the magic; EEPROM_FAIL when it still reads as set.
static uint8_t forget(Device* dev) {
  if (!dev->eeprom) return SNAIL_ST_EEPROM_FAIL;
  store_forget(dev->eeprom);
  StoredRecord rec;
  return recheck_saved(dev, &rec) == SNAIL_BOOT_NONE ? SNAIL_ST_OK : SNAIL_ST_EEPROM_FAIL;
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
    n = identify(fields, dev->imu.state != SNAIL_IMU_NONE);
  } else if (msg == SNAIL_MSG_BEGIN) {
    uint16_t chunks = 0;
    st = table_begin(&dev->tables, le_u32(payload + SNAIL_BEGIN_REQ_TABLE_CRC32),
                     payload + SNAIL_BEGIN_REQ_HEADER, &chunks);
    le_put_u16(fields + SNAIL_BEGIN_REP_CHUNKS, chunks);
    n = SNAIL_BEGIN_REP_SIZE;
  } else if (msg == SNAIL_MSG_CHUNK) {
    st = table_chunk(&dev->tables, le_u16(payload + SNAIL_CHUNK_REQ_INDEX),
                     payload + SNAIL_CHUNK_REQ_DATA, (uint8_t)(len - SNAIL_CHUNK_REQ_DATA));
  } else if (msg == SNAIL_MSG_COMMIT) {
    uint32_t crc = 0;
    st = table_commit(&dev->tables, player_busy(&dev->player), &crc);
    if (st == SNAIL_ST_OK) {
      player_table_changed(&dev->player, table_in_use(&dev->tables));
      dev->slip.p.mode = SNAIL_FB_MODE_OFF;  // the window and travel were the old table's
    }
    le_put_u32(fields + SNAIL_COMMIT_REP_TABLE_CRC32, crc);
    body[0] = st;
    return 1 + SNAIL_COMMIT_REP_SIZE;  // table_crc32 is sent with any status
  } else if (msg == SNAIL_MSG_START) {
    st = player_start(&dev->player, table_in_use(&dev->tables),
                      le_u32(payload + SNAIL_START_REQ_CYCLES));
    if (st == SNAIL_ST_OK) slip_start(&dev->slip);
  } else if (msg == SNAIL_MSG_STOP) {
    player_stop(&dev->player);
  } else if (msg == SNAIL_MSG_RELEASE) {
    player_release(&dev->player);
  } else if (msg == SNAIL_MSG_LIVE) {
    st = live(dev, payload);
  } else if (msg == SNAIL_MSG_LIVE_STATUS) {
    n = live_status(dev, fields);
  } else if (msg == SNAIL_MSG_FEEDBACK) {
    st = feedback(dev, payload);
  } else if (msg == SNAIL_MSG_FEEDBACK_STATUS) {
    n = feedback_status(dev, fields);
  } else if (msg == SNAIL_MSG_SAVE) {
    uint32_t saved = 0;
    st = save(dev, payload, len, &saved);
    le_put_u32(fields + SNAIL_SAVE_REP_SAVED_CRC32, saved);
    body[0] = st;
    return 1 + SNAIL_SAVE_REP_SIZE;  // saved_crc32 is sent with any status
  } else if (msg == SNAIL_MSG_FORGET) {
    st = forget(dev);
#ifdef SNAILFW_TEST_HOOKS
  } else if (msg == SNAIL_MSG_TEST_HANG) {
    dev->hang = 1;
#endif
  } else {
    n = status(dev, fields);
  }
  body[0] = st;
  return (uint8_t)(st == SNAIL_ST_OK ? 1 + n : 1);
}
