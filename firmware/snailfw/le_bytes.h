// Little-endian field access in wire frames, tables and the EEPROM record (never memcpy a struct).
#ifndef SNAILFW_LE_BYTES_H
#define SNAILFW_LE_BYTES_H

#include <stdint.h>

// The u16 stored little-endian at p.
static inline uint16_t le_u16(const uint8_t* p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }

// The u32 stored little-endian at p.
static inline uint32_t le_u32(const uint8_t* p) {
  return (uint32_t)le_u16(p) | ((uint32_t)le_u16(p + 2) << 16);
}

// Stores v little-endian at p.
static inline void le_put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)v;
  p[1] = (uint8_t)(v >> 8);
}

// Stores v little-endian at p.
static inline void le_put_u32(uint8_t* p, uint32_t v) {
  le_put_u16(p, (uint16_t)v);
  le_put_u16(p + 2, (uint16_t)(v >> 16));
}

#endif  // SNAILFW_LE_BYTES_H
