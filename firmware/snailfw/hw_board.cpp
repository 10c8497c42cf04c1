// Board registers: Timer0 interrupt off, global interrupt enable, idle sleep between interrupts.
#include "hw_board.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "hw_uart.h"

void board_init(void) {
  cli();
  TIMSK0 = 0;  // the Arduino core's millis() interrupt
  set_sleep_mode(SLEEP_MODE_IDLE);
}

void board_enable_interrupts(void) { sei(); }

void board_sleep_until_rx(const volatile uint8_t* frame_ready) {
  cli();
  if (uart_rx_pending() || !*frame_ready) {
    sei();
    return;
  }
  sleep_enable();
  sei();        // the instruction after sei runs before any interrupt: no wake-up is missed
  sleep_cpu();
  sleep_disable();
}

static uint8_t tick_on;

void board_tick(uint8_t on) {
  if (on == tick_on) return;
  tick_on = on;
  TCCR2B = 0;
  TIMSK2 = 0;
  if (!on) return;
  TCCR2A = (1 << WGM21);  // CTC: 16 MHz / 64 / 250 = 1 kHz
  OCR2A = 249;
  TCNT2 = 0;
  TIFR2 = (1 << OCF2A);
  TIMSK2 = (1 << OCIE2A);
  TCCR2B = (1 << CS22);
}

// Only wakes the CPU: the main loop does the work (imu_service).
EMPTY_INTERRUPT(TIMER2_COMPA_vect);
