// COBS: known encodings, invalid encodings, round trips of every length up to a full frame.
#include "check.h"
#include "cobs.h"
#include "protocol.h"
#include "suites.h"

static bool same(const uint8_t* a, const uint8_t* b, uint8_t n) {
  for (uint8_t i = 0; i < n; i++) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

static void known(const uint8_t* raw, uint8_t raw_len, const uint8_t* enc, uint8_t enc_len) {
  uint8_t out[8];
  CHECK_EQ(cobs_encode(raw, raw_len, out), enc_len);
  CHECK(same(out, enc, enc_len));
  CHECK_EQ(cobs_decode(enc, enc_len, out), raw_len);
  CHECK(same(out, raw, raw_len));
}

// Separate functions keep the AVR's stack small (their buffers are never live together).
static void __attribute__((noinline)) known_encodings(void) {
  const uint8_t r1[] = {0x00};
  const uint8_t e1[] = {0x01, 0x01};
  known(r1, 1, e1, 2);
  const uint8_t r2[] = {0x00, 0x00};
  const uint8_t e2[] = {0x01, 0x01, 0x01};
  known(r2, 2, e2, 3);
  const uint8_t r3[] = {0x11, 0x22, 0x00, 0x33};
  const uint8_t e3[] = {0x03, 0x11, 0x22, 0x02, 0x33};
  known(r3, 4, e3, 5);
  const uint8_t r4[] = {0x11, 0x00, 0x00, 0x00};
  const uint8_t e4[] = {0x02, 0x11, 0x01, 0x01, 0x01};
  known(r4, 4, e4, 5);
  const uint8_t e0[] = {0x01};
  known(r1, 0, e0, 1);
}

static void __attribute__((noinline)) invalid_encodings(void) {
  uint8_t out[8];
  const uint8_t bad_code[] = {0x05, 0x11, 0x22};  // the group runs past the end
  CHECK_EQ(cobs_decode(bad_code, 3, out), -1);
  const uint8_t zero_code[] = {0x02, 0x11, 0x00, 0x22};
  CHECK_EQ(cobs_decode(zero_code, 4, out), -1);
}

static void __attribute__((noinline)) round_trips(void) {
  uint8_t raw[SNAIL_RAW_MAX];
  uint8_t enc[SNAIL_RAW_MAX + 1];
  uint32_t seed = 12345;
  for (uint8_t len = 0; len <= SNAIL_RAW_MAX; len++) {
    for (uint8_t rep = 0; rep < 8; rep++) {
      for (uint8_t i = 0; i < len; i++) {
        seed = seed * 1103515245UL + 12345UL;
        uint8_t b = (uint8_t)(seed >> 16);
        raw[i] = (rep & 1) && (b & 3) == 0 ? 0 : b;  // some runs rich in zeros
      }
      uint8_t n = cobs_encode(raw, len, enc);
      CHECK_EQ(n, len + 1);
      bool no_zero = true;
      for (uint8_t i = 0; i < n; i++) no_zero = no_zero && enc[i] != 0;
      CHECK(no_zero);
      CHECK_EQ(cobs_decode(enc, n, enc), len);  // in place
      CHECK(same(enc, raw, len));
    }
  }
}

void suite_cobs(void) {
  check_suite(TEXT("cobs"));
  known_encodings();
  invalid_encodings();
  round_trips();
}
