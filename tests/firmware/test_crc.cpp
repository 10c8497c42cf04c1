// CRC check values: CRC-16/CCITT-FALSE 0x29B1 and CRC-32 0xCBF43926 for "123456789"; the CRC-16 trailer.
#include "check.h"
#include "crc.h"
#include "suites.h"

void suite_crc(void) {
  check_suite(TEXT("crc"));
  const uint8_t digits[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK_EQ(crc16(digits, 9), 0x29B1);
  CHECK(crc32(digits, 9) == 0xCBF43926UL);
  CHECK_EQ(crc16(digits, 0), 0xFFFF);
  CHECK(crc32(digits, 0) == 0);
  const uint8_t zeros[4] = {0, 0, 0, 0};
  CHECK(crc32(zeros, 4) == 0x2144DF1CUL);  // zlib.crc32(bytes(4))
  CHECK_EQ(crc16(zeros, 4), 0x84C0);        // CRC-16/CCITT-FALSE of four zero bytes
  uint16_t c16 = CRC16_INIT;
  uint32_t c32 = CRC32_INIT;
  for (uint8_t i = 0; i < 9; i++) {
    c16 = crc16_update(c16, digits[i]);
    c32 = crc32_update(c32, digits[i]);
  }
  CHECK_EQ(c16, 0x29B1);
  CHECK(crc32_final(c32) == 0xCBF43926UL);
  uint8_t framed[11] = {'1', '2', '3', '4', '5', '6', '7', '8', '9', 0, 0};
  CHECK_EQ(crc16_append(framed, 9), 11);
  CHECK_EQ(framed[9], 0xB1);  // little-endian trailer
  CHECK_EQ(framed[10], 0x29);
}
