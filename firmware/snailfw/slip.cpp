// The slip detector (bias over the rest, the window's travel between two rests) and the step controller.
#include "slip.h"

#include <string.h>

#include "le_bytes.h"
#include "table.h"

// A fresh integral: v = y = N = 0.
static void __attribute__((noinline)) clear_window(Slip* s) {
  s->v = 0;
  s->y = 0;
  s->n = 0;
}

static void restart(Slip* s) {
  s->was_window = 1;  // the first rest frame is no window's end
  s->armed = 0;
  s->rest_sum = 0;
  s->rest_n = 0;
  clear_window(s);
}

void slip_init(Slip* s) {
  static_assert(SNAIL_FB_MODE_OFF == 0, "slip_init clears the parameters to mode off");
  memset(&s->p, 0, sizeof s->p);
  s->bias = 0;
  restart(s);
  slip_start(s);
}

void slip_start(Slip* s) {
  restart(s);
  s->fresh = 1;
  s->cycles = 0;
  s->last_slip_um = 0;
  s->events = 0;
  s->slip_um = 0;
}

void slip_parse(const uint8_t* f, SlipParams* p) {
  p->mode = f[SNAIL_FEEDBACK_REQ_MODE];
  p->window_start = le_u16(f + SNAIL_FEEDBACK_REQ_WINDOW_START);
  p->window_end = le_u16(f + SNAIL_FEEDBACK_REQ_WINDOW_END);
  p->travel_um = (int32_t)le_u32(f + SNAIL_FEEDBACK_REQ_TRAVEL_UM);
  p->event_um = le_u16(f + SNAIL_FEEDBACK_REQ_EVENT_UM);
  p->target_um = le_u16(f + SNAIL_FEEDBACK_REQ_TARGET_UM);
  p->gain = le_u16(f + SNAIL_FEEDBACK_REQ_GAIN);
  p->step_min = le_u32(f + SNAIL_FEEDBACK_REQ_STEP_MIN);
  p->step_max = le_u32(f + SNAIL_FEEDBACK_REQ_STEP_MAX);
}

uint8_t slip_params_ok(const SlipParams* p, uint8_t n) {
  if (p->mode == SNAIL_FB_MODE_OFF) return 1;
  if (p->mode > SNAIL_FB_MODE_ADAPT || p->window_start == p->window_end || p->event_um == 0) return 0;
  uint32_t travel = p->travel_um < 0 ? 0 - (uint32_t)p->travel_um : (uint32_t)p->travel_um;
  if (travel == 0 || travel > SNAIL_FB_TRAVEL_MAX_UM) return 0;
  if (p->mode == SNAIL_FB_MODE_ADAPT &&
      (!table_step_ok(n, p->step_min) || !table_step_ok(n, p->step_max) || p->step_min > p->step_max)) {
    return 0;
  }
  return 1;
}

void slip_set(Slip* s, const SlipParams* p) {
  s->p = *p;
  restart(s);
}

// Step 1: phi in [window_start, window_end + settle) modulo 65536 (a window that with its settle spans the
// whole cycle leaves no rest).
static uint8_t in_window(const SlipParams* p, uint16_t phi) {
  uint32_t span = (uint16_t)(p->window_end - p->window_start) + (uint32_t)SNAIL_FB_SETTLE;
  return (uint16_t)(phi - p->window_start) < span;
}

static int32_t saturate(int64_t v) {
  if (v > 2147483647LL) return 2147483647L;
  if (v < -2147483648LL) return -2147483647L - 1;
  return (int32_t)v;
}

// Step 5: the window's slip estimate and the counters (y is twice the travel in LSB sample^2).
static void __attribute__((noinline)) evaluate(Slip* s) {
  int64_t d = ((int64_t)s->y * SNAIL_FB_UM_PER_LSB_SAMPLE2_Q16) >> 17;  // arithmetic: rounds down
  int64_t t = s->p.travel_um;
  int32_t slip = saturate(t > 0 ? t - d : d - t);
  s->cycles++;
  s->last_slip_um = slip;
  if (slip > (int32_t)s->p.event_um) s->events++;
  if (slip > 0) s->slip_um += (uint32_t)slip;
}

// *acc += v in 64 bits, as two 32-bit halves (avr-gcc's inline 64-bit additions cost far more flash).
static void __attribute__((noinline)) add64(int64_t* acc, int32_t v) {
  uint32_t half[2];  // little-endian on the AVR and the host: [0] low, [1] high
  memcpy(half, acc, sizeof half);
  uint32_t lo = half[0] + (uint32_t)v;
  half[1] += (uint32_t)(lo < half[0]) + (v < 0 ? 0xFFFFFFFFUL : 0);
  half[0] = lo;
  memcpy(acc, half, sizeof half);
}

// Step 3's bias (C division: toward zero) and a fresh integral.
static void __attribute__((noinline)) arm(Slip* s) {
  s->bias = (int32_t)(s->rest_sum / (int64_t)s->rest_n);
  clear_window(s);
}

uint8_t slip_frame(Slip* s, uint16_t phi, const int16_t a[SNAIL_FB_SAMPLES_PER_FRAME]) {
  if (s->p.mode == SNAIL_FB_MODE_OFF) return 0;
  uint8_t window = in_window(&s->p, phi);
  uint8_t evaluated = 0;
  if (!window) {
    if (s->was_window && s->armed) {
      evaluate(s);
      evaluated = 1;
      s->armed = 0;
    }
    int32_t sum = 0;
    for (uint8_t k = 0; k < SNAIL_FB_SAMPLES_PER_FRAME; k++) sum += a[k];
    add64(&s->rest_sum, sum);
    s->rest_n += SNAIL_FB_SAMPLES_PER_FRAME;
  } else {
    if (!s->was_window) {  // step 3: the first window frame after a rest frame
      s->armed = !s->fresh && s->rest_n >= SNAIL_FB_REST_SAMPLES_MIN;
      if (s->armed) arm(s);
      s->fresh = 0;
      s->rest_sum = 0;
      s->rest_n = 0;
    }
    if (s->n > SNAIL_FB_WINDOW_SAMPLES_MAX - SNAIL_FB_SAMPLES_PER_FRAME) s->armed = 0;  // too long a window
    if (s->armed) {
      for (uint8_t k = 0; k < SNAIL_FB_SAMPLES_PER_FRAME; k++) {
        // Step 4: y += v - N a', then v += a', N += 1 (|v - N a'| <= 2 N 65535 < 2^31).
        int32_t da = a[k] - s->bias;
        add64(&s->y, (int32_t)s->v - (int32_t)s->n * da);
        s->v += (uint32_t)da;
        s->n++;
      }
    }
  }
  s->was_window = window;
  return evaluated;
}

uint32_t slip_adapt(const Slip* s, uint32_t step) {
  // In 32 bits: |e| <= error_max_um, |gain * e| < 2^31, and step < 2^31 (a step is at most wrap / 2 <= 2^30).
  int32_t slip = s->last_slip_um;
  int32_t e = slip > SNAIL_FB_ERROR_MAX_UM + 65535L ? SNAIL_FB_ERROR_MAX_UM + 65535L : slip;
  e -= s->p.target_um;
  if (e > SNAIL_FB_ERROR_MAX_UM) e = SNAIL_FB_ERROR_MAX_UM;
  if (e < -SNAIL_FB_ERROR_MAX_UM) e = -SNAIL_FB_ERROR_MAX_UM;
  int32_t r = (int32_t)s->p.gain * e / 1000;  // toward zero
  if (r > SNAIL_FB_GAIN_CHANGE_MAX_Q16) r = SNAIL_FB_GAIN_CHANGE_MAX_Q16;
  if (r < -SNAIL_FB_GAIN_CHANGE_MAX_Q16) r = -SNAIL_FB_GAIN_CHANGE_MAX_Q16;
  // (step * r) >> 16, rounded down, as (hi * 65536 + lo) * r >> 16 = hi * r + (lo * r >> 16): |lo * r| < 2^28.
  int32_t delta = (int32_t)(step >> 16) * r + (((int32_t)(step & 0xFFFF) * r) >> 16);
  int32_t next = (int32_t)step - delta;
  if (next < (int32_t)s->p.step_min) next = (int32_t)s->p.step_min;
  if (next > (int32_t)s->p.step_max) next = (int32_t)s->p.step_max;
  return (uint32_t)next;
}
