// COBS encoder (frames of at most 253 bytes) and in-place-safe decoder.
#include "cobs.h"

uint8_t cobs_encode(const uint8_t* in, uint8_t len, uint8_t* out) {
  uint8_t code_at = 0;  // where the current group's code byte goes
  uint8_t o = 1;
  uint8_t code = 1;
  for (uint8_t i = 0; i < len; i++) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    } else {
      out[o++] = in[i];
      code++;  // at most 254: len <= 253 never fills a 0xFF group
    }
  }
  out[code_at] = code;
  return o;
}

int16_t cobs_decode(const uint8_t* in, uint8_t len, uint8_t* out) {
  uint8_t i = 0;
  uint8_t o = 0;
  while (i < len) {
    uint8_t code = in[i];
    if (code == 0 || (uint16_t)i + code > len) return -1;
    i++;
    for (uint8_t k = 1; k < code; k++) {
      if (in[i] == 0) return -1;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < len) out[o++] = 0;
  }
  return o;
}
