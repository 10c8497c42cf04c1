// The fuzz oracle: a second, independent reading of PROTOCOL.md (receiver, dispatcher, player).
#ifndef SNAILFW_FUZZ_REF_MODEL_H
#define SNAILFW_FUZZ_REF_MODEL_H

#include <stddef.h>
#include <stdint.h>

#define REF_TABLE_MAX (20 + 4 * 120)
#define REF_WIRE_MAX 64

// CRC-32 (zlib) from a table built at run time (the firmware builds its own at compile time): "123456789" gives 0xCBF43926.
uint32_t ref_crc32(const uint8_t* data, size_t len);
// CRC-16/CCITT-FALSE over len bytes.
uint16_t ref_crc16(const uint8_t* data, size_t len);
// The wire bytes 00 COBS(raw) 00 of any raw frame (len <= 61); returns their length.
size_t ref_wire_of_raw(const uint8_t* raw, size_t len, uint8_t* wire);
// The wire bytes (00 COBS(seq msg body crc16) 00) of a frame; body_len <= 57; returns the length.
size_t ref_frame(uint8_t seq, uint8_t msg, const uint8_t* body, size_t body_len, uint8_t* wire);
// Decodes one reply's wire bytes (exactly one frame, both delimiters): 1 on success, with
// seq, msg and body (the bytes between msg and the CRC-16) filled in and the CRC-16 checked.
int ref_parse_reply(const uint8_t* wire, size_t len, uint8_t* seq, uint8_t* msg, uint8_t* body,
                    size_t* body_len);

// What one received byte completed.
enum RefEvent { REF_NONE, REF_FRAME, REF_BAD_CRC };

struct RefRx {
  uint8_t buf[62];
  size_t len;
  int discarding;
  uint32_t resyncs, crc_errors;
  uint8_t raw[62];  // the decoded frame (valid after REF_FRAME / REF_BAD_CRC)
  size_t raw_len;
};

struct RefPlayer {
  int state;        // SNAIL_STATE_*
  int known, clamped;
  uint64_t pos;
  uint32_t cur[2], target[2];
  uint32_t cycles_done, cycles_goal, frame_in_cycle;
  uint8_t table[REF_TABLE_MAX];  // copy of the table STARTed last
  uint32_t table_crc;
  // Its header fields and samples, read once at START (the table does not change while it plays).
  uint64_t n, step, ramp, wrap, lo[2], hi[2];
  uint32_t s[2][120];
  // The live parameters (LIVE): the committed table's step and no delay (slew 0) until a LIVE; START keeps them.
  uint64_t live_step, delay, delay_target, slew;
};

struct RefDevice {
  RefRx rx;
  uint32_t frames_ok, duplicates;
  int have_last;
  uint8_t last_seq, last_msg;
  uint8_t last_wire[REF_WIRE_MAX];
  size_t last_wire_len;
  // Upload in progress.
  int uploading;
  uint32_t declared;
  uint8_t staged[REF_TABLE_MAX];
  size_t staged_len;
  uint32_t chunks, next_chunk;
  // The last table committed with a verified CRC-32.
  int has_table;
  uint8_t in_use[REF_TABLE_MAX];
  size_t in_use_len;
  uint32_t in_use_crc;
  RefPlayer player;
  // The saved table (SAVE / FORGET) and what power-up made of it.
  int has_saved, saved_autorun;
  uint32_t saved_crc;
  uint8_t boot, reset_faults;
};

#define REF_EEPROM_SIZE 1024

// The verdict of PROTOCOL.md's power-up checks on an EEPROM image: SNAIL_BOOT_NONE, _CORRUPT or
// _LOADED (then *crc, *autorun and *cycles are the record's).
int ref_record_verdict(const uint8_t* image, uint32_t* crc, int* autorun, uint32_t* cycles);
// Power-up: ref_init, then load (and autorun) the record of image as PROTOCOL.md says.
void ref_boot(RefDevice* d, const uint8_t* image, uint8_t reset_faults);
// The status BEGIN answers for a 20-byte header.
int ref_header_status(const uint8_t* h);

// Power-up state.
void ref_init(RefDevice* d);
// Feeds one byte to the receiver model.
RefEvent ref_rx_byte(RefRx* rx, uint8_t byte);
// Executes the frame just received (not a duplicate): writes the reply body (status + fields).
size_t ref_execute(RefDevice* d, uint8_t msg, const uint8_t* payload, size_t len, uint8_t* body);
// 1 when msg is SAVE (protocol versions that have it).
int ref_is_save(uint8_t msg);
// 1 while RAMP or RUN.
int ref_busy(const RefDevice* d);
// 1 when START of table may ramp from the player's pulses: position unknown, or held within its limits.
int ref_held_within(const RefPlayer* p, const uint8_t* table);
// A table was committed (or loaded at power-up): the live parameters become its own.
void ref_table_committed(RefPlayer* p, const uint8_t* table);
// START of table (len bytes, CRC-32 crc) for cycles cycles.
void ref_start(RefPlayer* p, const uint8_t* table, size_t len, uint32_t crc, uint32_t cycles);
// One player frame: 1 and the two pulses, or 0 when IDLE.
int ref_tick(RefPlayer* p, uint32_t out[2]);
// The header's u16 at offset.
uint32_t ref_u16(const uint8_t* p);
// The header's u32 at offset.
uint32_t ref_u32(const uint8_t* p);
// Table size in bytes given its sample count.
size_t ref_table_len(uint8_t samples);

#endif  // SNAILFW_FUZZ_REF_MODEL_H
