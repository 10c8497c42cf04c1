// libFuzzer target: UART bytes into snailfw's link + dispatcher, player ticks between, checked
// byte for byte against ref_model and against the safety invariants of PROTOCOL.md.
//
// Input grammar (a sequence of ops; a truncated op uses what is left, zero-padded):
//   0x00-0x1F RAW     n, then n bytes fed to the UART as they are
//   0x20-0x3F FRAME   seq, msg, len (mod 58), payload: a frame with a correct CRC-16;
//                     op bit 0: no leading delimiter, bit 1: CRC-16 made wrong
//   0x40-0x5F TICK    k: (k + 1) * {1, 16, 256, 1024}[op & 3] player frames (Timer1 interrupts)
//   0x60-0x7F UPLOAD  20 header bytes, then 4 * N body bytes: BEGIN, every CHUNK, COMMIT with
//                     fresh seqs; op bit 0: wrong declared CRC-32, bit 1: no COMMIT, bit 2: send
//                     each CHUNK twice, bit 3: make the header valid, bit 4: cap samples at 40000
//   0x80-0x9F CMD     op & 7: IDENTIFY, COMMIT, START(k cycles), STOP, STATUS, START(endless),
//                     resend the last generated frame (a duplicate), START(u32 cycles)
//   0xA0-0xFF         the op byte itself, fed to the UART (garbage between frames)
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "device.h"
#include "link.h"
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

struct Harness {
  Link link;
  Device dev;
  RefDevice ref;
  uint8_t seq;                  // next seq of a generated frame
  uint8_t last_gen[REF_WIRE_MAX];
  size_t last_gen_len;
};

static Harness H;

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
    CHECK(p->n == h[1] && p->step == ref_u32(h + 2) && p->ramp_ticks == ref_u16(h + 6));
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
  const LinkCounters* c = &H.link.counters;
  CHECK(c->frames_ok == (H.ref.frames_ok & 0xFFFF));
  CHECK(c->duplicates == (H.ref.duplicates & 0xFFFF));
  CHECK(c->crc_errors == (H.ref.rx.crc_errors & 0xFFFF));
  CHECK(c->resyncs == (H.ref.rx.resyncs & 0xFFFF));
}

// One byte over the UART, then the reply the firmware sent, checked against the model's.
static void feed(uint8_t byte) {
  static Device before;
  RefEvent ev = ref_rx_byte(&H.ref.rx, byte);
  if (ev != REF_NONE) memcpy(&before, &H.dev, sizeof before);
  uint8_t wire[LINK_WIRE_MAX];
  uint8_t n = link_process(&H.link, byte, device_handle, &H.dev, wire);
  CHECK(n <= SNAIL_FRAME_WIRE_MAX);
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
    CHECK(body[0] == want[0]);  // same status
    CHECK(len == want_len && memcmp(body, want, len) == 0);
    CHECK(n == want_n && memcmp(wire, want_wire, n) == 0);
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

static void tick(uint32_t frames) {
  for (uint32_t k = 0; k < frames; k++) {
    const Player* p = &H.dev.player;
    uint8_t state = p->state;
    uint16_t prev[2] = {p->cur[0], p->cur[1]};
    uint16_t out[2];
    uint32_t want[2];
    uint8_t got = player_tick(&H.dev.player, out);
    int has = ref_tick(&H.ref.player, want);
    CHECK(got == has);
    CHECK(p->state == H.ref.player.state);
    CHECK(p->cycles_done == H.ref.player.cycles_done);
    CHECK(H.ref.player.frame_in_cycle <= 0xFFFF && p->frame_in_cycle == H.ref.player.frame_in_cycle);
    if (!got) break;  // IDLE stays IDLE: the remaining frames change nothing
    const uint8_t* t = H.ref.player.table;
    uint32_t ramp = ref_u16(t + 6);
    for (int ch = 0; ch < 2; ch++) {
      CHECK(out[ch] == want[ch]);
      CHECK(out[ch] >= SNAIL_TABLE_PULSE_MIN_TICKS && out[ch] <= SNAIL_TABLE_PULSE_MAX_TICKS);
      uint32_t lo = ref_u16(t + (ch ? 14 : 8)), hi = ref_u16(t + (ch ? 16 : 10));
      if (state == SNAIL_STATE_RUN) CHECK(out[ch] >= lo && out[ch] <= hi);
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

static void op_cmd(uint8_t op, Input* in) {
  uint8_t cycles[4] = {0, 0, 0, 0};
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

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  link_init(&H.link);
  device_init(&H.dev, &H.link.counters);
  ref_init(&H.ref);
  H.seq = 0;
  H.last_gen_len = 0;
  check_device();
  Input in = {data, size, 0};
  while (in.more()) {
    uint8_t op = in.byte();
    if (op < 0x20) {
      uint8_t n = in.byte();
      for (uint8_t k = 0; k < n && in.more(); k++) feed(in.byte());
    } else if (op < 0x40) {
      op_frame(op, &in);
    } else if (op < 0x60) {
      static const uint32_t scale[4] = {1, 16, 256, 1024};
      tick((in.byte() + 1u) * scale[op & 3]);
    } else if (op < 0x80) {
      op_upload(op, &in);
    } else if (op < 0xA0) {
      op_cmd(op, &in);
    } else {
      feed(op);
    }
  }
  check_device();
  return 0;
}
