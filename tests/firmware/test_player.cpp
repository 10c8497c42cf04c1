// Playback: the cosine-line gait against its analytic pulses, clamping, ramp, hold, cycles, drift.
#include <math.h>

#include "check.h"
#include "fixture.h"
#include "suites.h"

// The paper's cosine-line gait (A = 29 mm, B = 113 mm, cycle 3T/2) through the calibration
// tail us = 1500 + 20 (L - 113), head us = 1500 - 20 (L - 113).
struct Gait {
  uint16_t t10;  // T in tenths of a second
  uint8_t quarter;  // phi = quarter * T / 4
  uint8_t n;
};

static double gait_ticks(const Gait* g, uint8_t ch, double t) {
  double period = g->t10 / 10.0;
  double cycle = 1.5 * period;
  double u = t - (ch ? g->quarter * period / 4.0 : 0.0);
  u = fmod(u, cycle);
  if (u < 0) u += cycle;
  double length_mm = u < period ? 29.0 * cos(2.0 * M_PI * u / period) + 113.0 : 142.0;
  double us = ch ? 1500.0 - 20.0 * (length_mm - 113.0) : 1500.0 + 20.0 * (length_mm - 113.0);
  return 2.0 * us;
}

// The gait's knot k in 1/8 tick (phase k / n of the cycle).
static double knot(const Gait* g, uint8_t ch, int16_t k) {
  double cycle = 1.5 * g->t10 / 10.0;
  k = (int16_t)((k + g->n) % g->n);
  return 8.0 * gait_ticks(g, ch, cycle * k / g->n);
}

// Sample k with the pre-correction s_k = f_k - (f_{k-1} - 2 f_k + f_{k+1}) / 16.
static uint16_t memo_key = 0xFFFF;  // the last sample computed: each is read twice (two bytes)
static uint16_t memo;

static uint16_t gait_sample(const void* ctx, uint8_t ch, uint8_t k) {
  uint16_t key = (uint16_t)(ch * 256u + k);
  if (key == memo_key) return memo;
  const Gait* g = (const Gait*)ctx;
  double f = knot(g, ch, k);
  double s = f - (knot(g, ch, (int16_t)(k - 1)) - 2.0 * f + knot(g, ch, (int16_t)(k + 1))) / 16.0;
  memo_key = key;
  memo = (uint16_t)(s + 0.5);
  return memo;
}

// step = n * 2^24 / (75 T frames), rounded to the nearest integer (T = t10 / 10 s).
static uint32_t gait_step(const Gait* g) {
  uint64_t num = (uint64_t)g->n << 25;
  uint64_t den = 15u * (uint64_t)g->t10;
  return (uint32_t)((num + den / 2) / den);
}

static TableSpec gait_spec(const Gait* g) {
  memo_key = 0xFFFF;
  TableSpec s = {g->n, gait_step(g), 50, {1000, 1000}, {5000, 5000}, {3000, 3000}, gait_sample, g};
  return s;
}

static bool start_gait(const Gait* g, uint32_t cycles) {
  fx_reset();
  TableSpec spec = gait_spec(g);
  TableSource src = fx_spec_source(&spec);
  if (!CHECK_EQ(fx_upload(&src), SNAIL_ST_OK)) return false;
  if (!CHECK_EQ(fx_start(cycles), SNAIL_ST_OK)) return false;
  fx_ramp_to_run(1000);
  return CHECK_EQ(fx_device.player.state, SNAIL_STATE_RUN);
}

static void gait_exactness(void) {
  const uint16_t periods[] = {20, 37, 100, 200};
  for (uint8_t p = 0; p < 4; p++) {
    for (uint8_t q = 0; q <= 5; q++) {
      Gait g = {periods[p], q, 120};
      if (!start_gait(&g, 0)) continue;
      uint16_t frames = (uint16_t)((75u * periods[p] + 9) / 10);  // a whole cycle, rounded up
      double worst = 0;
      for (uint16_t m = 0; m <= frames; m++) {
        uint16_t out[2];
        fx_tick(out);
        for (uint8_t ch = 0; ch < 2; ch++) {
          double err = fabs(out[ch] - gait_ticks(&g, ch, m * 0.02));
          if (err > worst) worst = err;
        }
      }
      if (!CHECK(worst <= 1.0)) {
        check_out_text(TEXT("  T*10="));
        check_out_u32(periods[p]);
        check_out_text(TEXT(" phi*4/T="));
        check_out_u32(q);
        check_out_text(TEXT(" worst error (1/1000 tick)="));
        check_out_u32((uint32_t)(worst * 1000));
        check_out("\n");
      }
      CHECK_EQ(fx_device.player.faults, 0);
    }
  }
}

static void interpolation(void) {
  uint8_t s[8] = {0x40, 0x9C, 0x00, 0x00, 0x40, 0x9C, 0x41, 0x9C};  // 40000, 0, 40000, 40001
  CHECK_EQ(player_pulse(s, 4, 0), 5000);
  CHECK_EQ(player_pulse(s, 4, 1UL << 23), 2500);           // half way down
  CHECK_EQ(player_pulse(s, 4, (1UL << 24) - 256), 0);      // f = 65535: almost all s[1]
  CHECK_EQ(player_pulse(s, 4, (2UL << 24) - 256), 5000);   // 0 * 1 + 40000 * 65535: 4999.9 rounds up
  CHECK_EQ(player_pulse(s, 4, (3UL << 24) + (1UL << 23)), 5000);  // s[3] to s[0] wraps: 40000.5 / 8
  CHECK_EQ(player_pulse(s, 2, (1UL << 24) + (1UL << 23)), 2500);  // n = 2: s[1] to s[0]
  uint8_t t[4] = {4, 0, 11, 0};  // 4 and 11 eighth-ticks
  CHECK_EQ(player_pulse(t, 2, 0), 1);                      // 0.5 tick rounds up
  CHECK_EQ(player_pulse(t, 2, 1UL << 24), 1);              // 1.375 rounds down
  CHECK_EQ(player_pulse(t, 2, (1UL << 24) + 0xFF), 1);     // the low 8 bits of pos are dropped
  // The one-multiply form against PROTOCOL.md's two products (in 64 bits), both directions, the
  // extremes and every 97th f (the wrap-around of (sj - si) * f when sj < si must cancel).
  const uint16_t values[] = {0, 1, 7, 12345, 39999, 40000};
  bool same = true;
  for (uint8_t a = 0; a < 6; a++) {
    for (uint8_t b = 0; b < 6; b++) {
      uint8_t u[4] = {(uint8_t)values[a], (uint8_t)(values[a] >> 8), (uint8_t)values[b], (uint8_t)(values[b] >> 8)};
      for (uint32_t f = 0; f < 65536; f += (f < 65535 - 97 ? 97 : 65535 - f > 0 ? 65535 - f : 1)) {
        uint64_t v = (uint64_t)values[a] * (65536 - f) + (uint64_t)values[b] * f;
        same = same && player_pulse(u, 2, f << 8) == (uint16_t)((v + (1UL << 18)) >> 19);
      }
    }
  }
  CHECK(same);
}

struct ClampCtx {
  uint16_t lo;
  uint16_t hi;
};

static uint16_t zigzag(const void* ctx, uint8_t, uint8_t k) {
  const ClampCtx* c = (const ClampCtx*)ctx;
  return k % 2 ? c->hi : c->lo;
}

static void clamping(void) {
  static const ClampCtx wild = {0, 40000};
  fx_reset();
  TableSpec spec = {7, ((uint32_t)7 << 24) / 37 + 12345, 50, {1500, 2000}, {3500, 2500},
                    {1500, 2500}, zigzag, &wild};
  TableSource src = fx_spec_source(&spec);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  bool inside = true;
  uint16_t out[2];
  for (uint16_t m = 0; m < 2000; m++) {
    fx_tick(out);
    inside = inside && out[0] >= 1500 && out[0] <= 3500 && out[1] >= 2000 && out[1] <= 2500;
  }
  CHECK(inside);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_CLAMPED, SNAIL_FAULT_CLAMPED);
  uint8_t body[LINK_REPLY_BODY_MAX];
  fx_request(SNAIL_MSG_STATUS, 0, 0, body);
  CHECK_EQ(body[1 + SNAIL_STATUS_REP_FAULTS], SNAIL_FAULT_CLAMPED);

  static const ClampCtx tame = {8 * 1600, 8 * 3400};
  fx_stop();
  spec.ctx = &tame;
  spec.min[1] = 1000;
  spec.max[1] = 5000;
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);  // clears CLAMPED
  for (uint16_t m = 0; m < 2000; m++) fx_tick(out);
  CHECK_EQ(fx_device.player.faults, 0);
}

static uint16_t constant(const void*, uint8_t ch, uint8_t) { return ch ? 8 * 1500 : 8 * 4000; }

static void ramp_and_hold(void) {
  fx_reset();
  TableSpec spec = {2, 1UL << 22, 7, {1000, 1000}, {5000, 5000}, {1000, 5000}, constant, 0};
  TableSource src = fx_spec_source(&spec);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  uint16_t prev[2] = {1000, 5000};
  uint16_t out[2];
  bool bounded = true;
  uint16_t frames = 0;
  while (fx_device.player.state == SNAIL_STATE_RAMP && frames < 1000) {
    fx_tick(out);
    frames++;
    for (uint8_t ch = 0; ch < 2; ch++) {
      int32_t d = (int32_t)out[ch] - prev[ch];
      bounded = bounded && d <= 7 && d >= -7;
      prev[ch] = out[ch];
    }
  }
  CHECK(bounded);
  CHECK_EQ(frames, 500);  // 3500 ticks at 7 a frame; ch0's 3000 ticks took 429
  CHECK_EQ(out[0], 4000);
  CHECK_EQ(out[1], 1500);
  for (uint8_t m = 0; m < 10; m++) fx_tick(out);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_RUN);
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_HOLD);
  uint16_t frame_in_cycle = fx_device.player.frame_in_cycle;
  bool held = true;
  for (uint8_t m = 0; m < 100; m++) {
    fx_tick(out);
    held = held && out[0] == 4000 && out[1] == 1500;
  }
  CHECK(held);
  CHECK_EQ(fx_device.player.frame_in_cycle, frame_in_cycle);

  CHECK_EQ(fx_hold_at(2000, 3000), SNAIL_ST_OK);  // known position: START ramps from there
  fx_tick(out);
  CHECK_EQ(out[0], 2000);
  CHECK_EQ(out[1], 3000);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);  // COMMIT is allowed in HOLD
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  fx_tick(out);
  CHECK_EQ(out[0], 2007);
  CHECK_EQ(out[1], 2993);
}

static uint16_t narrow(const void*, uint8_t ch, uint8_t k) { return (uint16_t)(8u * (ch ? 2400u - 100u * k : 2100u + 200u * k)); }

// From START on no pulse leaves the limits of the table started: a START from pulses held
// outside them is refused (HELD_OUTSIDE, the pulses stay held); RELEASE forgets the position.
static void start_within_limits(void) {
  TableSpec spec = {2, 1UL << 22, 50, {2000, 2200}, {2600, 2400}, {2300, 2300}, narrow, 0};
  TableSource src = fx_spec_source(&spec);
  uint16_t out[2];
  const uint16_t outside[][2] = {{4800, 1200}, {1999, 2300}, {2300, 2401}, {2601, 2199}};
  for (uint8_t i = 0; i < sizeof outside / sizeof outside[0]; i++) {
    fx_reset();
    CHECK_EQ(fx_hold_at(outside[i][0], outside[i][1]), SNAIL_ST_OK);
    CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
    CHECK_EQ(fx_start(0), SNAIL_ST_HELD_OUTSIDE);
    CHECK_EQ(fx_tick(out), SNAIL_STATE_HOLD);
    CHECK_EQ(out[0], outside[i][0]);
    CHECK_EQ(out[1], outside[i][1]);
  }
  CHECK_EQ(fx_release(), SNAIL_ST_OK);  // limp, position unknown: START ramps from home
  CHECK_EQ(fx_tick(out), SNAIL_STATE_IDLE);
  CHECK_EQ(out[0], 0);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  bool within = true;
  for (uint16_t m = 0; m < 300; m++) {
    fx_tick(out);
    within = within && out[0] >= 2000 && out[0] <= 2600 && out[1] >= 2200 && out[1] <= 2400;
  }
  CHECK(within);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_CLAMPED, 0);
  CHECK_EQ(fx_release(), SNAIL_ST_OK);  // from RUN too
  CHECK_EQ(fx_tick(out), SNAIL_STATE_IDLE);
  CHECK_EQ(fx_device.player.known, 0);

  fx_reset();  // held exactly on the limits: allowed
  CHECK_EQ(fx_hold_at(2000, 2400), SNAIL_ST_OK);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  CHECK_EQ(fx_tick(out), SNAIL_STATE_RAMP);
  CHECK_EQ(out[0], 2050);
  CHECK_EQ(out[1], 2400);
}

static uint16_t steps(const void*, uint8_t ch, uint8_t k) { return (uint16_t)(8u * (2000u + 100u * k + ch)); }

static void cycles(void) {
  fx_reset();
  TableSpec spec = {5, ((uint32_t)5 << 24) / 10, 50, {1000, 1000}, {5000, 5000}, {2000, 2001},
                    steps, 0};
  TableSource src = fx_spec_source(&spec);
  CHECK_EQ(fx_upload(&src), SNAIL_ST_OK);
  CHECK_EQ(fx_start(3), SNAIL_ST_OK);
  CHECK_EQ(fx_ramp_to_run(100), 1);
  // Ten frames a cycle at half a sample a frame: ch0 plays 2000, 2050, ..., 2400, 2200 (s[4] to s[0]),
  // three times, then the closing sample s[0] = 2000 (ch1: 2001), then holds it.
  uint16_t frames = 0;
  bool counting = true, pulses = true;
  uint16_t out[2];
  while (fx_device.player.state == SNAIL_STATE_RUN && frames < 1000) {
    fx_tick(out);
    uint16_t k = frames % 10;
    uint16_t want = frames == 30 ? 2000 : (uint16_t)(k < 9 ? 2000 + 50 * k : 2200);
    pulses = pulses && out[0] == want && out[1] == want + 1;
    frames++;
    uint16_t in_cycle = frames >= 30 ? 0 : frames % 10;  // the closing frame starts no new cycle
    counting = counting && fx_device.player.frame_in_cycle == in_cycle;
    counting = counting && fx_device.player.cycles_done == (frames >= 30 ? 3u : frames / 10u);
  }
  CHECK(counting);
  CHECK(pulses);
  CHECK_EQ(frames, 31);  // 3 cycles of 10 frames, then the closing sample
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_HOLD);
  CHECK(fx_device.player.cycles_done == 3);
  CHECK_EQ(fx_device.player.frame_in_cycle, 0);
  for (uint8_t m = 0; m < 5; m++) {
    CHECK_EQ(fx_tick(out), SNAIL_STATE_HOLD);
    pulses = pulses && out[0] == 2000 && out[1] == 2001;
  }
  CHECK(pulses);

  static const Gait g = {37, 2, 120};  // T = 3.7 s: a 277.5-frame cycle
  for (uint8_t goal = 1; goal <= 2; goal++) {
    if (!start_gait(&g, goal)) return;
    frames = 0;
    while (fx_device.player.state == SNAIL_STATE_RUN && frames < 1000) {
      fx_tick(out);
      frames++;
    }
    // ceil(goal * 277.50001) frames at phases below goal cycles (the step, 120 << 25 / 555 = 7255012.3
    // rounded down, makes the cycle a hair longer than 277.5 frames), then the closing frame at phase goal
    // exactly: sample 0.
    CHECK_EQ(frames, goal == 1 ? 279 : 557);
    CHECK(fx_device.player.cycles_done == goal);
    uint16_t first[2] = {gait_sample(&g, 0, 0), gait_sample(&g, 1, 0)};
    CHECK_EQ(out[0], (uint16_t)((first[0] + 4) / 8));
    CHECK_EQ(out[1], (uint16_t)((first[1] + 4) / 8));
  }
}

static void drift(void) {
  static const Gait g = {37, 1, 120};
  if (!start_gait(&g, 0)) return;
  uint16_t out[2];
  for (uint32_t m = 0; m < 180000UL; m++) fx_tick(out);
  double cycle_frames = 277.5;
  uint32_t whole = fx_device.player.cycles_done;
  double played = (double)whole + (double)fx_device.player.pos / (double)player_wrap(&fx_device.player);
  double error_frames = fabs(played - 180000.0 / cycle_frames) * cycle_frames;
  CHECK(whole == 648);
  CHECK(error_frames < 1.0);
  CHECK_EQ(fx_device.player.state, SNAIL_STATE_RUN);
}

void suite_player(void) {
  check_suite(TEXT("player"));
  interpolation();
  gait_exactness();
  clamping();
  ramp_and_hold();
  start_within_limits();
  cycles();
  drift();
}
