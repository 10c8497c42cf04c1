// Test fixtures: a device with its link, table sources and uploads through the real dispatcher.
#ifndef SNAILFW_TEST_FIXTURE_H
#define SNAILFW_TEST_FIXTURE_H

#include <stdint.h>

#include "device.h"
#include "link.h"

// The bytes of a whole table (header + body), produced one at a time so that no copy of a
// 500-byte table is needed in the AVR's 2 KB of RAM.
struct TableSource {
  uint16_t len;
  uint8_t (*byte_at)(const void* ctx, uint16_t offset);
  const void* ctx;
};

// A table described by its header fields and a function giving sample k of channel ch.
struct TableSpec {
  uint8_t n;
  uint32_t step;
  uint16_t ramp;
  uint16_t min[2];
  uint16_t max[2];
  uint16_t home[2];
  uint16_t (*sample)(const void* ctx, uint8_t ch, uint8_t k);
  const void* ctx;
};

// The shared fixtures (one of each: the AVR has no room for more).
extern Link fx_link;
extern Device fx_device;
extern Link fx_rx;  // a second receiver, to decode replies

// Resets fx_link and fx_device to power-up.
void fx_reset(void);
// A source reading spec (which must outlive it).
TableSource fx_spec_source(const TableSpec* spec);
// A source reading len bytes at data.
TableSource fx_bytes_source(const uint8_t* data, uint16_t len);
// The CRC-32 of a source's bytes.
uint32_t fx_source_crc32(const TableSource* src);
// Sends one request straight to the dispatcher; returns the reply body length, body[0] the status.
uint8_t fx_request(uint8_t msg, const uint8_t* payload, uint8_t len, uint8_t* body);
// BEGIN with the source's header and the given CRC-32; returns the status, *chunks the count.
uint8_t fx_begin(const TableSource* src, uint32_t crc32, uint16_t* chunks);
// CHUNK index with the right bytes of the source; returns the status.
uint8_t fx_chunk(const TableSource* src, uint16_t index);
// COMMIT; returns the status, *crc32 the CRC-32 the device reported.
uint8_t fx_commit(uint32_t* crc32);
// BEGIN, every CHUNK, COMMIT; returns the first status that is not OK, or OK.
uint8_t fx_upload(const TableSource* src);
// START with cycles; returns the status.
uint8_t fx_start(uint32_t cycles);
// STOP; returns the status.
uint8_t fx_stop(void);
// RELEASE; returns the status.
uint8_t fx_release(void);
// One frame of the player: out gets the pulses (0, 0 when none); returns the state after it.
uint8_t fx_tick(uint16_t out[2]);
// Ticks until the player leaves RAMP (at most limit frames); returns the frames ticked.
uint32_t fx_ramp_to_run(uint32_t limit);
// Puts the player in HOLD on the given pulses through the protocol: a constant table, START,
// ramp, STOP. The table in use is then that constant table.
uint8_t fx_hold_at(uint16_t ch0, uint16_t ch1);

#endif  // SNAILFW_TEST_FIXTURE_H
