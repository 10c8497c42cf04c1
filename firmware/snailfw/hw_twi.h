// The ATmega328P's TWI (I2C) master, A4 SDA and A5 SCL, at 100 kHz: one register transaction at a time,
// interrupt-driven, so the main loop only starts it and later asks how it ended (never waits on the bus).
#ifndef SNAILFW_HW_TWI_H
#define SNAILFW_HW_TWI_H

#include <stdint.h>

#include "imu.h"

// Enables the TWI at 100 kHz (TWBR 72, prescaler 1) with the pins' internal pull-ups; nothing on the bus yet.
void twi_init(void);

// The TWI as the accelerometer's driver sees it (imu.h): start, poll, reset, pause.
extern const Twi twi_hw;

#endif  // SNAILFW_HW_TWI_H
