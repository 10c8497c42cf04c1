// libFuzzer target: UART bytes into snailfw's link + dispatcher, player ticks between, checked
// byte for byte against ref_model and against the safety invariants of PROTOCOL.md.
//
// Input grammar (a sequence of ops; a truncated op uses what is left, zero-padded):
//   0x00-0x1F RAW     n, then n bytes fed to the UART as they are
//   0x20-0x3F FRAME   seq, msg, len (mod 58), payload: a frame with a correct CRC-16;
//                     op bit 0: no leading delimiter, bit 1: CRC-16 made wrong
//   0x40-0x5F TICK    k: (k + 1) * {1, 4, 16, 64}[op & 3] player frames (Timer1 interrupts; at most
//                     16,384 an op and 70,000 an input, so that an input costs milliseconds:
//                     four ops cover the longest cycle, 65,535 frames)
//   0x60-0x7F UPLOAD  20 header bytes, then 4 * N body bytes: BEGIN, every CHUNK, COMMIT with
//                     fresh seqs; op bit 0: wrong declared CRC-32, bit 1: no COMMIT, bit 2: send
//                     each CHUNK twice, bit 3: make the header valid, bit 4: cap samples at 40000
//   0x80-0x9F CMD     op & 7: IDENTIFY, COMMIT, START(k cycles), STOP, STATUS, START(endless),
//                     resend the last generated frame (a duplicate), START(u32 cycles);
//                     op bit 3 with op & 7 = 1 or 4: RELEASE instead of COMMIT or STATUS
//   0xA0-0xA1 POWER   power-cycle: reset, then power-up from the EEPROM (op bit 0: after a watchdog reset)
//   0xA2      CUT     k (u16): the power fails at the (k + 1)-th EEPROM byte write from now on
//   0xA3      POKE    addr (u16, mod 1024), x: EEPROM byte addr ^= x (x = 0 counts as 0x01)
//   0xA4      WINDOW  20 header bytes (made valid), 4 * N body bytes (capped at 40000), then a
//                     go-back-N upload with two CHUNKs in flight (PROTOCOL.md's window): each
//                     transmission takes one input byte, & 3: 0 delivered, 1 lost, 2 duplicated,
//                     3 held back and delivered after the next; after each window the host goes
//                     back to the first chunk not yet taken; COMMIT once all are taken (or the
//                     input runs out)
//   0xA5-0xFF         the op byte itself, fed to the UART (garbage between frames)
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "device.h"
#include "link.h"
#include "next_frame.h"
#include "player.h"
#include "protocol.h"
#include "ref_model.h"

// A violated invariant: say which, then trap (libFuzzer saves the input as a crash).
#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "fuzz_device: check failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      __builtin_trap();                                                        \
    }                                                                          \
  } while (0)

// A RAM EEPROM whose power can fail after a set number of byte writes.
struct FakeEeprom {
  uint8_t mem[REF_EEPROM_SIZE];
  long writes_left;  // -1: no power cut armed
  int cut;           // 1 once a write was lost to the power cut
  int poked;         // 1 when POKE changed bytes behind the firmware's back since power-up
};

static uint8_t ee_read(void* ctx, uint16_t addr) {
  CHECK(addr < REF_EEPROM_SIZE);
  return ((FakeEeprom*)ctx)->mem[addr];
}

static void ee_update(void* ctx, uint16_t addr, uint8_t value) {
  FakeEeprom* e = (FakeEeprom*)ctx;
  CHECK(addr < REF_EEPROM_SIZE);
  if (e->mem[addr] == value) return;
  if (e->writes_left == 0 || e->cut) {
    e->cut = 1;
    return;
  }
  if (e->writes_left > 0) e->writes_left--;
  e->mem[addr] = value;
}

struct Harness {
  Link link;
  Device dev;
  RefDevice ref;
  FakeEeprom ee;
  Eeprom eeprom;
  uint8_t seq;                  // next seq of a generated frame
  uint32_t frames_left;         // player frames this input may still tick (FRAME_BUDGET)
  NextFrame next;               // the frame the main loop computes for the frame interrupt
  uint8_t last_gen[REF_WIRE_MAX];
  size_t last_gen_len;
};

static Harness H;

// Player frames an input may tick in all: one longest cycle (65,535 frames) and the longest ramp
// (4,000 frames) fit, and an input costs at most about 10 ms, so that the fuzzer's time goes to
// varied inputs. TICK ops past the budget tick nothing (every frame that is ticked is checked).
#define FRAME_BUDGET 70000u

struct Input {
  const uint8_t* p;
  size_t n, i;
  uint8_t byte() { return i < n ? p[i++] : 0; }
  int more() const { return i < n; }
};

// Firmware state that must match the model whenever no frame is half-received.
static void check_device() {
  const TableStore* t = &H.dev.tables;
  const uint8_t* in_use = table_in_use(t);
  CHECK((in_use != 0) == (H.ref.has_table != 0));
  if (in_use) {
    CHECK(memcmp(in_use, H.ref.in_use, H.ref.in_use_len) == 0);
    CHECK(t->in_use_crc32 == ref_crc32(in_use, ref_table_len(in_use[SNAIL_HDR_SAMPLES])));
    CHECK(t->in_use_crc32 == H.ref.in_use_crc);
  }
  const Player* p = &H.dev.player;
  CHECK(p->state == H.ref.player.state);
  if (p->state != SNAIL_STATE_IDLE) {  // something was STARTed: only ever a verified table
    const uint8_t* played = p->samples - SNAIL_TABLE_HEADER_SIZE;
    CHECK(played == t->bytes[0] || played == t->bytes[1]);
    const uint8_t* h = H.ref.player.table;  // the header copied at START: a verified one
    CHECK(p->n == h[1] && p->step == H.ref.player.live_step && p->ramp_ticks == ref_u16(h + 6));
    CHECK(p->delay == H.ref.player.delay && p->delay_target == H.ref.player.delay_target);
    CHECK(p->delay < ((uint32_t)p->n << 24));
    for (int ch = 0; ch < 2; ch++) {
      CHECK(p->min_ticks[ch] == ref_u16(h + (ch ? 14 : 8)));
      CHECK(p->max_ticks[ch] == ref_u16(h + (ch ? 16 : 10)));
      CHECK(p->min_ticks[ch] >= SNAIL_TABLE_PULSE_MIN_TICKS && p->max_ticks[ch] <= SNAIL_TABLE_PULSE_MAX_TICKS);
    }
    CHECK(ref_crc32(h, ref_table_len(h[1])) == H.ref.player.table_crc);
    if (player_busy(p)) {  // what plays is the table in use, byte for byte
      CHECK(played == in_use);
      CHECK(memcmp(played, H.ref.player.table, H.ref.in_use_len) == 0);
      CHECK(ref_crc32(played, H.ref.in_use_len) == H.ref.player.table_crc);
    }
  }
  CHECK(H.dev.boot == H.ref.boot);
  CHECK(H.dev.saved_crc32 == (H.ref.has_saved ? H.ref.saved_crc : 0));
  CHECK(H.dev.saved_autorun == (H.ref.has_saved ? H.ref.saved_autorun : 0));
  if (!H.ee.poked) {  // what the EEPROM holds is what the device believes it saved
    uint32_t crc = 0, cycles = 0;
    int autorun = 0;
    int verdict = ref_record_verdict(H.ee.mem, &crc, &autorun, &cycles);
    CHECK((verdict == SNAIL_BOOT_LOADED) == (H.ref.has_saved != 0));
    if (H.ref.has_saved) CHECK(crc == H.ref.saved_crc && autorun == H.ref.saved_autorun);
  }
  const LinkCounters* c = &H.link.counters;
  CHECK(c->frames_ok == (H.ref.frames_ok & 0xFFFF));
  CHECK(c->duplicates == (H.ref.duplicates & 0xFFFF));
  CHECK(c->crc_errors == (H.ref.rx.crc_errors & 0xFFFF));
  CHECK(c->resyncs == (H.ref.rx.resyncs & 0xFFFF));
}

// Reset and power-up from the EEPROM, the firmware and the model alike.
static void power_cycle(uint8_t reset_faults) {
  link_init(&H.link);
  next_frame_init(&H.next);
  device_init(&H.dev, &H.link.counters);
  device_boot(&H.dev, &H.eeprom, reset_faults);
  ref_boot(&H.ref, H.ee.mem, reset_faults);
  H.ee.writes_left = -1;
  H.ee.cut = 0;
  H.ee.poked = 0;
  check_device();
}

// The power failed during a SAVE or FORGET: the record must be the one before, or none.
static void after_power_cut(const uint8_t* before) {
  uint32_t crc0 = 0, crc1 = 0, cycles0 = 0, cycles1 = 0;
  int auto0 = 0, auto1 = 0;
  int v0 = ref_record_verdict(before, &crc0, &auto0, &cycles0);
  int v1 = ref_record_verdict(H.ee.mem, &crc1, &auto1, &cycles1);
  CHECK(v1 == SNAIL_BOOT_NONE || (v1 == v0 && crc1 == crc0 && auto1 == auto0 && cycles1 == cycles0));
  power_cycle(0);
}

// One byte over the UART, then the reply the firmware sent, checked against the model's.
static void feed(uint8_t byte) {
  static Device before;
  static uint8_t image[REF_EEPROM_SIZE];
  RefEvent ev = ref_rx_byte(&H.ref.rx, byte);
  if (ev != REF_NONE) memcpy(&before, &H.dev, sizeof before);
  if (ev != REF_NONE && H.ee.writes_left >= 0) memcpy(image, H.ee.mem, sizeof image);
  uint8_t wire[LINK_WIRE_MAX];
  uint8_t n = link_process(&H.link, byte, device_handle, &H.dev, wire);
  CHECK(n <= SNAIL_FRAME_WIRE_MAX);
  if (H.ee.cut) {  // no reply ever left: the board lost power in the middle of this frame
    after_power_cut(image);
    return;
  }
  if (ev == REF_NONE) {
    CHECK(n == 0);
    return;
  }
  uint8_t seq, msg, body[64];
  size_t len;
  CHECK(ref_parse_reply(wire, n, &seq, &msg, body, &len));  // one frame, good CRC-16
  for (uint8_t k = 1; k + 1 < n; k++) CHECK(wire[k] != 0);
  CHECK(seq == H.ref.rx.raw[0]);
  uint8_t rmsg = H.ref.rx.raw[1];
  if (ev == REF_BAD_CRC) {  // NAK: nothing executed
    CHECK(msg == 0xFF && len == 1 && body[0] == SNAIL_ST_BAD_CRC);
    CHECK(memcmp(&before, &H.dev, sizeof before) == 0);
  } else if (H.ref.have_last && seq == H.ref.last_seq && rmsg == H.ref.last_msg &&
             rmsg != SNAIL_MSG_IDENTIFY) {  // duplicate: the cached reply, nothing executed
    H.ref.duplicates++;
    CHECK(n == H.ref.last_wire_len && memcmp(wire, H.ref.last_wire, n) == 0);
    CHECK(memcmp(&before, &H.dev, sizeof before) == 0);
  } else {
    H.ref.frames_ok++;
    uint8_t want[64];
    size_t want_len = ref_execute(&H.ref, rmsg, H.ref.rx.raw + 2, H.ref.rx.raw_len - 4, want);
    uint8_t want_wire[REF_WIRE_MAX];
    size_t want_n = ref_frame(seq, (uint8_t)(rmsg | 0x80), want, want_len, want_wire);
    CHECK(msg == (uint8_t)(rmsg | 0x80));
#ifdef SNAIL_ST_BAD_ARG
    if (ref_is_save(rmsg) && want[0] == SNAIL_ST_BAD_ARG && !H.ref.has_table &&
        body[0] == SNAIL_ST_NO_TABLE) {  // PROTOCOL.md leaves the order of these two open
      want[0] = body[0];
      want_n = ref_frame(seq, (uint8_t)(rmsg | 0x80), want, want_len, want_wire);
    }
#endif
    CHECK(body[0] == want[0]);  // same status
    CHECK(len == want_len && memcmp(body, want, len) == 0);
    CHECK(n == want_n && memcmp(wire, want_wire, n) == 0);
    if (body[0] == SNAIL_ST_OK && (ref_is_save(rmsg) || rmsg == SNAIL_MSG_FORGET)) H.ee.poked = 0;
    H.ref.have_last = rmsg != SNAIL_MSG_IDENTIFY;
    H.ref.last_seq = seq;
    H.ref.last_msg = rmsg;
    memcpy(H.ref.last_wire, wire, n);
    H.ref.last_wire_len = n;
  }
  check_device();
}

static void feed_all(const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; i++) feed(data[i]);
}

// A frame with a fresh seq; kept for the "resend" command.
static void send_frame(uint8_t msg, const uint8_t* payload, size_t len) {
  H.last_gen_len = ref_frame(H.seq++, msg, payload, len, H.last_gen);
  feed_all(H.last_gen, H.last_gen_len);
}

// The per-frame loop: no coverage instrumentation (its branches are the checks, which never guide).
__attribute__((no_sanitize("coverage"))) static void tick(uint32_t frames) {
  const uint8_t* t = H.ref.player.table;  // the table started last: it cannot change while ticking
  const uint32_t ramp = ref_u16(t + 6);
  const uint32_t lo[2] = {ref_u16(t + 8), ref_u16(t + 14)}, hi[2] = {ref_u16(t + 10), ref_u16(t + 16)};
  for (uint32_t k = 0; k < frames; k++) {
    const Player* p = &H.dev.player;
    uint8_t state = p->state;
    uint16_t prev[2] = {p->cur[0], p->cur[1]};
    uint16_t out[2];
    uint32_t want[2];
    CHECK(next_frame_refill(&H.next, &H.dev.player) == 1);  // the main loop's frame work
    CHECK(next_frame_refill(&H.next, &H.dev.player) == 0 && H.next.ready);  // taken only once
    CHECK(next_frame_take(&H.next));                        // the frame interrupt's hand-over
    uint8_t got = H.next.outputs;                           // what the frame interrupt copies
    out[0] = (uint16_t)(H.next.ocr[0] + 1);
    out[1] = (uint16_t)(H.next.ocr[1] + 1);
    next_frame_taken(&H.next);
    int has = ref_tick(&H.ref.player, want);
    CHECK(got == has);
    CHECK(p->state == H.ref.player.state);
    CHECK(p->cycles_done == H.ref.player.cycles_done);
    CHECK(H.ref.player.frame_in_cycle <= 0xFFFF && p->frame_in_cycle == H.ref.player.frame_in_cycle);
    if (!got) break;  // IDLE stays IDLE: the remaining frames change nothing
    for (int ch = 0; ch < 2; ch++) {
      CHECK(out[ch] == want[ch]);
      CHECK(out[ch] >= SNAIL_TABLE_PULSE_MIN_TICKS && out[ch] <= SNAIL_TABLE_PULSE_MAX_TICKS);
      CHECK(out[ch] >= lo[ch] && out[ch] <= hi[ch]);  // from START on, RAMP and HOLD included
      if (state == SNAIL_STATE_RAMP) CHECK(abs((int)out[ch] - (int)prev[ch]) <= (int)ramp);
      if (state == SNAIL_STATE_HOLD) CHECK(out[ch] == prev[ch]);
    }
    if (state == SNAIL_STATE_HOLD) break;  // HOLD stays HOLD with the same pulses
  }
  check_device();
}

static void op_frame(uint8_t op, Input* in) {
  uint8_t seq = in->byte(), msg = in->byte(), len = (uint8_t)(in->byte() % 58);
  uint8_t payload[57];
  for (uint8_t k = 0; k < len; k++) payload[k] = in->byte();
  uint8_t raw[61] = {seq, msg};
  memcpy(raw + 2, payload, len);
  uint16_t crc = (uint16_t)(ref_crc16(raw, 2u + len) ^ ((op & 2) ? 0xA5C3 : 0));
  raw[2 + len] = (uint8_t)crc;
  raw[3 + len] = (uint8_t)(crc >> 8);
  uint8_t wire[REF_WIRE_MAX];
  size_t n = ref_wire_of_raw(raw, 4u + len, wire);
  size_t from = (op & 1) ? 1 : 0;
  feed_all(wire + from, n - from);
}

static void sanitize_header(uint8_t* h) {
  h[0] = 1;
  h[1] = (uint8_t)(2 + h[1] % 143);
  uint64_t wrap = (uint64_t)h[1] << 24, lo = (wrap + 65534) / 65535, hi = wrap / 2;
  uint64_t step = lo + ref_u32(h + 2) % (hi - lo + 1);
  for (int k = 0; k < 4; k++) h[2 + k] = (uint8_t)(step >> (8 * k));
  uint32_t ramp = 1 + ref_u16(h + 6) % 50;
  h[6] = (uint8_t)ramp;
  h[7] = 0;
  for (int ch = 0; ch < 2; ch++) {
    uint8_t* l = h + (ch ? 14 : 8);
    uint32_t v[3];
    for (int k = 0; k < 3; k++) v[k] = 1000 + ref_u16(l + 2 * k) % 4001;
    for (int a = 0; a < 3; a++)
      for (int b = a + 1; b < 3; b++)
        if (v[b] < v[a]) { uint32_t s = v[a]; v[a] = v[b]; v[b] = s; }
    uint32_t order[3] = {v[0], v[2], v[1]};  // min, max, home
    for (int k = 0; k < 3; k++) {
      l[2 * k] = (uint8_t)order[k];
      l[2 * k + 1] = (uint8_t)(order[k] >> 8);
    }
  }
}

static void op_upload(uint8_t op, Input* in) {
  uint8_t table[20 + 4 * 255];
  for (int k = 0; k < 20; k++) table[k] = in->byte();
  if (op & 8) sanitize_header(table);
  size_t body = 4 * (size_t)table[1];
  for (size_t k = 0; k < body; k += 2) {
    uint32_t v = in->byte() | (uint32_t)in->byte() << 8;
    if ((op & 16) && v > 40000) v = 40000;
    table[20 + k] = (uint8_t)v;
    table[21 + k] = (uint8_t)(v >> 8);
  }
  uint32_t crc = ref_crc32(table, 20 + body) ^ ((op & 1) ? 1u : 0u);
  uint8_t begin[24];
  for (int k = 0; k < 4; k++) begin[k] = (uint8_t)(crc >> (8 * k));
  memcpy(begin + 4, table, 20);
  send_frame(SNAIL_MSG_BEGIN, begin, sizeof begin);
  for (size_t at = 0, index = 0; at < body; at += 48, index++) {
    uint8_t chunk[50];
    size_t len = body - at < 48 ? body - at : 48;
    chunk[0] = (uint8_t)index;
    chunk[1] = (uint8_t)(index >> 8);
    memcpy(chunk + 2, table + 20 + at, len);
    send_frame(SNAIL_MSG_CHUNK, chunk, 2 + len);
    if (op & 4) send_frame(SNAIL_MSG_CHUNK, chunk, 2 + len);
  }
  if (!(op & 2)) send_frame(SNAIL_MSG_COMMIT, 0, 0);
}

// The windowed upload of PROTOCOL.md with lost, duplicated and reordered frames inside the window.
// The host learns what the device took from the replies; here from the model's next chunk, which
// feed() holds to the firmware's replies byte for byte.
static void op_window(Input* in) {
  uint8_t table[20 + 4 * 255];
  for (int k = 0; k < 20; k++) table[k] = in->byte();
  sanitize_header(table);
  size_t body = 4 * (size_t)table[1];
  for (size_t k = 0; k < body; k += 2) {
    uint32_t v = in->byte() | (uint32_t)in->byte() << 8;
    if (v > 40000) v = 40000;
    table[20 + k] = (uint8_t)v;
    table[21 + k] = (uint8_t)(v >> 8);
  }
  uint32_t crc = ref_crc32(table, 20 + body);
  uint8_t begin[24];
  for (int k = 0; k < 4; k++) begin[k] = (uint8_t)(crc >> (8 * k));
  memcpy(begin + 4, table, 20);
  send_frame(SNAIL_MSG_BEGIN, begin, sizeof begin);
  if (!H.ref.uploading) return;
  uint32_t chunks = H.ref.chunks;
  uint8_t seqs[16];
  for (uint32_t c = 0; c < chunks; c++) seqs[c] = H.seq++;  // one seq a chunk, kept for its resends
  static uint8_t wire[16][REF_WIRE_MAX];
  size_t len[16];
  for (uint32_t c = 0; c < chunks; c++) {
    uint8_t chunk[50];
    size_t at = (size_t)c * 48, n = body - at < 48 ? body - at : 48;
    chunk[0] = (uint8_t)c;
    chunk[1] = (uint8_t)(c >> 8);
    memcpy(chunk + 2, table + 20 + at, n);
    len[c] = ref_frame(seqs[c], SNAIL_MSG_CHUNK, chunk, 2 + n, wire[c]);
  }
  int held = -1;
  while (H.ref.uploading && H.ref.next_chunk < chunks && in->more()) {
    uint32_t base = H.ref.next_chunk;
    for (uint32_t c = base; c < chunks && c < base + 2; c++) {  // the window: two chunk frames
      uint8_t fate = in->byte() & 3;
      if (fate == 1) continue;
      if (fate == 3 && held < 0) {
        held = (int)c;
        continue;
      }
      feed_all(wire[c], len[c]);
      if (fate == 2) feed_all(wire[c], len[c]);
      if (held >= 0 && held != (int)c) {
        feed_all(wire[held], len[held]);
        held = -1;
      }
    }
  }
  if (held >= 0) feed_all(wire[held], len[held]);  // a late frame after the window
  send_frame(SNAIL_MSG_COMMIT, 0, 0);
}

static void op_cmd(uint8_t op, Input* in) {
  uint8_t cycles[4] = {0, 0, 0, 0};
  if ((op & 8) && ((op & 7) == 1 || (op & 7) == 4)) {
    send_frame(SNAIL_MSG_RELEASE, 0, 0);
    return;
  }
  switch (op & 7) {
    case 0: send_frame(SNAIL_MSG_IDENTIFY, 0, 0); break;
    case 1: send_frame(SNAIL_MSG_COMMIT, 0, 0); break;
    case 2: cycles[0] = in->byte(); send_frame(SNAIL_MSG_START, cycles, 4); break;
    case 3: send_frame(SNAIL_MSG_STOP, 0, 0); break;
    case 4: send_frame(SNAIL_MSG_STATUS, 0, 0); break;
    case 5: send_frame(SNAIL_MSG_START, cycles, 4); break;
    case 6: feed_all(H.last_gen, H.last_gen_len); break;
    default:
      for (int k = 0; k < 4; k++) cycles[k] = in->byte();
      send_frame(SNAIL_MSG_START, cycles, 4);
  }
}

static void op_eeprom(uint8_t op, Input* in) {
  if (op <= 0xA1) {
    power_cycle(op & 1 ? SNAIL_FAULT_WATCHDOG : 0);
  } else if (op == 0xA2) {
    H.ee.writes_left = in->byte() | (long)in->byte() << 8;
  } else {
    uint16_t addr = (uint16_t)((in->byte() | in->byte() << 8) % REF_EEPROM_SIZE);
    uint8_t x = in->byte();
    H.ee.mem[addr] ^= x ? x : 1;
    H.ee.poked = 1;
  }
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  memset(H.ee.mem, 0xFF, sizeof H.ee.mem);  // an erased EEPROM
  H.eeprom.read = ee_read;
  H.eeprom.update = ee_update;
  H.eeprom.ctx = &H.ee;
  H.seq = 0;
  H.last_gen_len = 0;
  H.frames_left = FRAME_BUDGET;
  power_cycle(0);
  Input in = {data, size, 0};
  while (in.more()) {
    uint8_t op = in.byte();
    if (op < 0x20) {
      uint8_t n = in.byte();
      for (uint8_t k = 0; k < n && in.more(); k++) feed(in.byte());
    } else if (op < 0x40) {
      op_frame(op, &in);
    } else if (op < 0x60) {
      static const uint32_t scale[4] = {1, 4, 16, 64};
      uint32_t frames = (in.byte() + 1u) * scale[op & 3];
      if (frames > H.frames_left) frames = H.frames_left;
      H.frames_left -= frames;
      tick(frames);
    } else if (op < 0x80) {
      op_upload(op, &in);
    } else if (op < 0xA0) {
      op_cmd(op, &in);
    } else if (op < 0xA4) {
      op_eeprom(op, &in);
    } else if (op == 0xA4) {
      op_window(&in);
    } else {
      feed(op);
    }
  }
  check_device();
  return 0;
}
