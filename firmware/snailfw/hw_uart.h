// USART0 driver: 115200 baud 8N1 with U2X, interrupt-driven receive and transmit rings.
#ifndef SNAILFW_HW_UART_H
#define SNAILFW_HW_UART_H

#include <stdint.h>

// Sets up USART0 (UCSR0A/UCSR0C before UBRR0, then enables RX, TX and the RX interrupt).
void uart_init(void);
// Takes one received byte into *byte; returns 0 when the receive ring is empty.
uint8_t uart_read(uint8_t* byte);
// 1 when the receive ring holds a byte (call with interrupts off to decide to sleep).
uint8_t uart_rx_pending(void);
// Queues len bytes for sending, waiting for room in the transmit ring if needed.
void uart_write(const uint8_t* data, uint8_t len);
// 1 if a received byte was lost (ring full or hardware overrun) since the last call; clears it.
uint8_t uart_take_overflow(void);

#endif  // SNAILFW_HW_UART_H
