// AVR test runner for simavr: runs core suites, prints over USART0, ends with PASS or FAIL.
// The suites do not fit 32 KB together: SNAILFW_TEST_PART_PLAYER picks the player suite, _STORE the
// table and store suites, neither the rest.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>

#include "check.h"
#include "suites.h"

static void put(char c) {
  while (!(UCSR0A & (1 << UDRE0))) {
  }
  UDR0 = (uint8_t)c;
}

void check_out_text(const char* text) {
  for (char c; (c = (char)pgm_read_byte(text)) != 0; text++) put(c);
}

void check_out(const char* s) {
  while (*s) put(*s++);
}

extern uint8_t __heap_start;
#define STACK_PAINT 0xA5
#define STACK_MARGIN_MIN 32  // bytes the deepest test must leave untouched

// Fills the free RAM between the data and the stack with STACK_PAINT; returns its size.
static uint16_t paint_stack(void) {
  uint8_t here;
  uint8_t* p = &__heap_start;
  uint16_t n = (uint16_t)(&here - p - 16);
  for (uint16_t i = 0; i < n; i++) p[i] = STACK_PAINT;
  return n;
}

// Bytes above the data that no test's stack ever reached.
static uint16_t untouched_stack(void) {
  const uint8_t* p = &__heap_start;
  uint16_t n = 0;
  while (p[n] == STACK_PAINT) n++;
  return n;
}

// Runs one suite on a freshly painted stack and checks how much of it the suite left untouched.
static void run(void (*suite)(void)) {
  paint_stack();
  suite();
  uint16_t margin = untouched_stack();
  check_out_text(PSTR("  stack margin "));
  check_out_u32(margin);
  check_out("\n");
  CHECK(margin >= STACK_MARGIN_MIN);
}

int main(void) {
  UCSR0A = (1 << U2X0);
  UCSR0C = (1 << UCSZ01) | (1 << UCSZ00);
  UBRR0H = 0;
  UBRR0L = 16;
  UCSR0B = (1 << TXEN0);
  check_out_text(PSTR("snailfw AVR tests, free RAM "));
  check_out_u32(paint_stack());
  check_out("\n");
#if defined(SNAILFW_TEST_PART_PLAYER)
  run(suite_player);
  run(suite_next_frame);
#elif defined(SNAILFW_TEST_PART_STORE)
  run(suite_table);
  run(suite_store);
  run(suite_store_writes);
#else
  run(suite_crc);
  run(suite_cobs);
  run(suite_link);
  run(suite_device);
#endif
  if (check_failures()) {
    check_out_text(PSTR("FAIL: "));
    check_out_u32(check_failures());
    check_out_text(PSTR(" of "));
    check_out_u32(check_count());
    check_out_text(PSTR(" checks failed\n"));
  } else {
    check_out_text(PSTR("PASS: "));
    check_out_u32(check_count());
    check_out_text(PSTR(" checks\n"));
  }
  while (!(UCSR0A & (1 << TXC0))) {
  }
  cli();
  sleep_enable();
  sleep_cpu();  // simavr ends the run on sleep with interrupts off
  for (;;) {
  }
}
