// Fixed-point table playback: u32 phase, linear interpolation in 1/8 tick, clamping, ramp, cycles.
#include "player.h"

#include "table.h"

void player_init(Player* p) {
  p->samples = 0;
  p->n = 0;
  p->step = 0;
  p->ramp_ticks = 0;
  p->state = SNAIL_STATE_IDLE;
  p->faults = 0;
  p->known = 0;
  p->pos = 0;
  p->cycles_done = 0;
  p->cycles_goal = 0;
  p->frame_in_cycle = 0;
  p->delay = 0;
  p->delay_target = 0;
  p->slew = 0;
  for (uint8_t ch = 0; ch < 2; ch++) {
    p->min_ticks[ch] = 0;
    p->max_ticks[ch] = 0;
    p->cur[ch] = 0;
    p->target[ch] = 0;
  }
}

uint16_t player_pulse(const uint8_t* samples, uint8_t n, uint32_t pos) {
  uint8_t i = (uint8_t)(pos >> 24);
  uint16_t f = (uint16_t)(pos >> 8);
  uint8_t j = (uint8_t)(i + 1 == n ? 0 : i + 1);
  uint32_t si = le_u16(samples + 2 * (uint16_t)i);
  uint32_t sj = le_u16(samples + 2 * (uint16_t)j);
  // si * (65536 - f) + sj * f with one multiply: the same integer, in [0, 40000 * 65536] < 2^32, so
  // the u32 wrap-around of (sj - si) * f when sj < si cancels exactly.
  uint32_t v = (si << 16) + (sj - si) * f;
  return (uint16_t)((v + (1UL << 18)) >> 19);
}

static uint16_t clamp(Player* p, uint8_t ch, uint16_t ticks) {
  if (ticks < p->min_ticks[ch]) {
    p->faults |= SNAIL_FAULT_CLAMPED;
    return p->min_ticks[ch];
  }
  if (ticks > p->max_ticks[ch]) {
    p->faults |= SNAIL_FAULT_CLAMPED;
    return p->max_ticks[ch];
  }
  return ticks;
}

// Channel ch's phase: the tail's pos, the head's pos - delay modulo wrap (pos < wrap, delay < wrap).
static uint32_t phase_of(const Player* p, uint8_t ch) {
  if (!ch) return p->pos;
  return p->pos >= p->delay ? p->pos - p->delay : p->pos + (player_wrap(p) - p->delay);
}

static uint16_t pulse_now(Player* p, uint8_t ch) {
  return clamp(p, ch, player_pulse(p->samples + (ch ? 2 * (uint16_t)p->n : 0), p->n, phase_of(p, ch)));
}

uint8_t player_busy(const Player* p) {
  return p->state == SNAIL_STATE_RAMP || p->state == SNAIL_STATE_RUN;
}

void player_table_changed(Player* p, const uint8_t* table) {
  p->step = le_u32(table + SNAIL_HDR_STEP);
  p->delay = 0;
  p->delay_target = 0;
  p->slew = 0;
}

uint8_t player_live(Player* p, const uint8_t* table, uint32_t step, uint32_t delay, uint32_t slew) {
  if (!table) return SNAIL_ST_NO_TABLE;
  uint8_t n = table[SNAIL_HDR_SAMPLES];
  uint32_t wrap = (uint32_t)n << 24;
  if (!table_step_ok(n, step) || delay >= wrap || slew == 0 || slew >= wrap) return SNAIL_ST_BAD_LIVE;
  p->step = step;
  p->delay_target = delay;
  p->slew = slew;
  if (!player_busy(p)) p->delay = delay;
  return SNAIL_ST_OK;
}

static void load(Player* p, const uint8_t* table) {
  p->samples = table + SNAIL_TABLE_HEADER_SIZE;
  p->n = table[SNAIL_HDR_SAMPLES];
  if (!p->slew) player_table_changed(p, table);
  p->ramp_ticks = le_u16(table + SNAIL_HDR_RAMP_TICKS);
  for (uint8_t ch = 0; ch < 2; ch++) {
    const uint8_t* limits = table + (ch ? SNAIL_HDR_CH1_MIN_TICKS : SNAIL_HDR_CH0_MIN_TICKS);
    p->min_ticks[ch] = le_u16(limits);
    p->max_ticks[ch] = le_u16(limits + 2);
  }
}

// 1 when the held pulses cur lie within the limits of table on both channels (the ramp from them to
// the clamped first setpoint then stays within the limits: it moves monotonically between the two).
static uint8_t held_within(const Player* p, const uint8_t* table) {
  for (uint8_t ch = 0; ch < 2; ch++) {
    const uint8_t* limits = table + (ch ? SNAIL_HDR_CH1_MIN_TICKS : SNAIL_HDR_CH0_MIN_TICKS);
    if (p->cur[ch] < le_u16(limits) || p->cur[ch] > le_u16(limits + 2)) return 0;
  }
  return 1;
}

uint8_t player_start(Player* p, const uint8_t* table, uint32_t cycles) {
  if (p->state == SNAIL_STATE_RAMP || p->state == SNAIL_STATE_RUN) return SNAIL_ST_BUSY;
  if (!table) return SNAIL_ST_NO_TABLE;
  if (p->known && !held_within(p, table)) return SNAIL_ST_HELD_OUTSIDE;
  load(p, table);
  p->faults &= (uint8_t)~SNAIL_FAULT_CLAMPED;
  p->pos = 0;
  for (uint8_t ch = 0; ch < 2; ch++) {
    if (!p->known) p->cur[ch] = le_u16(table + (ch ? SNAIL_HDR_CH1_HOME_TICKS : SNAIL_HDR_CH0_HOME_TICKS));
    p->target[ch] = pulse_now(p, ch);
  }
  p->state = SNAIL_STATE_RAMP;
  p->cycles_done = 0;
  p->cycles_goal = cycles;
  p->frame_in_cycle = 0;
  return SNAIL_ST_OK;
}

void player_stop(Player* p) {
  if (p->state == SNAIL_STATE_RAMP || p->state == SNAIL_STATE_RUN) p->state = SNAIL_STATE_HOLD;
}

void player_release(Player* p) {
  p->state = SNAIL_STATE_IDLE;
  p->known = 0;
}

static uint16_t toward(uint16_t cur, uint16_t target, uint16_t ramp) {
  if (target > cur) return (uint16_t)(cur + (target - cur < ramp ? target - cur : ramp));
  return (uint16_t)(cur - (cur - target < ramp ? cur - target : ramp));
}

// One RUN frame. pos == wrap only after the last cycle's wrap: that frame plays the cycle's closing
// sample (phase wrap, which is sample 0's) and the player then holds it.
static void run_frame(Player* p) {
  uint32_t wrap = player_wrap(p);
  if (p->pos == wrap) {
    p->pos = 0;
    p->state = SNAIL_STATE_HOLD;
  }
  p->cur[0] = pulse_now(p, 0);
  p->cur[1] = pulse_now(p, 1);
  if (p->state == SNAIL_STATE_HOLD) return;
  if (p->delay_target > p->delay) {
    uint32_t d = p->delay_target - p->delay;
    p->delay += d < p->slew ? d : p->slew;
  } else {
    uint32_t d = p->delay - p->delay_target;
    p->delay -= d < p->slew ? d : p->slew;
  }
  p->frame_in_cycle++;
  uint32_t room = wrap - p->pos;  // pos + step >= wrap, without overflowing u32
  if (p->step < room) {
    p->pos += p->step;
    return;
  }
  p->pos = p->step - room;
  p->cycles_done++;
  p->frame_in_cycle = 0;
  if (p->cycles_goal != 0 && p->cycles_done >= p->cycles_goal) p->pos = wrap;
}

uint8_t player_tick(Player* p, uint16_t out[2]) {
  if (p->state == SNAIL_STATE_IDLE) return 0;
  if (p->state == SNAIL_STATE_RAMP) {
    p->cur[0] = toward(p->cur[0], p->target[0], p->ramp_ticks);
    p->cur[1] = toward(p->cur[1], p->target[1], p->ramp_ticks);
    p->known = 1;
    if (p->cur[0] == p->target[0] && p->cur[1] == p->target[1]) {
      p->state = SNAIL_STATE_RUN;
      p->pos = 0;
      p->frame_in_cycle = 0;
    }
  } else if (p->state == SNAIL_STATE_RUN) {
    run_frame(p);
  }
  out[0] = p->cur[0];
  out[1] = p->cur[1];
  return 1;
}

void player_snapshot(const Player* p, PlayerSnapshot* snap) {
  snap->state = p->state;
  snap->faults = p->faults;
  snap->cycles_done = p->cycles_done;
  snap->frame_in_cycle = p->frame_in_cycle;
  uint8_t pulses = p->state != SNAIL_STATE_IDLE;
  snap->ticks[0] = pulses ? p->cur[0] : 0;
  snap->ticks[1] = pulses ? p->cur[1] : 0;
}
