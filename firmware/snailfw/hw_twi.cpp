// TWI registers and the TWI interrupt: one transaction (write the register pointer and up to one byte,
// then, after a repeated START, read up to two bytes) as a short state machine on TWSR.
#include "hw_twi.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/delay.h>
#include <util/twi.h>

// 100 kHz: SCL = F_CPU / (16 + 2 * TWBR). The MPU-6050 takes 400 kHz, but simavr 1.6 times the bus above
// 100 kHz wrongly (notes: its PR #401), and at 100 kHz a 2-byte read (47 SCL periods, 0.5 ms) already
// fits eight times in each 5 ms between samples.
#define TWI_HZ 100000UL
#define TWBR_VALUE ((F_CPU / TWI_HZ - 16) / 2)
#define GO ((1 << TWINT) | (1 << TWEN) | (1 << TWIE))

static volatile uint8_t state;   // TWI_IDLE, TWI_BUSY (interrupt runs it), TWI_DONE, TWI_FAILED
static uint8_t sla;              // the 7-bit address << 1
static uint8_t out[2];           // the register pointer, then the byte to write (if any)
static uint8_t out_len, out_at;
static uint8_t in[2];
static uint8_t in_len, in_at;

void twi_init(void) {
  PORTC |= (1 << PORTC4) | (1 << PORTC5);  // weak pull-ups; the GY-521 has its own 2.2 k
  TWSR = 0;
  TWBR = (uint8_t)TWBR_VALUE;
  TWCR = (1 << TWEN);
  state = TWI_IDLE;
}

static uint8_t start(uint8_t addr7, const uint8_t* data, uint8_t data_len, uint8_t read_len) {
  if (state == TWI_BUSY || (TWCR & (1 << TWSTO)) || data_len < 1 || data_len > 2 || read_len > 2) return 0;
  sla = (uint8_t)(addr7 << 1);
  out[0] = data[0];
  out[1] = data_len > 1 ? data[1] : 0;
  out_len = data_len;
  out_at = 0;
  in_len = read_len;
  in_at = 0;
  state = TWI_BUSY;
  TWCR = GO | (1 << TWSTA);
  return 1;
}

static uint8_t poll(uint8_t* data) {
  uint8_t s = state;
  if (s == TWI_DONE) {
    data[0] = in[0];
    data[1] = in[1];
  }
  if (s == TWI_DONE || s == TWI_FAILED) state = TWI_IDLE;
  return s;
}

// A transaction that never ended (a slave holding SDA low): the TWI let go of the bus and enabled again.
static void reset(void) {
  TWCR = 0;
  state = TWI_IDLE;
  TWCR = (1 << TWEN);
}

static void pause(void) { _delay_us(10); }

const Twi twi_hw = {start, poll, reset, pause};

static void finish(uint8_t result) {
  TWCR = (1 << TWINT) | (1 << TWEN) | (1 << TWSTO);  // STOP, interrupt off
  state = result;
}

// One bus event: TWINT set, TWSR says which (the master's codes of the datasheet, 22.7).
ISR(TWI_vect) {
  switch (TW_STATUS) {
    case TW_START:
    case TW_REP_START:
      TWDR = out_at < out_len ? (uint8_t)(sla | TW_WRITE) : (uint8_t)(sla | TW_READ);
      TWCR = GO;
      break;
    case TW_MT_SLA_ACK:
    case TW_MT_DATA_ACK:
      if (out_at < out_len) {
        TWDR = out[out_at++];
        TWCR = GO;
      } else if (in_len) {
        TWCR = GO | (1 << TWSTA);  // repeated START: the pointer is kept, the read begins there
      } else {
        finish(TWI_DONE);
      }
      break;
    case TW_MR_SLA_ACK:
      TWCR = in_len > 1 ? GO | (1 << TWEA) : GO;  // ACK every byte but the last
      break;
    case TW_MR_DATA_ACK:
      in[in_at++] = TWDR;
      TWCR = in_at + 1 < in_len ? GO | (1 << TWEA) : GO;
      break;
    case TW_MR_DATA_NACK:
      in[in_at++] = TWDR;
      finish(TWI_DONE);
      break;
    case TW_MT_ARB_LOST:  // another master: let go of the bus without a STOP
      TWCR = (1 << TWINT) | (1 << TWEN);
      state = TWI_FAILED;
      break;
    default:  // the address or a byte not acknowledged, or a bus error
      finish(TWI_FAILED);
      break;
  }
}
