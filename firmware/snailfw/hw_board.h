// Board set-up that neither the UART nor Timer1 owns: Arduino core leftovers, interrupts, sleep.
#ifndef SNAILFW_HW_BOARD_H
#define SNAILFW_HW_BOARD_H

// Stops what the Arduino core's init() started that snailfw does not use (the Timer0 interrupt),
// so that the bare and the Arduino builds behave alike.
void board_init(void);
// Enables interrupts once every driver is set up.
void board_enable_interrupts(void);
// Idle-sleeps until the next interrupt unless a received byte is already waiting.
void board_sleep_until_rx(void);

#endif  // SNAILFW_HW_BOARD_H
