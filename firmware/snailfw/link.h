// Serial link: byte-at-a-time frame receiver, duplicate detection with a reply cache, frame encoder.
#ifndef SNAILFW_LINK_H
#define SNAILFW_LINK_H

#include <stdint.h>

#include "protocol.h"

#define LINK_RX_MAX (SNAIL_FRAME_WIRE_MAX - 2)    // encoded bytes between two delimiters
#define LINK_REPLY_BODY_MAX (1 + SNAIL_STATUS_REP_SIZE)  // status + the largest reply (STATUS)
#define LINK_REPLY_RAW_MAX (2 + LINK_REPLY_BODY_MAX + 2)
#define LINK_WIRE_MAX (LINK_REPLY_RAW_MAX + 3)    // COBS overhead + two delimiters

// What one received byte completed.
#define LINK_NONE 0     // nothing yet (or a frame dropped for framing)
#define LINK_FRAME 1    // a frame with a valid CRC: link_seq/link_msg/link_payload describe it
#define LINK_BAD_CRC 2  // a frame that failed its CRC: answer with a NAK

struct LinkCounters {
  uint16_t frames_ok;   // frames executed (duplicates excluded)
  uint16_t crc_errors;  // frames that decoded but failed their CRC
  uint16_t resyncs;     // frames dropped for framing: too long, bad COBS, too short
  uint16_t duplicates;  // repeated frames answered from the reply cache
};

struct Link {
  uint8_t rx[LINK_RX_MAX];   // encoded bytes, then the decoded raw frame (in place)
  uint8_t rx_len;            // encoded bytes collected so far
  uint8_t frame_len;         // raw length of the frame just decoded
  uint8_t rx_overlong;       // 1 while discarding the rest of a too-long frame
  uint8_t have_last;         // 1 when last_seq/last_msg/reply hold the last executed frame
  uint8_t last_seq;
  uint8_t last_msg;
  uint8_t reply_len;         // raw reply length (crc16 included)
  uint8_t reply[LINK_REPLY_RAW_MAX];
  LinkCounters counters;
};

// Executes one new request: writes status and reply fields to body, returns their length (>= 1,
// at most LINK_REPLY_BODY_MAX). ctx is the pointer given to link_process.
typedef uint8_t (*LinkHandler)(void* ctx, uint8_t msg, const uint8_t* payload, uint8_t len,
                               uint8_t* body);

// Resets the receiver, the counters and the remembered frame.
void link_init(Link* link);
// Feeds one received byte to the frame receiver; returns LINK_NONE, LINK_FRAME or LINK_BAD_CRC.
uint8_t link_rx_byte(Link* link, uint8_t byte);
// The seq byte of the frame just received (valid after LINK_FRAME or LINK_BAD_CRC).
uint8_t link_seq(const Link* link);
// The msg byte of the frame just received (valid after LINK_FRAME).
uint8_t link_msg(const Link* link);
// The payload of the frame just received and its length (valid after LINK_FRAME).
const uint8_t* link_payload(const Link* link, uint8_t* len);
// Builds the wire bytes (00 COBS(raw) 00) of seq, msg, body into wire (LINK_WIRE_MAX or more
// for replies; SNAIL_FRAME_WIRE_MAX for any frame, body <= SNAIL_PAYLOAD_MAX); returns the length.
uint8_t link_encode(uint8_t seq, uint8_t msg, const uint8_t* body, uint8_t body_len, uint8_t* wire);
// Feeds one byte; on a complete frame runs handler (or answers a duplicate from the cache, or
// NAKs a bad CRC) and writes the reply's wire bytes to wire (LINK_WIRE_MAX). Returns their length.
uint8_t link_process(Link* link, uint8_t byte, LinkHandler handler, void* ctx, uint8_t* wire);

#endif  // SNAILFW_LINK_H
