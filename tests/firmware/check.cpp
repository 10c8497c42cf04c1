// Check bookkeeping and number printing for the test runners.
#include "check.h"

static uint32_t checks;
static uint32_t failures;

void check_out_u32(uint32_t v) {
  char buf[11];
  uint8_t i = sizeof buf - 1;
  buf[i] = 0;
  do {
    buf[--i] = (char)('0' + v % 10);
    v /= 10;
  } while (v);
  check_out(buf + i);
}

void check_out_i32(int32_t v) {
  if (v < 0) {
    check_out("-");
    check_out_u32((uint32_t)0 - (uint32_t)v);
  } else {
    check_out_u32((uint32_t)v);
  }
}

static void fail_line(const char* file, uint16_t line) {
  check_out_text(TEXT("FAIL "));
  check_out_text(file);
  check_out(":");
  check_out_u32(line);
}

bool check_record(bool ok, const char* file, uint16_t line) {
  checks++;
  if (!ok) {
    failures++;
    fail_line(file, line);
    check_out("\n");
  }
  return ok;
}

bool check_equal(int32_t got, int32_t want, const char* file, uint16_t line) {
  bool ok = got == want;
  checks++;
  if (!ok) {
    failures++;
    fail_line(file, line);
    check_out_text(TEXT(" got "));
    check_out_i32(got);
    check_out_text(TEXT(" want "));
    check_out_i32(want);
    check_out("\n");
  }
  return ok;
}

void check_suite(const char* name) {
  check_out_text(TEXT("suite "));
  check_out_text(name);
  check_out("\n");
}

uint32_t check_count(void) { return checks; }

uint32_t check_failures(void) { return failures; }
