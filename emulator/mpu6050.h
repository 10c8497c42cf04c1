// A virtual MPU-6050 (InvenSense PS-MPU-6000A rev 3.4) on the emulated TWI bus: the register map a driver
// sees (WHO_AM_I, PWR_MGMT_1 asleep after power-up, SMPLRT_DIV, CONFIG, ACCEL_CONFIG's range, the 14
// bytes from ACCEL_XOUT_H with the register pointer auto-incrementing and kept across a repeated START),
// and an acceleration the host sets (the IMU control line). It holds no physics: the host's model does.
#ifndef SNAIL_MPU6050_H
#define SNAIL_MPU6050_H

#include <stdint.h>

#include <simavr/sim_avr.h>

#define MPU6050_ADDR 0x68          /* 7-bit; 0x69 with AD0 high */
#define MPU6050_REG_SMPLRT_DIV 0x19
#define MPU6050_REG_CONFIG 0x1A
#define MPU6050_REG_GYRO_CONFIG 0x1B
#define MPU6050_REG_ACCEL_CONFIG 0x1C
#define MPU6050_REG_ACCEL_XOUT_H 0x3B
#define MPU6050_REG_TEMP_OUT_H 0x41
#define MPU6050_REG_GYRO_XOUT_H 0x43
#define MPU6050_REG_PWR_MGMT_1 0x6B
#define MPU6050_REG_WHO_AM_I 0x75
#define MPU6050_PWR_SLEEP 0x40
#define MPU6050_PWR_DEVICE_RESET 0x80

typedef struct mpu6050_t {
	struct avr_irq_t *irq;     /* TWI_IRQ_INPUT / TWI_IRQ_OUTPUT, connected to the AVR's TWI */
	uint8_t addr;              /* 7-bit address */
	uint8_t regs[128];
	uint8_t ptr;               /* the register pointer */
	int selected;              /* addressed since the last START: 0, or the 8-bit address byte */
	int bytes_in;              /* data bytes written since the address (the first sets the pointer) */
	double accel_g[3];         /* the host's acceleration along x, y, z in g */
	double temp_c;
	int answering;             /* 0: the part ignores its address (not acknowledged), as when unplugged */
	uint64_t transactions, bytes_read, bytes_written;
	struct avr_t *avr;
	int in_txn;                /* between a START that addressed the part and the STOP that ends it */
	uint64_t txn_start, txn_count, txn_cycles, txn_min, txn_max;   /* START to STOP, in CPU cycles */
} mpu6050_t;

// Attaches the part to the AVR's TWI; its registers as after power-up (asleep).
void mpu6050_init(avr_t *avr, mpu6050_t *p, uint8_t addr7);

// The acceleration the part measures from now on, in g (latched into the output registers while awake,
// saturated at the range's ends as the ADC is).
void mpu6050_set_accel(mpu6050_t *p, double x_g, double y_g, double z_g);

// on 0: the part stops answering (its address is not acknowledged: a master sees a NACK); on 1 it answers
// again, its registers as they were.
void mpu6050_set_answering(mpu6050_t *p, int on);

// The bus time of the transactions addressed to the part, START to STOP, in CPU cycles: count, min, mean, max.
void mpu6050_txn_stats(const mpu6050_t *p, uint64_t *count, uint64_t *min, double *mean, uint64_t *max);

// LSB per g at the range ACCEL_CONFIG selects (16384 at +-2 g, halving with each range).
unsigned mpu6050_lsb_per_g(const mpu6050_t *p);

#endif
