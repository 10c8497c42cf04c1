// COBS (Consistent Overhead Byte Stuffing): removes every 0x00 so that 0x00 can delimit frames.
#ifndef SNAILFW_COBS_H
#define SNAILFW_COBS_H

#include <stdint.h>

// Encodes len bytes of in (len <= 253) into out, which must hold len + 1 bytes; no delimiters.
// Returns the encoded length (len + 1).
uint8_t cobs_encode(const uint8_t* in, uint8_t len, uint8_t* out);
// Decodes len bytes (no delimiters, no 0x00 inside) into out; out may be in (decodes in place).
// Returns the decoded length, or -1 when the encoding is invalid.
int16_t cobs_decode(const uint8_t* in, uint8_t len, uint8_t* out);

#endif  // SNAILFW_COBS_H
