// The fuzz oracle's wire layer: CRCs, COBS, frames and the receiver, written apart from snailfw.
#include <string.h>

#include "ref_model.h"

static void put16(uint8_t* p, uint32_t v) {
  p[0] = (uint8_t)(v & 0xFF);
  p[1] = (uint8_t)((v >> 8) & 0xFF);
}

uint32_t ref_crc32(const uint8_t* data, size_t len) {
  static uint32_t table[256];
  static int ready = 0;
  if (!ready) {
    for (uint32_t i = 0; i < 256; i++) {
      uint32_t c = i;
      for (int k = 0; k < 8; k++) c = (c >> 1) ^ (c & 1 ? 0xEDB88320u : 0);
      table[i] = c;
    }
    ready = 1;
  }
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < len; i++) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

// MSB first: each byte is XORed into the register's top, then 8 shifts; the 8 shifts of every
// 16-bit register are memoised in a 64K-entry table built on first use (the firmware uses a
// 256-entry byte table: the two share no code or table).
uint16_t ref_crc16(const uint8_t* data, size_t len) {
  static uint16_t next[65536];
  static int ready = 0;
  if (!ready) {
    for (uint32_t r = 0; r < 65536; r++) {
      uint32_t c = r;
      for (int bit = 0; bit < 8; bit++) c = ((c << 1) ^ ((c & 0x8000) ? 0x1021 : 0)) & 0xFFFF;
      next[r] = (uint16_t)c;
    }
    ready = 1;
  }
  uint32_t c = 0xFFFF;
  for (size_t i = 0; i < len; i++) c = next[(c ^ ((uint32_t)data[i] << 8)) & 0xFFFF];
  return (uint16_t)c;
}

// General COBS (groups of up to 254 data bytes); out needs len + len / 254 + 1 bytes.
static size_t cobs_enc(const uint8_t* in, size_t len, uint8_t* out) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < len; i++) {
    if (in[i]) {
      out[o++] = in[i];
      if (++code < 0xFF) continue;
    }
    out[code_at] = code;
    code_at = o++;
    code = 1;
  }
  out[code_at] = code;
  return o;
}

static long cobs_dec(const uint8_t* in, size_t len, uint8_t* out) {
  size_t i = 0, o = 0;
  while (i < len) {
    size_t code = in[i];
    if (code == 0 || i + code > len) return -1;
    for (size_t k = 1; k < code; k++) {
      if (in[i + k] == 0) return -1;
      out[o++] = in[i + k];
    }
    i += code;
    if (code != 0xFF && i < len) out[o++] = 0;
  }
  return (long)o;
}

size_t ref_wire_of_raw(const uint8_t* raw, size_t len, uint8_t* wire) {
  wire[0] = 0;
  size_t n = cobs_enc(raw, len, wire + 1);
  wire[n + 1] = 0;
  return n + 2;
}

size_t ref_frame(uint8_t seq, uint8_t msg, const uint8_t* body, size_t body_len, uint8_t* wire) {
  uint8_t raw[64];
  raw[0] = seq;
  raw[1] = msg;
  if (body_len) memcpy(raw + 2, body, body_len);
  put16(raw + 2 + body_len, ref_crc16(raw, 2 + body_len));
  return ref_wire_of_raw(raw, body_len + 4, wire);
}

int ref_parse_reply(const uint8_t* wire, size_t len, uint8_t* seq, uint8_t* msg, uint8_t* body,
                    size_t* body_len) {
  if (len < 3 || wire[0] != 0 || wire[len - 1] != 0) return 0;
  uint8_t raw[256];
  long n = cobs_dec(wire + 1, len - 2, raw);
  if (n < 4) return 0;
  if (ref_crc16(raw, (size_t)n - 2) != ref_u16(raw + n - 2)) return 0;
  *seq = raw[0];
  *msg = raw[1];
  *body_len = (size_t)n - 4;
  memcpy(body, raw + 2, *body_len);
  return 1;
}

RefEvent ref_rx_byte(RefRx* rx, uint8_t byte) {
  if (byte != 0) {
    if (rx->discarding) return REF_NONE;
    if (rx->len == sizeof rx->buf) {  // a 63rd byte without a delimiter
      rx->resyncs++;
      rx->discarding = 1;
      return REF_NONE;
    }
    rx->buf[rx->len++] = byte;
    return REF_NONE;
  }
  size_t n = rx->len;
  int was_discarding = rx->discarding;
  rx->len = 0;
  rx->discarding = 0;
  if (was_discarding || n == 0) return REF_NONE;
  long raw_len = cobs_dec(rx->buf, n, rx->raw);
  if (raw_len < 4) {
    rx->resyncs++;
    return REF_NONE;
  }
  rx->raw_len = (size_t)raw_len;
  if (ref_crc16(rx->raw, rx->raw_len - 2) != ref_u16(rx->raw + rx->raw_len - 2)) {
    rx->crc_errors++;
    return REF_BAD_CRC;
  }
  return REF_FRAME;
}
