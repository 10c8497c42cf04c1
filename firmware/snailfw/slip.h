// The slip detector and the speed controller of PROTOCOL.md ("Slip detection and feedback"), exactly:
// integers only, fed one RUN frame at a time with the frame's phase and its samples.
#ifndef SNAILFW_SLIP_H
#define SNAILFW_SLIP_H

#include <stdint.h>

#include "protocol.h"

// FEEDBACK's fields.
struct SlipParams {
  uint8_t mode;           // SNAIL_FB_MODE_*
  uint16_t window_start;  // 2^-16 cycle
  uint16_t window_end;
  int32_t travel_um;
  uint16_t event_um;
  uint16_t target_um;
  uint16_t gain;          // 2^-16 per mm
  uint32_t step_min;
  uint32_t step_max;
};

struct Slip {
  SlipParams p;
  uint8_t was_window;  // the frame before was a window frame (or none came since START / FEEDBACK)
  uint8_t armed;       // the window in progress is evaluated when it ends
  uint8_t fresh;       // no window has begun since START: the next one is not armed
  int64_t rest_sum;    // R: the rest's samples
  uint32_t rest_n;     // n
  int32_t bias;        // b = R / n of the last armed window
  uint32_t v;          // v: the window's sum of a - b so far (32-bit, wraps as two's complement)
  int64_t y;           // y = 2x - (N + 1) v, 64-bit: twice the travel so far with the body at rest at both ends
  uint16_t n;          // N: the window's samples so far (<= feedback.window_samples_max)
  uint32_t cycles;     // windows evaluated since START
  int32_t last_slip_um;  // s of the last evaluation (saturated to the i32 range)
  uint16_t events;     // evaluations with s > event_um since START (wraps)
  uint32_t slip_um;    // the sum of the positive s since START (wraps)
};

// Power-up: mode off, counters 0.
void slip_init(Slip* s);
// START: cycles, events and slip_um cleared, no window armed (the first after START is not evaluated).
void slip_start(Slip* s);
// FEEDBACK's payload as fields.
void slip_parse(const uint8_t* payload, SlipParams* p);
// 1 when p passes FEEDBACK's range checks for a table of n samples (mode off always passes).
uint8_t slip_params_ok(const SlipParams* p, uint8_t n);
// FEEDBACK: p in use from the next frame; detection starts afresh (nothing armed), the counters are kept.
void slip_set(Slip* s, const SlipParams* p);
// The tail channel's phase of pos in 2^-16 cycle for a table of n samples: pos * 65536 / (n << 24), rounded down.
static inline uint16_t slip_phase(uint32_t pos, uint8_t n) { return (uint16_t)(pos / ((uint32_t)n << 8)); }
// One frame of phase phi with its samples a (LSB): steps 1-5 of the detector; 1 when it evaluated a window.
uint8_t slip_frame(Slip* s, uint16_t phi, const int16_t a[SNAIL_FB_SAMPLES_PER_FRAME]);
// The controller's step after an evaluation: from step, by last_slip_um against target_um, within
// [step_min, step_max].
uint32_t slip_adapt(const Slip* s, uint32_t step);

#endif  // SNAILFW_SLIP_H
