// Self-test firmware for the emulator harness: Timer1 mode 14 servo pulses that change every
// frame through selftest_pulse_ticks(), and a UART that echoes every byte it receives except
// BOOT_QUERY, answered with the EEPROM byte 0 read at power-up (which is then incremented).
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "protocol.h" /* SNAIL_FRAME_TICKS (firmware/snailfw, generated) */
#include "sequence.h"

#define ECHO_RING 64u
#define BOOT_QUERY 0xEEu

static uint8_t boot_mark;
static volatile uint16_t frame_index;
static volatile uint8_t ring[ECHO_RING];
static volatile uint8_t ring_head, ring_tail;

// Loads the widths of the next sequence frame; OCR1x = ticks - 1 (high for OCR1x + 1 ticks).
ISR(TIMER1_OVF_vect)
{
	uint16_t k = ++frame_index;
	OCR1A = selftest_pulse_ticks(0, k) - 1u;
	OCR1B = selftest_pulse_ticks(1, k) - 1u;
}

// Queues a received byte for echo (drops it if the ring is full).
ISR(USART_RX_vect)
{
	uint8_t status = UCSR0A;
	uint8_t byte = UDR0;
	uint8_t next = (uint8_t)((ring_head + 1u) % ECHO_RING);
	(void)status;
	if (byte == BOOT_QUERY)
		byte = boot_mark;
	if (next != ring_tail) {
		ring[ring_head] = byte;
		ring_head = next;
	}
	UCSR0B |= _BV(UDRIE0);
}

// Sends the oldest queued byte; stops when the ring is empty.
ISR(USART_UDRE_vect)
{
	if (ring_tail == ring_head) {
		UCSR0B &= (uint8_t)~_BV(UDRIE0);
		return;
	}
	UDR0 = ring[ring_tail];
	ring_tail = (uint8_t)((ring_tail + 1u) % ECHO_RING);
}

static void servo_timer_start(void)
{
	DDRB |= _BV(DDB1) | _BV(DDB2);
	TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM11); /* mode 14, non-inverting A and B */
	TCCR1B = _BV(WGM13) | _BV(WGM12);                 /* clock still stopped */
	ICR1 = SNAIL_FRAME_TICKS - 1u;                    /* 20 ms frame */
	OCR1A = selftest_pulse_ticks(0, 0) - 1u;
	OCR1B = selftest_pulse_ticks(1, 0) - 1u;
	TIMSK1 = _BV(TOIE1);
	TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);     /* prescaler 8: 0.5 us ticks */
}

static void uart_start(void)
{
	UCSR0A = _BV(U2X0);
	UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
	UBRR0H = 0;
	UBRR0L = 16; /* 115200 baud with U2X at 16 MHz */
	UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

int main(void)
{
	boot_mark = eeprom_read_byte((uint8_t *)0);
	eeprom_write_byte((uint8_t *)0, (uint8_t)(boot_mark + 1u));
	servo_timer_start();
	uart_start();
	sei();
	for (;;) {
		sleep_mode();
	}
}
