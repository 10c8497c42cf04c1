// CRC-16/CCITT-FALSE and CRC-32 (zlib), bit by bit: no lookup tables in flash or RAM.
#include "crc.h"

#include "le_bytes.h"

uint16_t crc16_update(uint16_t crc, uint8_t byte) {
  crc ^= (uint16_t)((uint16_t)byte << 8);
  for (uint8_t bit = 0; bit < 8; bit++) {
    if (crc & 0x8000u) {
      crc = (uint16_t)((uint16_t)(crc << 1) ^ 0x1021u);
    } else {
      crc = (uint16_t)(crc << 1);
    }
  }
  return crc;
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
  crc ^= byte;
  for (uint8_t bit = 0; bit < 8; bit++) {
    if (crc & 1u) {
      crc = (crc >> 1) ^ 0xEDB88320UL;
    } else {
      crc >>= 1;
    }
  }
  return crc;
}

uint32_t crc32_final(uint32_t crc) { return ~crc; }

uint32_t crc32(const uint8_t* data, uint16_t len) {
  uint32_t crc = CRC32_INIT;
  for (uint16_t i = 0; i < len; i++) crc = crc32_update(crc, data[i]);
  return crc32_final(crc);
}
