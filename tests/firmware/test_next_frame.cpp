// The one-frame look-ahead: refill and take, the underrun fault, and playback undisturbed by a SAVE (2 s of EEPROM writes).
#include "check.h"
#include "crc.h"
#include "fake_eeprom.h"
#include "next_frame.h"
#include "store_fixture.h"
#include "suites.h"

// A virtual board: the frame interrupt every 20 ms takes the next frame (or repeats the last);
// the pulses of every frame go into a CRC-32. An EEPROM byte write takes 3.3 ms, during which
// hw_eeprom's wait loop runs the busy hook (the refill) when `yield_in_writes`, as the firmware's does.
static NextFrame next;
static uint32_t now_us, next_isr_us, frames_out, pulses_crc;
static uint16_t out[2];
static bool yield_in_writes;

static uint16_t underruns;  // frames the interrupt found nothing ready

static void interrupt(void) {
  if (next_frame_take(&next)) {  // the real interrupt's hand-over, with the copy to the pins around it
    out[0] = next.outputs ? (uint16_t)(next.ocr[0] + 1) : 0;
    out[1] = next.outputs ? (uint16_t)(next.ocr[1] + 1) : 0;
    next_frame_taken(&next);
  } else {
    underruns++;
  }
  for (uint8_t ch = 0; ch < 2; ch++) {
    pulses_crc = crc32_update(pulses_crc, (uint8_t)out[ch]);
    pulses_crc = crc32_update(pulses_crc, (uint8_t)(out[ch] >> 8));
  }
  frames_out++;
  next_isr_us += 20000;
}

static void refill(void) { next_frame_refill(&next, &fx_device.player); }

// Time passes until `until_us`: the interrupt fires on schedule; the main loop refills after each
// one when it may (`main_loop_free`).
static void run_until(uint32_t until_us, bool main_loop_free) {
  while (next_isr_us <= until_us) {
    now_us = next_isr_us;
    interrupt();
    if (main_loop_free) refill();
  }
  now_us = until_us;
}

static void one_write(void) { run_until(now_us + 3300, yield_in_writes); }

static void board_reset(void) {
  next_frame_init(&next);
  underruns = 0;
  now_us = 0;
  next_isr_us = 20000;
  frames_out = 0;
  pulses_crc = CRC32_INIT;
  out[0] = out[1] = 0;
  refill();
}

// The largest table (120 samples a channel, 500 bytes: a SAVE of 517 writes, 1.7 s), 300 frames a cycle.
static uint16_t wave(const void*, uint8_t ch, uint8_t k) { return (uint16_t)(8u * (2000u + 7u * k + 500u * ch)); }
static const TableSpec big = {120, ((uint32_t)120 << 24) / 300, 50, {1000, 1000}, {5000, 5000}, {3000, 3000}, wave, 0};

// Plays the big table for `frames` frames after START, with a SAVE (autorun) sent at frame save_at (0: none).
static uint32_t play(uint16_t frames, uint16_t save_at, uint32_t* save_frames) {
  fake_eeprom_erase();  // nothing autoruns at the power-up: START ramps from home
  sx_boot_and_upload(&big);
  board_reset();
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  while (frames_out < frames) {
    if (save_at && frames_out == save_at) {
      uint32_t before = frames_out, saved = 0;
      fake_eeprom_erase();  // every table byte is a write: about 600, 2 s
      fake_ee.on_write = one_write;
      CHECK_EQ(sx_save(1, 0, &saved), SNAIL_ST_OK);
      fake_ee.on_write = 0;
      *save_frames = frames_out - before;
    }
    run_until(next_isr_us, true);
  }
  return pulses_crc;
}

static void refill_and_take(void) {
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  board_reset();
  CHECK_EQ(next.ready, 1);
  CHECK_EQ(next.outputs, 0);  // IDLE: no pulses
  CHECK_EQ(next_frame_refill(&next, &fx_device.player), 0);  // still waiting: nothing computed
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  interrupt();
  CHECK_EQ(out[0], 0);  // the frame computed before START
  refill();
  interrupt();
  CHECK(out[0] == fx_device.player.cur[0] && out[1] == fx_device.player.cur[1]);
  CHECK(out[0] != 0);
  CHECK_EQ(next.underrun, 0);
  interrupt();  // nothing refilled: the last frame repeats
  CHECK_EQ(underruns, 1);
  CHECK_EQ(next.underrun, 1);
  CHECK(out[0] == fx_device.player.cur[0]);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_UNDERRUN, 0);  // the main loop has not seen it yet
  refill();
  CHECK_EQ(next.underrun, 0);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_UNDERRUN, SNAIL_FAULT_UNDERRUN);
}

// The fault bit on the wire: STATUS shows UNDERRUN from the first late frame on, through START and
// STOP, until the next reset (as RX_OVERFLOW and WATCHDOG); playback itself goes on.
static uint8_t status_faults(void) {
  uint8_t body[SNAIL_STATUS_REP_SIZE + 1];
  CHECK_EQ(fx_request(SNAIL_MSG_STATUS, 0, 0, body), SNAIL_STATUS_REP_SIZE + 1);
  CHECK_EQ(body[0], SNAIL_ST_OK);
  return body[1 + SNAIL_STATUS_REP_FAULTS];
}

static void underrun_in_status(void) {
  fake_eeprom_erase();
  sx_boot_and_upload(&sx_spec_a);
  board_reset();
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  run_until(next_isr_us + 20000UL * 10, true);  // ten frames on time
  CHECK_EQ(underruns, 0);
  CHECK_EQ(status_faults() & SNAIL_FAULT_UNDERRUN, 0);
  run_until(next_isr_us + 20000UL * 2, false);  // the main loop busy: the first of three interrupts takes
  CHECK_EQ(underruns, 2);                      // the frame computed before, the other two find none
  CHECK_EQ(status_faults() & SNAIL_FAULT_UNDERRUN, 0);  // STATUS reports the frame computed last
  refill();
  CHECK_EQ(status_faults() & SNAIL_FAULT_UNDERRUN, SNAIL_FAULT_UNDERRUN);
  CHECK_EQ(player_busy(&fx_device.player), 1);  // playback goes on (the ramp, here)
  CHECK_EQ(fx_stop(), SNAIL_ST_OK);
  CHECK_EQ(fx_start(0), SNAIL_ST_OK);
  run_until(next_isr_us + 20000UL * 5, true);
  CHECK_EQ(underruns, 2);
  CHECK_EQ(status_faults() & SNAIL_FAULT_UNDERRUN, SNAIL_FAULT_UNDERRUN);
  fx_reset();
  CHECK_EQ(status_faults() & SNAIL_FAULT_UNDERRUN, 0);
}

static void save_leaves_playback_undisturbed(void) {
  uint32_t save_frames = 0;
  uint32_t plain = play(300, 0, &save_frames);
  CHECK_EQ(underruns, 0);
  yield_in_writes = true;
  uint32_t with_save = play(300, 40, &save_frames);
  CHECK(save_frames >= 80);  // the SAVE took 1.7 s of frames (85: 517 writes of 3.3 ms)...
  CHECK_EQ(underruns, 0);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_UNDERRUN, 0);
  CHECK(with_save == plain);  // ...and every frame is the one the plain run played
  yield_in_writes = false;    // a SAVE that blocks the main loop, as before the busy hook
  uint32_t blocked = play(300, 40, &save_frames);
  CHECK(underruns >= 80);
  CHECK(blocked != plain);
  CHECK_EQ(fx_device.player.faults & SNAIL_FAULT_UNDERRUN, SNAIL_FAULT_UNDERRUN);
}

void suite_next_frame(void) {
  check_suite(TEXT("next frame"));
  refill_and_take();
  underrun_in_status();
  save_leaves_playback_undisturbed();
}
