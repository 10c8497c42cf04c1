// CRC-16/CCITT-FALSE and CRC-32 (zlib), a byte at a time from 256-entry tables in flash (1.5 KB),
// built by the compiler from the polynomials.
#include "crc.h"

#include "hw_progmem.h"
#include "le_bytes.h"

namespace {

// Entry i of each table: 8 steps of the bitwise CRC, one C++11 constexpr recursion a step (the
// Arduino build compiles with -std=gnu++11), expanded 256 times by the TABLE macros.
constexpr uint16_t crc16_steps(uint16_t c, uint8_t k) {
  return k == 0 ? c : crc16_steps((uint16_t)((c & 0x8000u) ? (uint16_t)(c << 1) ^ 0x1021u : (uint16_t)(c << 1)), (uint8_t)(k - 1));
}
constexpr uint32_t crc32_steps(uint32_t c, uint8_t k) {
  return k == 0 ? c : crc32_steps((c & 1u) ? (c >> 1) ^ 0xEDB88320UL : c >> 1, (uint8_t)(k - 1));
}
#define CRC16_AT(i) crc16_steps((uint16_t)((i) << 8), 8)
#define CRC32_AT(i) crc32_steps((uint32_t)(i), 8)
#define TABLE4(f, i) f(i), f(i + 1), f(i + 2), f(i + 3)
#define TABLE16(f, i) TABLE4(f, i), TABLE4(f, i + 4), TABLE4(f, i + 8), TABLE4(f, i + 12)
#define TABLE64(f, i) TABLE16(f, i), TABLE16(f, i + 16), TABLE16(f, i + 32), TABLE16(f, i + 48)
#define TABLE256(f) TABLE64(f, 0), TABLE64(f, 64), TABLE64(f, 128), TABLE64(f, 192)

const uint16_t crc16_table[256] SNAIL_FLASH = {TABLE256(CRC16_AT)};
const uint32_t crc32_table[256] SNAIL_FLASH = {TABLE256(CRC32_AT)};

}  // namespace

uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  return (uint16_t)((uint16_t)(crc << 8) ^ snail_flash_u16(&crc16_table[(uint8_t)((crc >> 8) ^ byte)]));
}

uint16_t crc16(const uint8_t* data, uint16_t len) {
  uint16_t crc = CRC16_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc16_update(crc, data[i]);
  return crc;
}

uint16_t crc16_append(uint8_t* data, uint16_t len) {
  le_put_u16(data + len, crc16(data, len));
  return (uint16_t)(len + 2);
}

uint32_t crc32_update(uint32_t crc, uint8_t byte) {
  return (crc >> 8) ^ snail_flash_u32(&crc32_table[(uint8_t)(crc ^ byte)]);
}

uint32_t crc32_final(uint32_t crc) { return ~crc; }

uint32_t crc32(const uint8_t* data, uint16_t len) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc32_update(crc, data[i]);
  return crc32_final(crc);
}
