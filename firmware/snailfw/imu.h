// The MPU-6050 on the body: found and set up at power-up, then read samples_per_frame times a frame, evenly
// spaced, from the main loop; lost after lost_after failed reads in a row. Pure logic over a Twi.
#ifndef SNAILFW_IMU_H
#define SNAILFW_IMU_H

#include <stdint.h>

#include "protocol.h"

// How a transaction stands (Twi.poll).
#define TWI_IDLE 0    // none in progress (or its end already taken)
#define TWI_BUSY 1    // on the bus
#define TWI_DONE 2    // ended: every byte acknowledged; the bytes read are handed over
#define TWI_FAILED 3  // ended: not acknowledged, or the bus failed

// A TWI master that runs one transaction at a time by itself (hw_twi.cpp's interrupt, a fake in the tests).
struct Twi {
  // Writes data (1 or 2 bytes: the register pointer, then a value) to addr7, then, when read_len (0..2) is
  // not 0, reads read_len bytes after a repeated START. 0 when the bus is still busy (nothing started).
  uint8_t (*start)(uint8_t addr7, const uint8_t* data, uint8_t data_len, uint8_t read_len);
  // TWI_IDLE, TWI_BUSY, or the end of the transaction (then copies the bytes read to data and becomes idle).
  uint8_t (*poll)(uint8_t* data);
  // Ends whatever is in progress and frees the bus.
  void (*reset)(void);
  // About 10 us of busy waiting (the power-up probe's bounded waits).
  void (*pause)(void);
};

// The MPU-6050's registers and the values PROTOCOL.md sets.
#define IMU_REG_SMPLRT_DIV 0x19
#define IMU_REG_CONFIG 0x1A
#define IMU_REG_ACCEL_CONFIG 0x1C
#define IMU_REG_ACCEL_XOUT_H 0x3B
#define IMU_REG_PWR_MGMT_1 0x6B
#define IMU_REG_WHO_AM_I 0x75

// The first read of a frame, in Timer1 ticks after the frame's start; then one every frame_ticks /
// samples_per_frame (5 ms): 1.25, 6.25, 11.25 and 16.25 ms, clear of the frame's edges.
#define IMU_SLOT0_TICKS 2500u
#define IMU_SLOT_TICKS (SNAIL_FRAME_TICKS / SNAIL_FB_SAMPLES_PER_FRAME)

struct Imu {
  const Twi* twi;
  uint8_t state;      // SNAIL_IMU_NONE, OK or LOST
  uint8_t fails;      // failed reads in a row
  uint8_t slot;       // the next read of this frame, 0..samples_per_frame
  uint8_t inflight;   // 0: no read on the bus; 1: one for slot `inflight_slot`; 2: one for the frame before
  uint8_t inflight_slot;
  int16_t last;       // the last reading along the rail, LSB
  int16_t frame[SNAIL_FB_SAMPLES_PER_FRAME];  // this frame's readings (a failed read holds the one before)
  uint32_t samples;   // reads since power-up
};

// Power-up: reads WHO_AM_I and, when it is feedback.who_am_i, wakes the sensor and sets SMPLRT_DIV, CONFIG
// and ACCEL_CONFIG (state OK); anything else leaves state NONE. Waits for each transaction (about 0.3 ms,
// at most 2 ms each, through twi->pause): call it once, before the main loop.
void imu_probe(Imu* m, const Twi* twi);
// The main loop's frame work, at `now` ticks into the current frame: takes the end of a read in flight and
// starts the next read when its slot has come. A read still on the bus when the next is due failed.
void imu_service(Imu* m, uint16_t now);
// At each frame boundary (the frame interrupt has taken the next frame): the readings of the frame just
// ended into a (slots not read hold the last reading); 1 when they are the sensor's (state OK).
uint8_t imu_take_frame(Imu* m, int16_t a[SNAIL_FB_SAMPLES_PER_FRAME]);

#endif  // SNAILFW_IMU_H
