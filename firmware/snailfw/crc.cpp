// CRC-16/CCITT-FALSE and CRC-32 (zlib), a byte at a time from 256-entry tables in flash (1.5 KB),
// built by the compiler from the polynomials.
#include "crc.h"

#include "hw_progmem.h"
#include "le_bytes.h"

namespace {

struct Crc16Table {
  uint16_t v[256];
};
struct Crc32Table {
  uint32_t v[256];
};

constexpr Crc16Table make_crc16_table() {
  Crc16Table t{};
  for (uint16_t i = 0; i < 256; i++) {
    uint16_t c = (uint16_t)(i << 8);
    for (uint8_t bit = 0; bit < 8; bit++) c = (uint16_t)((c & 0x8000u) ? (c << 1) ^ 0x1021u : c << 1);
    t.v[i] = c;
  }
  return t;
}

constexpr Crc32Table make_crc32_table() {
  Crc32Table t{};
  for (uint16_t i = 0; i < 256; i++) {
    uint32_t c = i;
    for (uint8_t bit = 0; bit < 8; bit++) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320UL : c >> 1;
    t.v[i] = c;
  }
  return t;
}

constexpr Crc16Table crc16_table SNAIL_FLASH = make_crc16_table();
constexpr Crc32Table crc32_table SNAIL_FLASH = make_crc32_table();

}  // namespace

uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  return (uint16_t)((uint16_t)(crc << 8) ^ snail_flash_u16(&crc16_table.v[(uint8_t)((crc >> 8) ^ byte)]));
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
  return (crc >> 8) ^ snail_flash_u32(&crc32_table.v[(uint8_t)(crc ^ byte)]);
}

uint32_t crc32_final(uint32_t crc) { return ~crc; }

uint32_t crc32(const uint8_t* data, uint16_t len) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc32_update(crc, data[i]);
  return crc32_final(crc);
}
