// The next frame's Timer1 values, computed by the main loop one frame ahead (Grbl's segment buffer,
// one segment deep): the frame interrupt only copies them into OCR1A/OCR1B.
#ifndef SNAILFW_NEXT_FRAME_H
#define SNAILFW_NEXT_FRAME_H

#include <stdint.h>

#include "player.h"

struct NextFrame {
  volatile uint8_t ready;        // 1: a frame the interrupt has not taken yet (main loop sets, ISR clears)
  uint8_t outputs;               // 1: pulses (outputs connected), 0: none (IDLE)
  uint16_t ocr[2];               // OCR1A, OCR1B: the pulses in ticks, minus 1
  volatile uint16_t underruns;   // frames the interrupt found nothing ready (it repeated the last frame)
};

// Empty (the interrupt finds nothing until the first refill), no underruns.
void next_frame_init(NextFrame* next);
// Once the interrupt has taken the last frame: runs the player one frame (player_tick) and makes its
// pulses the next frame. Returns 1 when it computed a frame, 0 when the last one is still waiting.
uint8_t next_frame_refill(NextFrame* next, Player* player);

#endif  // SNAILFW_NEXT_FRAME_H
