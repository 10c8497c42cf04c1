// The accelerometer's driver: probe and set-up at power-up, four reads a frame, LOST after failures in a row.
#include "imu.h"

#include "hw_progmem.h"

#define PROBE_PAUSES 200  // 2 ms of 10 us pauses for one transaction: a 2-byte read takes 0.5 ms at 100 kHz

// One whole transaction at power-up; 1 when it ended with every byte acknowledged.
static uint8_t blocking(const Twi* twi, const uint8_t* data, uint8_t data_len, uint8_t* in, uint8_t read_len) {
  uint16_t waits = 0;
  while (!twi->start(SNAIL_FB_TWI_ADDRESS, data, data_len, read_len)) {
    if (++waits > PROBE_PAUSES) return 0;
    twi->pause();
  }
  for (waits = 0; waits <= PROBE_PAUSES; waits++) {
    uint8_t r = twi->poll(in);
    if (r == TWI_DONE) return 1;
    if (r != TWI_BUSY) return 0;
    twi->pause();
  }
  twi->reset();
  return 0;
}

void imu_probe(Imu* m, const Twi* twi) {
  m->twi = twi;
  m->state = SNAIL_IMU_NONE;
  m->fails = 0;
  m->slot = 0;
  m->inflight = 0;
  m->inflight_slot = 0;
  m->last = 0;
  for (uint8_t k = 0; k < SNAIL_FB_SAMPLES_PER_FRAME; k++) m->frame[k] = 0;
  m->samples = 0;
  if (!twi) return;
  uint8_t in[2] = {0, 0};
  uint8_t reg = IMU_REG_WHO_AM_I;
  if (!blocking(twi, &reg, 1, in, 1) || in[0] != SNAIL_FB_WHO_AM_I) return;
  // Awake on the X gyro's clock; 1 kHz / (1 + 4) = 200 Hz with the DLPF at 44 Hz; +-2 g.
  static const uint16_t setup[4] SNAIL_FLASH = {
      IMU_REG_PWR_MGMT_1 << 8 | 0x01, IMU_REG_SMPLRT_DIV << 8 | 4, IMU_REG_CONFIG << 8 | 3, IMU_REG_ACCEL_CONFIG << 8};
  for (uint8_t i = 0; i < 4; i++) {
    uint16_t w = snail_flash_u16(&setup[i]);
    uint8_t data[2] = {(uint8_t)(w >> 8), (uint8_t)w};
    if (!blocking(twi, data, 2, in, 0)) return;
  }
  m->state = SNAIL_IMU_OK;
}

static void failed(Imu* m) {
  if (++m->fails >= SNAIL_FB_LOST_AFTER) {
    m->state = SNAIL_IMU_LOST;
    m->inflight = 0;
    m->twi->reset();
  }
}

void imu_service(Imu* m, uint16_t now) {
  if (m->state != SNAIL_IMU_OK) return;
  if (m->inflight) {
    uint8_t in[2];
    uint8_t r = m->twi->poll(in);
    if (r == TWI_DONE) {
      int16_t a = (int16_t)(((uint16_t)in[0] << 8) | in[1]);  // big-endian, two's complement
      m->last = a;
      m->samples++;
      m->fails = 0;
      if (m->inflight == 1) m->frame[m->inflight_slot] = a;
      m->inflight = 0;
    } else if (r != TWI_BUSY) {
      m->inflight = 0;
      failed(m);
      if (m->state != SNAIL_IMU_OK) return;
    }
  }
  if (m->slot >= SNAIL_FB_SAMPLES_PER_FRAME || now < IMU_SLOT0_TICKS + m->slot * (uint16_t)IMU_SLOT_TICKS) return;
  if (m->inflight) {  // the read before never ended
    m->twi->reset();
    m->inflight = 0;
    failed(m);
    if (m->state != SNAIL_IMU_OK) return;
  }
  uint8_t slot = m->slot++;
  m->frame[slot] = m->last;
  uint8_t reg = IMU_REG_ACCEL_XOUT_H;
  if (m->twi->start(SNAIL_FB_TWI_ADDRESS, &reg, 1, 2)) {
    m->inflight = 1;
    m->inflight_slot = slot;
  } else {
    failed(m);
  }
}

uint8_t imu_take_frame(Imu* m, int16_t a[SNAIL_FB_SAMPLES_PER_FRAME]) {
  for (uint8_t k = 0; k < SNAIL_FB_SAMPLES_PER_FRAME; k++) a[k] = k < m->slot ? m->frame[k] : m->last;
  m->slot = 0;
  if (m->inflight) m->inflight = 2;  // it ends in the next frame: it counts, but is not that frame's
  return m->state == SNAIL_IMU_OK;
}
