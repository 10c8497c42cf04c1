// USART0 registers and interrupts: receive ring, transmit ring, overflow flag.
#include "hw_uart.h"

#include <avr/interrupt.h>
#include <avr/io.h>

#include "config.h"

#define RX_MASK (SNAILFW_UART_RX_SIZE - 1)
#define TX_MASK (SNAILFW_UART_TX_SIZE - 1)

static uint8_t rx_ring[SNAILFW_UART_RX_SIZE];
static uint8_t tx_ring[SNAILFW_UART_TX_SIZE];
static volatile uint8_t rx_head;  // written by the RX interrupt
static volatile uint8_t rx_tail;
static volatile uint8_t tx_head;
static volatile uint8_t tx_tail;  // written by the UDRE interrupt
static volatile uint8_t rx_lost;

// 16 MHz / (8 * (16 + 1)) = 117647 baud: -2.1 % from 115200 with U2X, within 8N1 tolerance.
#define UBRR_115200_U2X 16
#if SNAIL_BAUD != 115200UL
#error "hw_uart.cpp's divisor is for 115200 baud"
#endif

void uart_init(void) {
  UCSR0B = 0;
  UCSR0A = (1 << U2X0);
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);  // 8N1
  UBRR0H = 0;
  UBRR0L = UBRR_115200_U2X;
  rx_head = rx_tail = tx_head = tx_tail = 0;
  rx_lost = 0;
  UCSR0B = (1 << RXEN0) | (1 << TXEN0) | (1 << RXCIE0);
}

ISR(USART_RX_vect) {
  uint8_t errors = UCSR0A & (1 << DOR0);
  uint8_t byte = UDR0;
  uint8_t next = (uint8_t)((rx_head + 1) & RX_MASK);
  if (errors || next == rx_tail) rx_lost = 1;
  if (next != rx_tail) {
    rx_ring[rx_head] = byte;
    rx_head = next;
  }
}

ISR(USART_UDRE_vect) {
  if (tx_head == tx_tail) {
    UCSR0B &= (uint8_t)~(1 << UDRIE0);
    return;
  }
  UDR0 = tx_ring[tx_tail];
  tx_tail = (uint8_t)((tx_tail + 1) & TX_MASK);
}

uint8_t uart_read(uint8_t* byte) {
  uint8_t tail = rx_tail;
  if (tail == rx_head) return 0;
  *byte = rx_ring[tail];
  rx_tail = (uint8_t)((tail + 1) & RX_MASK);
  return 1;
}

uint8_t uart_rx_pending(void) { return rx_head != rx_tail; }

void uart_write(const uint8_t* data, uint8_t len) {
  for (uint8_t i = 0; i < len; i++) {
    uint8_t next = (uint8_t)((tx_head + 1) & TX_MASK);
    while (next == tx_tail) {
    }
    tx_ring[tx_head] = data[i];
    tx_head = next;
    UCSR0B |= (1 << UDRIE0);
  }
}

uint8_t uart_take_overflow(void) {
  uint8_t lost;
  cli();
  lost = rx_lost;
  rx_lost = 0;
  sei();
  return lost;
}
