// A client of snail-emu's virtual MPU-6050 (--imu) through the Arduino core's own TWI driver, the Wire
// library Debian's arduino-core-avr ships (interrupt-driven, repeated START, as MPU-6050 drivers use it):
// the part is held to a master this project did not write. It prints, at 115200 baud:
//   WHO <hex>  PWR <hex>            WHO_AM_I and PWR_MGMT_1 as found at power-up
//   ASLEEP <ax> <ay> <az>           the accelerometer's registers before waking it (frozen: all 0)
//   CFG <hex>                       ACCEL_CONFIG read back after selecting +-4 g
//   A <ax> <ay> <az> <temp> <gx> <gy> <gz>   one burst read of the 14 bytes from ACCEL_XOUT_H, every 5 ms
#include <Wire.h>

static const uint8_t MPU = 0x68;

static void point_at(uint8_t reg)
{
	Wire.beginTransmission(MPU);
	Wire.write(reg);
	Wire.endTransmission(false);   // a repeated START follows: the part keeps its pointer
}

static uint8_t read_reg(uint8_t reg)
{
	point_at(reg);
	Wire.requestFrom(MPU, (uint8_t)1, (uint8_t)true);
	return Wire.read();
}

static void write_reg(uint8_t reg, uint8_t value)
{
	Wire.beginTransmission(MPU);
	Wire.write(reg);
	Wire.write(value);
	Wire.endTransmission(true);
}

static void burst(int16_t *v, uint8_t n)
{
	point_at(0x3B);
	Wire.requestFrom(MPU, (uint8_t)(2 * n), (uint8_t)true);
	for (uint8_t i = 0; i < n; i++) {
		uint8_t hi = Wire.read();
		v[i] = (int16_t)((hi << 8) | Wire.read());
	}
}

void setup()
{
	Serial.begin(115200);
	Wire.begin();
	Serial.print("WHO ");
	Serial.println(read_reg(0x75), HEX);
	Serial.print("PWR ");
	Serial.println(read_reg(0x6B), HEX);
	int16_t v[3];
	burst(v, 3);
	Serial.print("ASLEEP");
	for (uint8_t i = 0; i < 3; i++) {
		Serial.print(' ');
		Serial.print(v[i]);
	}
	Serial.println();
	write_reg(0x6B, 0x00);   // wake
	write_reg(0x1C, 0x08);   // AFS_SEL = 1: +-4 g, 8192 LSB/g
	Serial.print("CFG ");
	Serial.println(read_reg(0x1C), HEX);
}

void loop()
{
	int16_t v[7];
	burst(v, 7);
	Serial.print('A');
	for (uint8_t i = 0; i < 7; i++) {
		Serial.print(' ');
		Serial.print(v[i]);
	}
	Serial.println();
	delay(5);
}
