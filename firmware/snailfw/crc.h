// CRC-16/CCITT-FALSE for frames and CRC-32 (zlib) for tables, table-driven (tables in flash).
#ifndef SNAILFW_CRC_H
#define SNAILFW_CRC_H

#include <stdint.h>

#define CRC16_INIT 0xFFFFu
#define CRC32_INIT 0xFFFFFFFFUL

// Folds one byte into a CRC-16/CCITT-FALSE register (start from CRC16_INIT; no final xor).
uint16_t crc16_update(uint16_t crc, uint8_t byte);
// CRC-16/CCITT-FALSE of len bytes: "123456789" gives 0x29B1.
uint16_t crc16(const uint8_t* data, uint16_t len);
// Writes the CRC-16 of data[0..len) little-endian at data + len (the frame and record trailer);
// returns len + 2. data must have room for len + 2 bytes.
uint16_t crc16_append(uint8_t* data, uint16_t len);
// Folds one byte into a CRC-32 register (start from CRC32_INIT; finish with crc32_final).
uint32_t crc32_update(uint32_t crc, uint8_t byte);
// The CRC-32 value of a register: its complement.
uint32_t crc32_final(uint32_t crc);
// CRC-32 (zlib.crc32) of len bytes: "123456789" gives 0xCBF43926.
uint32_t crc32(const uint8_t* data, uint16_t len);

#endif  // SNAILFW_CRC_H
