// Frame receiver (delimiters, COBS, CRC-16, resync counting), duplicate detection and replies.
#include "link.h"

#include "cobs.h"
#include "crc.h"
#include "le_bytes.h"

static uint8_t wire_of_raw(const uint8_t* raw, uint8_t raw_len, uint8_t* wire) {
  wire[0] = SNAIL_DELIMITER;
  uint8_t n = cobs_encode(raw, raw_len, wire + 1);
  wire[n + 1] = SNAIL_DELIMITER;
  return (uint8_t)(n + 2);
}

void link_init(Link* link) {
  link->rx_len = 0;
  link->frame_len = 0;
  link->rx_overlong = 0;
  link->have_last = 0;
  link->reply_len = 0;
  link->counters.frames_ok = 0;
  link->counters.crc_errors = 0;
  link->counters.resyncs = 0;
  link->counters.duplicates = 0;
}

static uint8_t end_of_frame(Link* link) {
  uint8_t n = link->rx_len;
  link->rx_len = 0;
  if (link->rx_overlong) {
    link->rx_overlong = 0;
    return LINK_NONE;  // already counted when it overflowed
  }
  if (n == 0) return LINK_NONE;  // empty frame: ignored, counted nowhere
  int16_t raw_len = cobs_decode(link->rx, n, link->rx);
  if (raw_len < 4) {
    link->counters.resyncs++;
    return LINK_NONE;
  }
  uint16_t want = crc16(link->rx, (uint16_t)(raw_len - 2));
  uint16_t got = le_u16(link->rx + raw_len - 2);
  link->frame_len = (uint8_t)raw_len;
  if (want != got) {
    link->counters.crc_errors++;
    return LINK_BAD_CRC;
  }
  return LINK_FRAME;
}

uint8_t link_rx_byte(Link* link, uint8_t byte) {
  if (byte == SNAIL_DELIMITER) return end_of_frame(link);
  if (link->rx_overlong) return LINK_NONE;
  if (link->rx_len >= LINK_RX_MAX) {
    link->rx_overlong = 1;
    link->counters.resyncs++;
    return LINK_NONE;
  }
  link->rx[link->rx_len++] = byte;
  return LINK_NONE;
}

uint8_t link_seq(const Link* link) { return link->rx[0]; }

uint8_t link_msg(const Link* link) { return link->rx[1]; }

const uint8_t* link_payload(const Link* link, uint8_t* len) {
  *len = (uint8_t)(link->frame_len - 4);
  return link->rx + 2;
}

// Completes the raw frame whose body_len body bytes are at raw + 2: seq, msg, then the CRC-16.
// Returns the raw length.
static uint8_t seal(uint8_t* raw, uint8_t seq, uint8_t msg, uint8_t body_len) {
  raw[0] = seq;
  raw[1] = msg;
  return (uint8_t)crc16_append(raw, (uint16_t)(2 + body_len));
}

uint8_t link_encode(uint8_t seq, uint8_t msg, const uint8_t* body, uint8_t body_len, uint8_t* wire) {
  uint8_t raw[SNAIL_RAW_MAX];
  for (uint8_t i = 0; i < body_len; i++) raw[2 + i] = body[i];
  return wire_of_raw(raw, seal(raw, seq, msg, body_len), wire);
}

static uint8_t execute(Link* link, LinkHandler handler, void* ctx, uint8_t* wire) {
  uint8_t seq = link_seq(link);
  uint8_t msg = link_msg(link);
  uint8_t len;
  const uint8_t* payload = link_payload(link, &len);
  link->counters.frames_ok++;
  uint8_t body_len = handler(ctx, msg, payload, len, link->reply + 2);
  link->reply_len = seal(link->reply, seq, (uint8_t)(msg | SNAIL_REPLY_FLAG), body_len);
  link->last_seq = seq;
  link->last_msg = msg;
  link->have_last = msg != SNAIL_MSG_IDENTIFY;
  return wire_of_raw(link->reply, link->reply_len, wire);
}

uint8_t link_process(Link* link, uint8_t byte, LinkHandler handler, void* ctx, uint8_t* wire) {
  uint8_t event = link_rx_byte(link, byte);
  if (event == LINK_BAD_CRC) {
    uint8_t status = SNAIL_ST_BAD_CRC;
    return link_encode(link_seq(link), SNAIL_MSG_NAK | SNAIL_REPLY_FLAG, &status, 1, wire);
  }
  if (event != LINK_FRAME) return 0;
  if (link->have_last && link_seq(link) == link->last_seq && link_msg(link) == link->last_msg &&
      link_msg(link) != SNAIL_MSG_IDENTIFY) {
    link->counters.duplicates++;
    return wire_of_raw(link->reply, link->reply_len, wire);
  }
  return execute(link, handler, ctx, wire);
}
