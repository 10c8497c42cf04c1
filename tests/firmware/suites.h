// The test suites both runners call (each returns after recording its checks).
#ifndef SNAILFW_TEST_SUITES_H
#define SNAILFW_TEST_SUITES_H

// CRC-16/CCITT-FALSE and CRC-32 check values.
void suite_crc(void);
// COBS encodings and round trips.
void suite_cobs(void);
// Frame receiver, resync, CRC errors and NAKs, duplicates and the reply cache.
void suite_link(void);
// BEGIN / CHUNK / COMMIT validation and the two tables.
void suite_table(void);
// Message lengths, statuses and reply fields of the dispatcher.
void suite_device(void);
// SAVE, FORGET and power-up on a fake EEPROM: round trip, autorun, corrupt and forged records, arguments.
void suite_store(void);
// SAVE write by write: a power cut after every write, lost writes (EEPROM_FAIL), skipped writes.
void suite_store_writes(void);
// Playback arithmetic: interpolation against the analytic gait, clamping, ramp, cycles, drift.
void suite_player(void);
// The one-frame look-ahead of the frame interrupt, and playback during a SAVE.
void suite_next_frame(void);
// The golden vectors of protocol/vectors in directory dir (native runner only).
void suite_vectors(const char* dir);

#endif  // SNAILFW_TEST_SUITES_H
