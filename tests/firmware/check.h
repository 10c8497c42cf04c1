// A tiny test harness shared by the native and the AVR test runners: checks, counts, output.
#ifndef SNAILFW_TEST_CHECK_H
#define SNAILFW_TEST_CHECK_H

#include <stdint.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#define TEXT(s) PSTR(s)
#else
#define TEXT(s) (s)
#endif

// Writes a TEXT() string (in flash on the AVR) to the test output; provided by each runner.
void check_out_text(const char* text);
// Writes a RAM string to the test output; provided by each runner.
void check_out(const char* s);
// Writes an unsigned decimal number to the test output.
void check_out_u32(uint32_t v);
// Writes a signed decimal number to the test output.
void check_out_i32(int32_t v);
// Records one check at file:line (file a TEXT() string); prints a FAIL line when it failed.
// Returns ok so that callers can stop early.
bool check_record(bool ok, const char* file, uint16_t line);
// As check_record for got == want, printing both values when they differ.
bool check_equal(int32_t got, int32_t want, const char* file, uint16_t line);
// Starts a named group of checks (name a TEXT() string).
void check_suite(const char* name);
// Checks run and failed so far.
uint32_t check_count(void);
uint32_t check_failures(void);

// The test file's name, once per file: PSTR() would store it again at every check, and __FILE__ is the whole
// path, so a checkout in a longer folder made the AVR test ELFs overflow their flash (the makefile passes
// CHECK_FILE, the bare file name).
#ifndef CHECK_FILE
#define CHECK_FILE __FILE__
#endif
#ifdef __AVR__
static const char check_file_name[] PROGMEM = CHECK_FILE;
#else
static const char check_file_name[] = CHECK_FILE;
#endif

#define CHECK(cond) check_record((cond), check_file_name, __LINE__)
#define CHECK_EQ(got, want) check_equal((int32_t)(got), (int32_t)(want), check_file_name, __LINE__)

#endif  // SNAILFW_TEST_CHECK_H
