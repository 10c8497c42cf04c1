// One frame of look-ahead between the player (main loop) and the frame interrupt (copy only).
#include "next_frame.h"

void next_frame_init(NextFrame* next) {
  next->ready = 0;
  next->outputs = 0;
  next->ocr[0] = 0;
  next->ocr[1] = 0;
  next->underrun = 0;
}

uint8_t next_frame_refill(NextFrame* next, Player* player) {
  if (next->ready) return 0;  // the interrupt has not taken it: it may be reading it right now
  NEXT_FRAME_BARRIER();       // the fields are written only after ready was seen 0
  if (next->underrun) {       // a lost update of the flag (the interrupt setting it again) loses no fault
    next->underrun = 0;
    player->faults |= SNAIL_FAULT_UNDERRUN;
  }
  uint16_t ticks[2];
  next->outputs = player_tick(player, ticks);
  if (next->outputs) {
    next->ocr[0] = (uint16_t)(ticks[0] - 1);
    next->ocr[1] = (uint16_t)(ticks[1] - 1);
  }
  NEXT_FRAME_BARRIER();  // every field is written before ready: the interrupt reads them once it sees it
  next->ready = 1;
  return 1;
}
