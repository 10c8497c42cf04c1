// Timer1 registers and its interrupts: OCR1A/OCR1B are written only here, once a frame.
#include "hw_pwm.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "config.h"

#define WGM_MODE14_A (1 << WGM11)
#define WGM_MODE14_B ((1 << WGM13) | (1 << WGM12))
#define OUTPUTS_ON ((1 << COM1A1) | (1 << COM1B1))  // non-inverting: high for OCR1x + 1 ticks

static NextFrame* frame_next;

void pwm_init(NextFrame* next) {
  frame_next = next;
  PORTB &= (uint8_t)~((1 << PORTB1) | (1 << PORTB2));
  DDRB |= (1 << DDB1) | (1 << DDB2);
  TCCR1B = 0;
  TCCR1A = WGM_MODE14_A;
  ICR1 = SNAILFW_TIMER1_TOP;
  OCR1A = 0;
  OCR1B = 0;
  TCNT1 = 0;
  TIFR1 = (1 << TOV1);
  TIMSK1 = (1 << TOIE1);
  TCCR1B = WGM_MODE14_B | (1 << CS11);  // prescaler 8: 0.5 us ticks
}

uint16_t pwm_frame_ticks(void) {
  uint16_t t;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = TCNT1; }
  return t;
}

// The frame interrupt, at TOP: copies the frame the main loop computed (next_frame_refill) into the
// double-buffered OCR1x (they apply from the next frame on); with none ready, next_frame_take flags the
// underrun and OCR1x keep the last frame's pulses. Budget 400 cycles; measured with `make
// bench-firmware` in simavr (entry to reti, the 4-cycle interrupt response included), with the
// hand-over's barriers: 81 cycles worst case (pulses), 67 in the frame a RELEASE takes effect, 63 when
// IDLE, 55 on an underrun (78, 61 and 55 before the release waited for the compare matches; 1,134 when
// the interrupt ran the player itself). The player's frame runs in the main loop (next_frame_refill):
// 1,202 cycles worst case there (1,083 before LIVE's slewed delay), 0.4% of a 320,000-cycle frame.
//
// A frame without pulses (RELEASE) does not disconnect the pins here: BOTTOM, one tick after TOP, has
// already set them high, and letting go now cut the pulse to a runt of this interrupt's cycles (2.125
// us on both pins at every RELEASE). The pulse in progress plays to its end instead (the last frame's
// widths once more), and each channel's compare interrupt lets go of its pin at its compare match,
// once the timer has driven it low. The flags cleared here are the last frame's matches: this frame's
// come at least SNAIL_TABLE_PULSE_MIN_TICKS after BOTTOM (config.h), long after this interrupt.
ISR(TIMER1_OVF_vect) {
  NextFrame* next = frame_next;
  if (!next_frame_take(next)) return;
  if (next->outputs) {
    OCR1A = next->ocr[0];
    OCR1B = next->ocr[1];
    TIMSK1 = (1 << TOIE1);  // a release not yet done is called off (none is: each ends within its frame)
    TCCR1A = WGM_MODE14_A | OUTPUTS_ON;
  } else if (TCCR1A & OUTPUTS_ON) {
    TIFR1 = (1 << OCF1A) | (1 << OCF1B);
    TIMSK1 = (1 << TOIE1) | (1 << OCIE1A) | (1 << OCIE1B);
  }
  next_frame_taken(next);
}

// The release's second half, at each channel's compare match in the frame the release takes effect:
// the pulse has just ended, the pin is low, and disconnected it stays low (PORTB). Once per RELEASE;
// 52 cycles each (`make bench-firmware`).
ISR(TIMER1_COMPA_vect) {
  TCCR1A &= (uint8_t)~(1 << COM1A1);
  TIMSK1 &= (uint8_t)~(1 << OCIE1A);
}

ISR(TIMER1_COMPB_vect) {
  TCCR1A &= (uint8_t)~(1 << COM1B1);
  TIMSK1 &= (uint8_t)~(1 << OCIE1B);
}
