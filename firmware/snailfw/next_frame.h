// The next frame's Timer1 values, computed by the main loop one frame ahead (Grbl's segment buffer,
// one segment deep): the frame interrupt only copies them into OCR1A/OCR1B.
#ifndef SNAILFW_NEXT_FRAME_H
#define SNAILFW_NEXT_FRAME_H

#include <stdint.h>

#include "player.h"

// The hand-over between the main loop and the frame interrupt: `ready` says who owns the other
// fields (0: the main loop may write them, 1: the interrupt may read them). Each side touches them
// only while it owns them and passes them on by writing `ready` (one byte: atomic on the AVR) after
// a compiler barrier, so that no access to them moves past that write whatever the optimiser does.
struct NextFrame {
  volatile uint8_t ready;        // 1: a frame the interrupt has not taken yet (main loop sets, interrupt clears)
  uint8_t outputs;               // 1: pulses (outputs connected), 0: none (IDLE)
  uint16_t ocr[2];               // OCR1A, OCR1B: the pulses in ticks, minus 1
  volatile uint8_t underrun;     // 1: the interrupt found no frame ready and repeated the last (interrupt
                                 // sets, next_frame_refill turns it into SNAIL_FAULT_UNDERRUN and clears it)
};

// No access to memory moves across it (a compiler barrier: one core, no cache, nothing else to order).
#define NEXT_FRAME_BARRIER() __atomic_signal_fence(__ATOMIC_SEQ_CST)

// Empty (the interrupt finds nothing until the first refill), no underrun.
void next_frame_init(NextFrame* next);
// Once the interrupt has taken the last frame: runs the player one frame (player_tick) and makes its
// pulses the next frame; an underrun since the last refill sets the player's SNAIL_FAULT_UNDERRUN.
// Returns 1 when it computed a frame, 0 when the last one is still waiting.
uint8_t next_frame_refill(NextFrame* next, Player* player);

// The frame interrupt's half (inline: hw_pwm.cpp's interrupt, and the tests' virtual one), in two calls
// around its copy of outputs and ocr. next_frame_take: 1 when a frame is ready to copy; 0 when none is
// (the main loop is late: the pins repeat the last frame), which sets the underrun flag.
static inline uint8_t next_frame_take(NextFrame* next) {
  if (!next->ready) {
    next->underrun = 1;
    return 0;
  }
  NEXT_FRAME_BARRIER();  // the fields are read only after ready was seen 1
  return 1;
}

// After the copy: hands the fields back to the main loop for the next frame.
static inline void next_frame_taken(NextFrame* next) {
  NEXT_FRAME_BARRIER();  // every field is read before the main loop may write it again
  next->ready = 0;
}

#endif  // SNAILFW_NEXT_FRAME_H
