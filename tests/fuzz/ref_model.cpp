// The fuzz oracle's dispatcher and player: PROTOCOL.md re-read in wide integers, no shared code.
#include "ref_model.h"

#include <string.h>

#include "protocol.h"

uint32_t ref_u16(const uint8_t* p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }

uint32_t ref_u32(const uint8_t* p) { return ref_u16(p) | ref_u16(p + 2) << 16; }

static void put16(uint8_t* p, uint32_t v) {
  p[0] = (uint8_t)(v & 0xFF);
  p[1] = (uint8_t)((v >> 8) & 0xFF);
}

static void put32(uint8_t* p, uint32_t v) {
  put16(p, v & 0xFFFF);
  put16(p + 2, v >> 16);
}

size_t ref_table_len(uint8_t samples) { return 20 + 4 * (size_t)samples; }

void ref_init(RefDevice* d) {
  memset(d, 0, sizeof *d);
  d->player.state = SNAIL_STATE_IDLE;
}

int ref_busy(const RefDevice* d) {
  return d->player.state == SNAIL_STATE_RAMP || d->player.state == SNAIL_STATE_RUN;
}

// ---- Player (PROTOCOL.md "The table and its playback"), in 64-bit arithmetic.
static uint32_t lim(const uint8_t* t, int ch, int which) {  // which: 0 min, 1 max, 2 home
  return ref_u16(t + (ch ? 14 : 8) + 2 * which);
}

static uint32_t pulse(RefPlayer* p, int ch) {
  uint64_t at = p->pos % p->wrap;  // pos == wrap: the closing sample, sample 0's phase
  if (ch) at = (at + p->wrap - p->delay) % p->wrap;  // the head plays delay behind
  uint64_t i = at >> 24, f = (at >> 8) & 0xFFFF, j = (i + 1) % p->n;
  uint64_t v = (uint64_t)p->s[ch][i] * (65536 - f) + (uint64_t)p->s[ch][j] * f;
  uint64_t q = (v + (1u << 18)) >> 19;
  uint64_t lo = p->lo[ch], hi = p->hi[ch];
  uint64_t c = q < lo ? lo : q > hi ? hi : q;
  if (c != q) p->clamped = 1;
  return (uint32_t)c;
}

int ref_held_within(const RefPlayer* p, const uint8_t* table) {
  if (!p->known) return 1;  // the ramp starts at home, which BEGIN checked to lie within the limits
  for (int ch = 0; ch < 2; ch++) {
    if (p->cur[ch] < lim(table, ch, 0) || p->cur[ch] > lim(table, ch, 1)) return 0;
  }
  return 1;
}

void ref_table_committed(RefPlayer* p, const uint8_t* table) {
  p->live_step = ref_u32(table + 2);
  p->delay = p->delay_target = p->slew = 0;
}

void ref_start(RefPlayer* p, const uint8_t* table, size_t len, uint32_t crc, uint32_t cycles) {
  memcpy(p->table, table, len);
  p->table_crc = crc;
  p->n = table[1];
  p->step = p->live_step;
  p->ramp = ref_u16(table + 6);
  p->wrap = p->n << 24;
  for (int ch = 0; ch < 2; ch++) {
    p->lo[ch] = lim(table, ch, 0);
    p->hi[ch] = lim(table, ch, 1);
    for (uint64_t k = 0; k < p->n; k++) p->s[ch][k] = ref_u16(table + 20 + 2 * (ch * p->n + k));
  }
  p->clamped = 0;
  p->pos = 0;
  for (int ch = 0; ch < 2; ch++) {
    if (!p->known) p->cur[ch] = lim(p->table, ch, 2);
    p->target[ch] = pulse(p, ch);
  }
  p->state = SNAIL_STATE_RAMP;
  p->cycles_done = 0;
  p->cycles_goal = cycles;
  p->frame_in_cycle = 0;
}

int ref_tick(RefPlayer* p, uint32_t out[2]) {
  if (p->state == SNAIL_STATE_IDLE) return 0;
  if (p->state == SNAIL_STATE_RAMP) {
    uint32_t ramp = (uint32_t)p->ramp;
    for (int ch = 0; ch < 2; ch++) {
      uint32_t c = p->cur[ch], t = p->target[ch];
      p->cur[ch] = t > c ? (t - c < ramp ? t : c + ramp) : (c - t < ramp ? t : c - ramp);
    }
    p->known = 1;
    if (p->cur[0] == p->target[0] && p->cur[1] == p->target[1]) {
      p->state = SNAIL_STATE_RUN;
      p->pos = 0;
      p->frame_in_cycle = 0;
    }
  } else if (p->state == SNAIL_STATE_RUN) {
    p->cur[0] = pulse(p, 0);
    p->cur[1] = pulse(p, 1);
    if (p->pos == p->wrap) {
      p->state = SNAIL_STATE_HOLD;  // the last cycle's closing sample has played
      p->pos = 0;                   // (what LIVE_STATUS then reports)
    } else {
      if (p->delay < p->delay_target) {
        p->delay = p->delay_target - p->delay < p->slew ? p->delay_target : p->delay + p->slew;
      } else {
        p->delay = p->delay - p->delay_target < p->slew ? p->delay_target : p->delay - p->slew;
      }
      p->pos += p->step;
      p->frame_in_cycle++;
      if (p->pos >= p->wrap) {
        p->cycles_done++;
        p->frame_in_cycle = 0;
        if (p->cycles_goal != 0 && p->cycles_done >= p->cycles_goal) {
          p->pos = p->wrap;
        } else {
          p->pos -= p->wrap;
        }
      }
    }
  }
  out[0] = p->cur[0];
  out[1] = p->cur[1];
  return 1;
}

// ---- Dispatcher (PROTOCOL.md "Requests, replies", "Uploading a table").
int ref_header_status(const uint8_t* h) {
  uint64_t n = h[1], step = ref_u32(h + 2), ramp = ref_u16(h + 6);
  if (h[0] != 1 || n < 2 || n > 120) return SNAIL_ST_BAD_HEADER;
  uint64_t wrap = n << 24;
  if (step * 65535 < wrap || step > wrap / 2) return SNAIL_ST_BAD_HEADER;  // 2..65535 frames
  if (ramp < 1 || ramp > 50) return SNAIL_ST_BAD_HEADER;
  for (int ch = 0; ch < 2; ch++) {
    uint32_t lo = lim(h, ch, 0), hi = lim(h, ch, 1), home = lim(h, ch, 2);
    if (!(1000 <= lo && lo <= home && home <= hi && hi <= 5000)) return SNAIL_ST_BAD_LIMITS;
  }
  return SNAIL_ST_OK;
}

static int request_len_ok(uint8_t msg, size_t len) {
  switch (msg) {
    case SNAIL_MSG_IDENTIFY: case SNAIL_MSG_COMMIT: case SNAIL_MSG_STOP: case SNAIL_MSG_STATUS:
    case SNAIL_MSG_RELEASE:
      return len == 0;
    case SNAIL_MSG_BEGIN: return len == 24;
    case SNAIL_MSG_CHUNK: return len >= 3 && len <= 2 + 48;
    case SNAIL_MSG_START: return len == 4;
#ifdef SNAIL_MSG_LIVE
    case SNAIL_MSG_LIVE: return len == 12;
    case SNAIL_MSG_LIVE_STATUS: return len == 0;
#endif
#ifdef SNAIL_MSG_FEEDBACK
    case SNAIL_MSG_FEEDBACK: return len == 23;
    case SNAIL_MSG_FEEDBACK_STATUS: return len == 0;
#endif
#ifdef SNAIL_MSG_SAVE
    case SNAIL_MSG_SAVE: return len == 5 || len == 6;  // feedback (a 6th byte) may be left off
    case SNAIL_MSG_FORGET: return len == 0;
#endif
    default: return -1;
  }
}

static int begin(RefDevice* d, const uint8_t* pl, uint8_t* f, size_t* n) {
  d->uploading = 0;
  int st = ref_header_status(pl + 4);
  if (st != SNAIL_ST_OK) return st;
  d->uploading = 1;
  d->declared = ref_u32(pl);
  d->staged_len = ref_table_len(pl[4 + 1]);
  memset(d->staged, 0, sizeof d->staged);
  memcpy(d->staged, pl + 4, 20);
  d->chunks = (uint32_t)((d->staged_len - 20 + 47) / 48);
  d->next_chunk = 0;
  put16(f, d->chunks);
  *n = 2;
  return SNAIL_ST_OK;
}

static int chunk(RefDevice* d, const uint8_t* pl, size_t len) {
  if (!d->uploading) return SNAIL_ST_NO_UPLOAD;
  uint32_t index = ref_u16(pl);
  size_t body = d->staged_len - 20;
  int in_order = index == d->next_chunk || (d->next_chunk > 0 && index == d->next_chunk - 1);
  if (!in_order || index >= d->chunks) return SNAIL_ST_BAD_CHUNK;
  size_t at = (size_t)index * 48, want = body - at < 48 ? body - at : 48;
  if (len - 2 != want) return SNAIL_ST_BAD_CHUNK;
  memcpy(d->staged + 20 + at, pl + 2, want);
  if (index == d->next_chunk) d->next_chunk++;
  return SNAIL_ST_OK;
}

static int commit(RefDevice* d, uint8_t* f) {
  put32(f, 0);
  if (!d->uploading) return SNAIL_ST_NO_UPLOAD;
  d->uploading = 0;
  if (ref_busy(d)) return SNAIL_ST_BUSY;
  if (d->next_chunk != d->chunks) return SNAIL_ST_INCOMPLETE;
  uint32_t crc = ref_crc32(d->staged, d->staged_len);
  put32(f, crc);
  if (crc != d->declared) return SNAIL_ST_CRC_MISMATCH;
  for (size_t i = 20; i < d->staged_len; i += 2) {
    if (ref_u16(d->staged + i) > 40000) return SNAIL_ST_BAD_SAMPLES;
  }
  memcpy(d->in_use, d->staged, d->staged_len);
  d->in_use_len = d->staged_len;
  d->in_use_crc = crc;
  d->has_table = 1;
  ref_table_committed(&d->player, d->in_use);
  return SNAIL_ST_OK;
}

#ifdef SNAIL_MSG_LIVE
// LIVE (PROTOCOL.md "Live changes"): range checks against the table in use, then the step at once and the
// delay's target; outside RAMP and RUN the delay itself too. The running copy's step follows at once.
static int live(RefDevice* d, const uint8_t* pl) {
  if (!d->has_table) return SNAIL_ST_NO_TABLE;
  uint64_t n = d->in_use[1], wrap = n << 24;
  uint64_t step = ref_u32(pl), delay = ref_u32(pl + 4), slew = ref_u32(pl + 8);
  if (step * 65535 < wrap || step > wrap / 2 || delay >= wrap || slew < 1 || slew >= wrap) return SNAIL_ST_BAD_LIVE;
  RefPlayer* p = &d->player;
  p->live_step = p->step = step;
  p->delay_target = delay;
  p->slew = slew;
  if (!ref_busy(d)) p->delay = delay;
  return SNAIL_ST_OK;
}

static size_t live_status(const RefDevice* d, uint8_t* f) {
  const RefPlayer* p = &d->player;
  put32(f, (uint32_t)p->live_step);
  put32(f + 4, (uint32_t)p->delay);
  put32(f + 8, (uint32_t)p->delay_target);
  put32(f + 12, (uint32_t)p->slew);
  put32(f + 16, (uint32_t)p->pos);
  return 20;
}
#endif

static size_t identify(uint8_t* f) {
  put32(f, SNAIL_MAGIC);
  f[4] = SNAIL_PROTO_VERSION;
  put32(f + 5, 0);  // build id: the fuzz build passes none
  put16(f + 9, 120);
  put16(f + 11, 20 + 4 * 120);
  put16(f + 13, 500);
  put16(f + 15, 20000);
  put32(f + 17, 115200);
  f[21] = 48;
  f[22] = 2;
#ifdef SNAIL_MSG_FEEDBACK
  f[23] = 0;  // sensors: the fuzz target probes no bus
  return 24;
#else
  return 23;
#endif
}

static size_t status(const RefDevice* d, uint8_t* f) {
  const RefPlayer* p = &d->player;
  int pulses = p->state != SNAIL_STATE_IDLE;
  f[0] = (uint8_t)p->state;
  f[1] = (uint8_t)((p->clamped ? SNAIL_FAULT_CLAMPED : 0) | d->reset_faults);
  put32(f + 2, p->cycles_done);
  put16(f + 6, p->frame_in_cycle & 0xFFFF);
  put16(f + 8, pulses ? p->cur[0] : 0);
  put16(f + 10, pulses ? p->cur[1] : 0);
  put16(f + 12, d->frames_ok & 0xFFFF);
  put16(f + 14, d->rx.crc_errors & 0xFFFF);
  put16(f + 16, d->rx.resyncs & 0xFFFF);
  put16(f + 18, d->duplicates & 0xFFFF);
  put32(f + 20, d->has_table ? d->in_use_crc : 0);
#ifdef SNAIL_MSG_SAVE
  put32(f + 24, d->has_saved ? d->saved_crc : 0);
  f[28] = (uint8_t)(d->has_saved && d->saved_autorun);
  f[29] = d->boot;
#ifdef SNAIL_MSG_FEEDBACK
  f[30] = SNAIL_IMU_NONE;
  put16(f + 31, 0);  // slip_events: no sensor, no detection
  put32(f + 33, 0);  // slip_um
  return 37;
#else
  return 30;
#endif
#else
  return 24;
#endif
}

#ifdef SNAIL_MSG_SAVE
// SAVE: the saved_crc32 field goes with any status (on a refusal: the table saved before, as
// snailsim sends it; PROTOCOL.md does not say).
static int save(RefDevice* d, const uint8_t* pl, size_t len, uint8_t* f) {
  put32(f, d->has_saved ? d->saved_crc : 0);
  int keep = len > 5 ? pl[5] : 0;
  if (pl[0] > 1 || keep > 1) return SNAIL_ST_BAD_ARG;
  if (!d->has_table) return SNAIL_ST_NO_TABLE;
  if (keep) return SNAIL_ST_NO_IMU;  // the feedback kept needs a sensor: the fuzz target has none
  d->has_saved = 1;
  d->saved_autorun = pl[0];
  d->saved_crc = d->in_use_crc;
  put32(f, d->saved_crc);
  return SNAIL_ST_OK;
}
#endif

#ifdef SNAIL_MSG_FEEDBACK
// Without a sensor (PROTOCOL.md): mode off is always OK, any other mode NO_IMU; the status shows no sensor,
// nothing read, nothing evaluated, and the player's step.
static int feedback(const uint8_t* pl) { return pl[0] == SNAIL_FB_MODE_OFF ? SNAIL_ST_OK : SNAIL_ST_NO_IMU; }

static size_t feedback_status(const RefDevice* d, uint8_t* f) {
  for (int i = 0; i < 28; i++) f[i] = 0;
  f[1] = SNAIL_IMU_NONE;
  put32(f + 24, (uint32_t)d->player.live_step);
  return 28;
}
#endif

int ref_is_save(uint8_t msg) {
#ifdef SNAIL_MSG_SAVE
  return msg == SNAIL_MSG_SAVE;
#else
  (void)msg;
  return 0;
#endif
}

size_t ref_execute(RefDevice* d, uint8_t msg, const uint8_t* pl, size_t len, uint8_t* body) {
  uint8_t* f = body + 1;
  size_t n = 0;
  int st = SNAIL_ST_OK;
  int ok = request_len_ok(msg, len);
  if (ok < 0) {
    st = SNAIL_ST_UNKNOWN_MSG;
  } else if (!ok) {
    st = SNAIL_ST_BAD_LENGTH;  // an unread request: the status byte alone, `always` fields too
  } else if (msg == SNAIL_MSG_IDENTIFY) {
    n = identify(f);
  } else if (msg == SNAIL_MSG_BEGIN) {
    st = begin(d, pl, f, &n);
  } else if (msg == SNAIL_MSG_CHUNK) {
    st = chunk(d, pl, len);
  } else if (msg == SNAIL_MSG_COMMIT) {
    st = commit(d, f);
    n = 4;
  } else if (msg == SNAIL_MSG_START) {
    if (ref_busy(d)) {
      st = SNAIL_ST_BUSY;
    } else if (!d->has_table) {
      st = SNAIL_ST_NO_TABLE;
    } else if (!ref_held_within(&d->player, d->in_use)) {
      st = SNAIL_ST_HELD_OUTSIDE;
    } else {
      ref_start(&d->player, d->in_use, d->in_use_len, d->in_use_crc, ref_u32(pl));
    }
  } else if (msg == SNAIL_MSG_STOP) {
    if (ref_busy(d)) d->player.state = SNAIL_STATE_HOLD;
  } else if (msg == SNAIL_MSG_RELEASE) {
    d->player.state = SNAIL_STATE_IDLE;
    d->player.known = 0;
#ifdef SNAIL_MSG_LIVE
  } else if (msg == SNAIL_MSG_LIVE) {
    st = live(d, pl);
  } else if (msg == SNAIL_MSG_LIVE_STATUS) {
    n = live_status(d, f);
#endif
#ifdef SNAIL_MSG_FEEDBACK
  } else if (msg == SNAIL_MSG_FEEDBACK) {
    st = feedback(pl);
  } else if (msg == SNAIL_MSG_FEEDBACK_STATUS) {
    n = feedback_status(d, f);
#endif
#ifdef SNAIL_MSG_SAVE
  } else if (msg == SNAIL_MSG_SAVE) {
    st = save(d, pl, len, f);
    n = 4;
  } else if (msg == SNAIL_MSG_FORGET) {
    d->has_saved = 0;
#endif
  } else {
    n = status(d, f);
  }
  body[0] = (uint8_t)st;
  int always = ok > 0 && (msg == SNAIL_MSG_COMMIT || ref_is_save(msg));  // own checks' statuses
  if (st != SNAIL_ST_OK && !always) n = 0;
  return 1 + n;
}
