// Waveform tables: the one in use and the staging one, filled by BEGIN / CHUNK / COMMIT.
#ifndef SNAILFW_TABLE_H
#define SNAILFW_TABLE_H

#include <stdint.h>

#include "le_bytes.h"

#include "config.h"

struct TableStore {
  uint8_t bytes[2][SNAILFW_TABLE_BYTES_MAX];  // header then ch0 and ch1 samples, as on the wire
  uint8_t in_use;          // index of the table in use; the other one is the staging table
  uint8_t committed;       // 1 once a table has been committed
  uint8_t uploading;       // 1 between a good BEGIN and the COMMIT that ends it
  uint32_t in_use_crc32;   // CRC-32 of the table in use
  uint32_t declared_crc32; // CRC-32 the BEGIN announced for the staging table
  uint16_t body_len;       // staging body bytes: 4 * samples
  uint16_t chunks;         // CHUNK frames the staging body takes
  uint16_t next_chunk;     // the chunk index expected next
};

// Empties both tables: nothing committed, no upload.
void table_init(TableStore* store);
// 1 when step plays a table of n samples in a cycle of 2 to cycle_frames_max frames (BEGIN's and LIVE's check).
static inline __attribute__((always_inline)) uint8_t table_step_ok(uint8_t n, uint32_t step) {
  uint32_t wrap = (uint32_t)n << SNAIL_TABLE_PHASE_FRAC_BITS;
  uint32_t step_min = (wrap + (SNAIL_TABLE_CYCLE_FRAMES_MAX - 1)) / SNAIL_TABLE_CYCLE_FRAMES_MAX;
  return step >= step_min && step <= wrap / 2;
}
// The status BEGIN answers for a 20-byte header: OK, BAD_HEADER or BAD_LIMITS.
uint8_t table_check_header(const uint8_t* header);
// BEGIN: validates the header, clears the staging table and starts an upload; *chunks is set
// on OK. A rejected BEGIN ends any upload in progress. The table in use is never touched.
uint8_t table_begin(TableStore* store, uint32_t table_crc32, const uint8_t* header, uint16_t* chunks);
// CHUNK: stores len body bytes at index * chunk_data_max: OK, NO_UPLOAD or BAD_CHUNK.
uint8_t table_chunk(TableStore* store, uint16_t index, const uint8_t* data, uint8_t len);
// COMMIT: checks completeness, CRC-32 and samples, then makes the staging table the one in use.
// busy: the player is ramping or running. *crc32 is the CRC-32 computed (0 when not computed).
// Any status but OK ends the upload and leaves the table in use as it was.
uint8_t table_commit(TableStore* store, uint8_t busy, uint32_t* crc32);
// The staging table's bytes, for a table that comes from elsewhere than an upload (the EEPROM at
// power-up); ends any upload in progress.
uint8_t* table_staging(TableStore* store);
// Makes the staging table the one in use when its header passes BEGIN's checks and its samples
// COMMIT's (OK), with crc32 as its CRC-32; otherwise returns that status and changes nothing else.
// For power-up: unlike COMMIT it does not ask whether the player is playing.
uint8_t table_install(TableStore* store, uint32_t crc32);
// The bytes of the table in use (header and body), 0 when none.
uint16_t table_in_use_length(const TableStore* store);
// The table in use (header then samples), or 0 when none has been committed.
const uint8_t* table_in_use(const TableStore* store);

#endif  // SNAILFW_TABLE_H
