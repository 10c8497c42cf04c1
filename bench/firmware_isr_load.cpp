// Bench ELF: the real Timer1 frame interrupt and the main loop's frame work (next_frame_refill, the
// player) driven through their worst cases, for firmware_isr_cycles. GPIOR0 tells the cycle counter
// which scenario runs, GPIOR1 is 1 while the refill runs, 2 while a COMMIT runs; the run ends with cli + sleep.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "crc.h"
#include "device.h"
#include "hw_pwm.h"
#include "le_bytes.h"

static Device device;
static LinkCounters counters;
static NextFrame next;

static uint8_t header[SNAIL_TABLE_HEADER_SIZE];
static uint8_t chunk[SNAIL_CHUNK_DATA_MAX];

// Sample k (of 2n: ch0 then ch1): a zigzag between 0 and 40000, the largest deltas there are.
static uint16_t sample(uint16_t k) { return k % 2 ? 40000 : (uint16_t)(k * 7u); }

static uint8_t body_byte(uint16_t offset) {
  uint16_t v = sample((uint16_t)(offset / 2));
  return (uint8_t)(offset % 2 ? v >> 8 : v);
}

// Loads a table through BEGIN / CHUNK / COMMIT; returns the COMMIT status.
static uint8_t load(uint8_t n, uint32_t step, uint16_t ramp, uint16_t lo, uint16_t hi, uint16_t home) {
  header[SNAIL_HDR_FORMAT] = SNAIL_TABLE_FORMAT;
  header[SNAIL_HDR_SAMPLES] = n;
  le_put_u32(header + SNAIL_HDR_STEP, step);
  le_put_u16(header + SNAIL_HDR_RAMP_TICKS, ramp);
  for (uint8_t ch = 0; ch < 2; ch++) {
    uint8_t at = ch ? SNAIL_HDR_CH1_MIN_TICKS : SNAIL_HDR_CH0_MIN_TICKS;
    le_put_u16(header + at, lo);
    le_put_u16(header + at + 2, hi);
    le_put_u16(header + at + 4, ch ? (uint16_t)(lo + hi - home) : home);
  }
  uint16_t body_len = (uint16_t)(4u * n);
  uint32_t crc = CRC32_INIT;
  for (uint8_t i = 0; i < SNAIL_TABLE_HEADER_SIZE; i++) crc = crc32_update(crc, header[i]);
  for (uint16_t i = 0; i < body_len; i++) crc = crc32_update(crc, body_byte(i));
  uint16_t chunks;
  table_begin(&device.tables, crc32_final(crc), header, &chunks);
  for (uint16_t c = 0; c < chunks; c++) {
    uint8_t len = 0;
    for (uint16_t i = (uint16_t)(c * 48u); i < body_len && len < 48; i++) chunk[len++] = body_byte(i);
    table_chunk(&device.tables, c, chunk, len);
  }
  uint32_t got;
  GPIOR1 = 2;  // COMMIT: the CRC-32 over the table and the sample check
  uint8_t st = table_commit(&device.tables, player_busy(&device.player), &got);
  GPIOR1 = 0;
  return st;
}

// The main loop: refill the next frame, sleep until the frame interrupt has taken it (a release's
// compare interrupts wake it too, 20 ms before the frame interrupt).
static void frames(uint16_t count) {
  for (uint16_t i = 0; i < count; i++) {
    GPIOR1 = 1;
    next_frame_refill(&next, &device.player);
    GPIOR1 = 0;
    while (next.ready) sleep_mode();
  }
}

int main(void) {
  device_init(&device, &counters);
  set_sleep_mode(SLEEP_MODE_IDLE);
  next_frame_init(&next);
  pwm_init(&next);
  sei();
  GPIOR0 = 1;  // IDLE
  frames(5);
  GPIOR0 = 2;  // RAMP over the widest range at the largest ramp, both channels
  load(SNAILFW_TABLE_CAPACITY, ((uint32_t)SNAILFW_TABLE_CAPACITY << 24) / 2 - 1, SNAIL_TABLE_RAMP_MAX, 1000, 5000, 1000);
  player_start(&device.player, table_in_use(&device.tables), 0);
  frames(100);
  GPIOR0 = 3;  // RUN: zigzag samples, clamped every frame, a wrap every other frame
  frames(300);
  player_stop(&device.player);
  GPIOR0 = 4;  // RUN ending a cycle (RUN -> HOLD), again and again
  player_release(&device.player);  // the held pulses may lie outside the next table's limits
  load(2, (uint32_t)1 << 24, SNAIL_TABLE_RAMP_MAX, 1500, 3500, 1500);
  for (uint8_t i = 0; i < 20; i++) {
    player_start(&device.player, table_in_use(&device.tables), 1);
    frames(50);
  }
  GPIOR0 = 5;  // RUN with an odd step over the largest table
  player_release(&device.player);
  load(SNAILFW_TABLE_CAPACITY, 123456789UL, 1, 2000, 4000, 3000);
  player_start(&device.player, table_in_use(&device.tables), 0);
  frames(2000);
  GPIOR0 = 6;  // the main loop late: the interrupt finds no frame ready (underrun), five times
  for (uint8_t i = 0; i < 5; i++) sleep_mode();
  frames(1);
  GPIOR0 = 7;  // RELEASE while the pulses play: the overflow's release path, then both compare interrupts
  for (uint8_t i = 0; i < 20; i++) {
    player_start(&device.player, table_in_use(&device.tables), 0);
    frames(3);
    player_release(&device.player);
    frames(3);
  }
  GPIOR0 = 8;  // LIVE while RUN: an odd step, the head's delay slewing up and down across pos (both branches)
  player_release(&device.player);
  load(SNAILFW_TABLE_CAPACITY, 123456789UL, 1, 2000, 4000, 3000);
  player_live(&device.player, table_in_use(&device.tables), 98765432UL, ((uint32_t)SNAILFW_TABLE_CAPACITY << 24) - 1, 1);
  player_start(&device.player, table_in_use(&device.tables), 0);
  frames(20);
  player_live(&device.player, table_in_use(&device.tables), 234567891UL, 12345UL, 3456789UL);
  frames(800);
  player_live(&device.player, table_in_use(&device.tables), 123456789UL, ((uint32_t)143 << 24), 7654321UL);
  frames(400);
  GPIOR0 = 0;
  cli();
  sleep_enable();
  sleep_cpu();
  for (;;) {
  }
}
