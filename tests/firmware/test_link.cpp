// Frame receiver: resync after garbage, overlong and short frames, CRC errors and NAKs, duplicates.
#include "check.h"
#include "crc.h"
#include "fixture.h"
#include "link.h"
#include "suites.h"

static uint8_t handled;  // handler calls

static uint8_t count_handler(void*, uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body) {
  handled++;
  body[0] = SNAIL_ST_OK;
  body[1] = handled;
  body[2] = msg;
  body[3] = len;
  body[4] = len ? payload[0] : 0;
  return 5;
}

// Feeds n bytes; returns the length of the last reply written to reply (0 if none).
static uint8_t feed(Link* link, const uint8_t* bytes, uint8_t n, uint8_t* reply) {
  uint8_t wire[LINK_WIRE_MAX];
  uint8_t last = 0;
  for (uint8_t i = 0; i < n; i++) {
    uint8_t len = link_process(link, bytes[i], count_handler, 0, wire);
    if (len) {
      for (uint8_t k = 0; k < len; k++) reply[k] = wire[k];
      last = len;
    }
  }
  return last;
}

static bool same(const uint8_t* a, const uint8_t* b, uint8_t n) {
  for (uint8_t i = 0; i < n; i++) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

// Decodes reply wire bytes with a fresh receiver; returns the event, fills seq/msg/body.
static uint8_t decode(const uint8_t* wire, uint8_t n, Link* rx, uint8_t* body_len) {
  link_init(rx);
  uint8_t ev = LINK_NONE;
  for (uint8_t i = 0; i < n; i++) {
    uint8_t e = link_rx_byte(rx, wire[i]);
    if (e != LINK_NONE) ev = e;
  }
  link_payload(rx, body_len);
  return ev;
}

static void framing(Link* link, Link* rx) {
  uint8_t frame[SNAIL_FRAME_WIRE_MAX];
  uint8_t reply[LINK_WIRE_MAX];
  uint8_t payload[SNAIL_PAYLOAD_MAX];
  for (uint8_t i = 0; i < SNAIL_PAYLOAD_MAX; i++) payload[i] = (uint8_t)(i + 1);
  uint8_t n = link_encode(7, 0x42, payload, 3, frame);

  link_init(link);
  handled = 0;
  const uint8_t garbage[] = {0x05, 0x01, 0x00};  // bad COBS before the delimiter
  feed(link, garbage, 3, reply);
  uint8_t r = feed(link, frame, n, reply);
  CHECK_EQ(handled, 1);
  CHECK_EQ(link->counters.resyncs, 1);
  CHECK_EQ(link->counters.frames_ok, 1);
  uint8_t body_len = 0;
  CHECK_EQ(decode(reply, r, rx, &body_len), LINK_FRAME);
  CHECK_EQ(link_seq(rx), 7);
  CHECK_EQ(link_msg(rx), 0x42 | 0x80);
  CHECK_EQ(body_len, 5);

  const uint8_t empty[] = {0x00, 0x00, 0x00};  // empty frames: ignored, counted nowhere
  CHECK_EQ(feed(link, empty, 3, reply), 0);
  CHECK_EQ(link->counters.resyncs, 1);

  const uint8_t too_short[] = {0x00, 0x04, 0x01, 0x02, 0x03, 0x00};  // decodes to 3 bytes
  CHECK_EQ(feed(link, too_short, 6, reply), 0);
  CHECK_EQ(link->counters.resyncs, 2);

  uint8_t junk_replies = 0;
  for (uint8_t i = 0; i < 100; i++) {
    uint8_t junk = (uint8_t)(i | 1);
    junk_replies = (uint8_t)(junk_replies + feed(link, &junk, 1, reply));
  }
  CHECK_EQ(junk_replies, 0);
  CHECK_EQ(link->counters.resyncs, 3);  // counted once, when it passed 62 bytes
  n = link_encode(8, 0x42, payload, 3, frame);
  r = feed(link, frame, n, reply);
  CHECK(r > 0);
  CHECK_EQ(handled, 2);
  CHECK_EQ(link->counters.resyncs, 3);

  n = link_encode(9, 0x42, payload, SNAIL_PAYLOAD_MAX, frame);  // the longest frame: 64 bytes
  CHECK_EQ(n, SNAIL_FRAME_WIRE_MAX);
  CHECK(feed(link, frame, n, reply) > 0);
  CHECK_EQ(handled, 3);
  frame[n - 1] = 0x11;  // one encoded byte more than fits, then the delimiter
  const uint8_t delimiter = 0x00;
  CHECK_EQ(feed(link, frame, n, reply), 0);
  CHECK_EQ(feed(link, &delimiter, 1, reply), 0);
  CHECK_EQ(handled, 3);
  CHECK_EQ(link->counters.resyncs, 4);
}

static void crc_errors(Link* link, Link* rx) {
  uint8_t frame[SNAIL_FRAME_WIRE_MAX];
  uint8_t reply[LINK_WIRE_MAX];
  const uint8_t payload[] = {0xAA, 0xBB};
  link_init(link);
  handled = 0;
  uint8_t n = link_encode(33, 0x42, payload, 2, frame);
  frame[3] ^= 0x01;  // the msg byte: 0x42 becomes 0x43
  uint8_t r = feed(link, frame, n, reply);
  CHECK_EQ(handled, 0);
  CHECK_EQ(link->counters.crc_errors, 1);
  CHECK_EQ(link->counters.frames_ok, 0);
  uint8_t nak[LINK_WIRE_MAX];
  const uint8_t bad_crc = SNAIL_ST_BAD_CRC;
  uint8_t k = link_encode(33, 0xFF, &bad_crc, 1, nak);
  CHECK_EQ(r, k);
  CHECK(same(reply, nak, k));
  uint8_t body_len = 0;
  CHECK_EQ(decode(reply, r, rx, &body_len), LINK_FRAME);
  CHECK_EQ(link_msg(rx), 0xFF);
  CHECK_EQ(body_len, 1);
  frame[3] ^= 0x01;  // the retransmission is intact
  CHECK(feed(link, frame, n, reply) > 0);
  CHECK_EQ(handled, 1);
  CHECK_EQ(link->counters.frames_ok, 1);
}

static void duplicates(Link* link, Link* rx) {
  uint8_t frame[SNAIL_FRAME_WIRE_MAX];
  uint8_t first[LINK_WIRE_MAX];
  uint8_t again[LINK_WIRE_MAX];
  const uint8_t payload[] = {0x5A};
  link_init(link);
  handled = 0;
  uint8_t n = link_encode(200, 0x42, payload, 1, frame);
  uint8_t r1 = feed(link, frame, n, first);
  uint8_t r2 = feed(link, frame, n, again);
  CHECK_EQ(handled, 1);  // not executed again
  CHECK_EQ(r1, r2);
  CHECK(same(first, again, r1));
  CHECK_EQ(link->counters.duplicates, 1);
  CHECK_EQ(link->counters.frames_ok, 1);

  n = link_encode(200, 0x43, payload, 1, frame);  // same seq, other msg: new
  feed(link, frame, n, again);
  CHECK_EQ(handled, 2);
  n = link_encode(201, 0x43, payload, 1, frame);  // new seq
  feed(link, frame, n, again);
  CHECK_EQ(handled, 3);
  uint8_t body_len = 0;
  decode(again, (uint8_t)(feed(link, frame, n, again)), rx, &body_len);
  CHECK_EQ(handled, 3);
  CHECK_EQ(link_payload(rx, &body_len)[1], 3);  // the cached reply of the third execution
  CHECK_EQ(link->counters.duplicates, 2);

  uint8_t ident[SNAIL_FRAME_WIRE_MAX];
  uint8_t m = link_encode(5, SNAIL_MSG_IDENTIFY, 0, 0, ident);
  feed(link, ident, m, again);
  feed(link, ident, m, again);
  CHECK_EQ(handled, 5);  // IDENTIFY is never a duplicate
  feed(link, frame, n, again);
  CHECK_EQ(handled, 6);  // and it forgot the frame before it
  CHECK_EQ(link->counters.duplicates, 2);
  CHECK_EQ(link->counters.frames_ok, 6);
}

void suite_link(void) {
  check_suite(TEXT("link"));
  framing(&fx_link, &fx_rx);
  crc_errors(&fx_link, &fx_rx);
  duplicates(&fx_link, &fx_rx);
}
