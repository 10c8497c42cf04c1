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
