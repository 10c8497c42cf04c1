// Table playback: the exact RAMP / RUN / HOLD / IDLE arithmetic of PROTOCOL.md, one call a frame.
#ifndef SNAILFW_PLAYER_H
#define SNAILFW_PLAYER_H

#include <stdint.h>

#include "protocol.h"

struct Player {
  // The table being played, copied from its header at START.
  const uint8_t* samples;  // ch0 samples then ch1 samples, little-endian u16 in 1/8 tick
  uint8_t n;               // samples per channel
  uint32_t step;           // 2^-24 sample per frame
  uint16_t ramp_ticks;
  uint16_t min_ticks[2];
  uint16_t max_ticks[2];
  // The playback state (main loop only: next_frame_refill runs player_tick one frame ahead).
  uint8_t state;           // SNAIL_STATE_*
  uint8_t faults;          // SNAIL_FAULT_CLAMPED (START clears it), SNAIL_FAULT_UNDERRUN (next_frame_refill)
  uint8_t known;           // 1 when cur holds a real position
  uint32_t pos;            // phase in 2^-24 sample, < wrap; == wrap: the last cycle's closing frame is next
  uint16_t cur[2];         // ticks now
  uint16_t target[2];      // first setpoint of the ramp
  uint32_t cycles_done;
  uint32_t cycles_goal;    // 0: endless
  uint16_t frame_in_cycle;
  // The live parameters (LIVE): the table's step and delay 0 from COMMIT until a LIVE sets them.
  uint32_t delay;          // the head channel's delay behind the table, 2^-24 sample, < wrap
  uint32_t delay_target;   // where delay slews to, at most slew a RUN frame
  uint32_t slew;           // 0: no LIVE since the table was committed (START plays the header's step)
};

// What STATUS reports of the player.
struct PlayerSnapshot {
  uint8_t state;
  uint8_t faults;
  uint32_t cycles_done;
  uint16_t frame_in_cycle;
  uint16_t ticks[2];       // 0 when there are no pulses (IDLE)
};

// The phase of a whole cycle of p's table, n << 24 (2^-24 sample).
static inline uint32_t player_wrap(const Player* p) { return (uint32_t)p->n << 24; }

// Power-up state: IDLE, position unknown, no table.
void player_init(Player* p);
// The pulse of samples at phase pos, in ticks, before clamping (PROTOCOL.md pulse_ch).
uint16_t player_pulse(const uint8_t* samples, uint8_t n, uint32_t pos);
// 1 while RAMP or RUN (a new table may not be committed then).
uint8_t player_busy(const Player* p);
// START with table (header + samples, 0 if none): OK, NO_TABLE, BUSY while RAMP or RUN, or
// HELD_OUTSIDE when the held pulses (position known) lie outside the table's limits.
uint8_t player_start(Player* p, const uint8_t* table, uint32_t cycles);
// A table was committed (or installed at power-up): the live parameters become table's own (its step, delay 0).
void player_table_changed(Player* p, const uint8_t* table);
// LIVE with the table in use (0 if none): NO_TABLE, BAD_LIVE (step outside the header's range, delay >= wrap,
// slew 0 or >= wrap) or OK: step at once, delay_target and slew set; delay set at once unless RAMP or RUN.
uint8_t player_live(Player* p, const uint8_t* table, uint32_t step, uint32_t delay, uint32_t slew);
// STOP: RAMP or RUN becomes HOLD (cur is held); IDLE stays IDLE.
void player_stop(Player* p);
// RELEASE: from any state to IDLE with the position unknown (no pulses, as after power-up).
void player_release(Player* p);
// One 20 ms frame (from the main loop, one frame before the interrupt outputs it): writes the two
// pulses in ticks to out and returns 1, or returns 0 when there are no pulses (IDLE).
uint8_t player_tick(Player* p, uint16_t out[2]);
// Copies what STATUS reports (the frame computed last: one frame ahead of the pins).
void player_snapshot(const Player* p, PlayerSnapshot* snap);

#endif  // SNAILFW_PLAYER_H
