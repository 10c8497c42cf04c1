// Timer1 registers and the frame interrupt: OCR1A/OCR1B are written only here, once a frame.
#include "hw_pwm.h"

#include <avr/interrupt.h>
#include <avr/io.h>

#include "config.h"

#define WGM_MODE14_A (1 << WGM11)
#define WGM_MODE14_B ((1 << WGM13) | (1 << WGM12))
#define OUTPUTS_ON ((1 << COM1A1) | (1 << COM1B1))  // non-inverting: high for OCR1x + 1 ticks

static Player* frame_player;

void pwm_init(Player* player) {
  frame_player = player;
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

// The frame interrupt, at TOP: the player's pulses go into the double-buffered OCR1x (they apply
// from the next frame on). Measured with bench/firmware_isr.sh in simavr (entry to reti, worst
// case over RAMP, RUN with clamping and a wrap every other frame, cycle end): 1,134 cycles
// including the 4-cycle interrupt response (cycle end; RUN 1,131; RAMP 1,115; IDLE 158), budget 3,200.
ISR(TIMER1_OVF_vect) {
  uint16_t ticks[2];
  if (player_tick(frame_player, ticks)) {
    OCR1A = ticks[0] - 1;
    OCR1B = ticks[1] - 1;
    TCCR1A = WGM_MODE14_A | OUTPUTS_ON;
  } else {
    TCCR1A = WGM_MODE14_A;  // disconnected: the pins follow PORTB, low
  }
}
