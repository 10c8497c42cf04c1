// Board set-up that neither the UART nor Timer1 owns: Arduino core leftovers, interrupts, sleep.
#ifndef SNAILFW_HW_BOARD_H
#define SNAILFW_HW_BOARD_H

#include <stdint.h>

// Stops what the Arduino core's init() started that snailfw does not use (the Timer0 interrupt),
// so that the bare and the Arduino builds behave alike.
void board_init(void);
// Enables interrupts once every driver is set up.
void board_enable_interrupts(void);
// Idle-sleeps until the next interrupt unless a received byte is already waiting or the next frame
// is not ready (*frame_ready == 0: the main loop must compute it first).
void board_sleep_until_rx(const volatile uint8_t* frame_ready);

// on 1: Timer2 wakes the main loop every 1 ms (CTC, clk/64, OCR2A 249; an empty interrupt), so that the
// sensor's reads start on time while it sleeps; on 0: Timer2 off (no sensor: as before there was one).
// Cheap to call every pass: it touches the registers only when on changes.
void board_tick(uint8_t on);

#endif  // SNAILFW_HW_BOARD_H
