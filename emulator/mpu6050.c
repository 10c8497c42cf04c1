// The virtual MPU-6050: see mpu6050.h. Register values and behaviour from the register map (RM-MPU-6000A
// rev 4.2): every register 0x00 after power-up but PWR_MGMT_1 (0x40, asleep) and WHO_AM_I (0x68);
// sensor registers read-only and frozen while asleep; DEVICE_RESET restores the power-up values.
#include "mpu6050.h"

#include <math.h>
#include <string.h>

#include <simavr/avr_twi.h>

static int writable(uint8_t reg)
{
	return reg < MPU6050_REG_ACCEL_XOUT_H - 1 || (reg > 0x60 && reg != MPU6050_REG_WHO_AM_I);
}

static void put16(uint8_t *at, long v)
{
	if (v > 32767)
		v = 32767;
	if (v < -32768)
		v = -32768;
	uint16_t u = (uint16_t)(int16_t)v;
	at[0] = u >> 8;
	at[1] = u & 0xff;
}

unsigned mpu6050_lsb_per_g(const mpu6050_t *p)
{
	return 16384u >> ((p->regs[MPU6050_REG_ACCEL_CONFIG] >> 3) & 3);
}

// The output registers from the host's values, unless asleep (then they keep what they held).
static void latch(mpu6050_t *p)
{
	if (p->regs[MPU6050_REG_PWR_MGMT_1] & MPU6050_PWR_SLEEP)
		return;
	unsigned lsb = mpu6050_lsb_per_g(p);
	for (int i = 0; i < 3; i++)
		put16(&p->regs[MPU6050_REG_ACCEL_XOUT_H + 2 * i], lround(p->accel_g[i] * lsb));
	put16(&p->regs[MPU6050_REG_TEMP_OUT_H], lround((p->temp_c - 36.53) * 340.0));  /* the datasheet's formula */
	for (int i = 0; i < 3; i++)
		put16(&p->regs[MPU6050_REG_GYRO_XOUT_H + 2 * i], 0);   /* on a rail the body does not turn */
}

static void power_up(mpu6050_t *p)
{
	memset(p->regs, 0, sizeof(p->regs));
	p->regs[MPU6050_REG_PWR_MGMT_1] = MPU6050_PWR_SLEEP;
	p->regs[MPU6050_REG_WHO_AM_I] = MPU6050_ADDR;   /* 0x68 whatever AD0 says */
}

static void write_reg(mpu6050_t *p, uint8_t reg, uint8_t v)
{
	if (!writable(reg))
		return;
	if (reg == MPU6050_REG_PWR_MGMT_1 && (v & MPU6050_PWR_DEVICE_RESET)) {
		power_up(p);
		return;
	}
	p->regs[reg] = v;
	latch(p);
}

static void ack(mpu6050_t *p)
{
	avr_raise_irq(p->irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, p->selected, 1));
}

// One TWI event from the master (simavr's avr_twi_msg_irq_t in `value`).
static void on_twi(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	mpu6050_t *p = param;
	avr_twi_msg_irq_t m;
	m.u.v = value;

	if (m.u.twi.msg & TWI_COND_STOP) {
		p->selected = 0;
		if (p->in_txn) {
			uint64_t d = p->avr->cycle - p->txn_start;
			p->txn_count++;
			p->txn_cycles += d;
			if (!p->txn_min || d < p->txn_min)
				p->txn_min = d;
			if (d > p->txn_max)
				p->txn_max = d;
			p->in_txn = 0;
		}
	}
	if (m.u.twi.msg & TWI_COND_START) {
		/* a repeated START keeps the pointer: a driver writes it, then reads from there */
		p->selected = 0;
		p->bytes_in = 0;
		if ((m.u.twi.addr >> 1) == p->addr && p->answering) {
			p->selected = m.u.twi.addr;
			p->transactions++;
			if (!p->in_txn) {
				p->in_txn = 1;
				p->txn_start = p->avr->cycle;
			}
			ack(p);
		}
	}
	if (!p->selected)
		return;
	if (m.u.twi.msg & TWI_COND_WRITE) {
		ack(p);
		if (p->bytes_in++ == 0)
			p->ptr = m.u.twi.data & 0x7f;
		else
			write_reg(p, p->ptr++ & 0x7f, m.u.twi.data);
		p->ptr &= 0x7f;
		p->bytes_written++;
	}
	if (m.u.twi.msg & TWI_COND_READ) {
		uint8_t data = p->regs[p->ptr];
		p->ptr = (p->ptr + 1) & 0x7f;
		p->bytes_read++;
		avr_raise_irq(p->irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_READ, p->selected, data));
	}
}

static const char *irq_names[2] = {
	[TWI_IRQ_INPUT] = "8>mpu6050.out",
	[TWI_IRQ_OUTPUT] = "32<mpu6050.in",
};

void mpu6050_init(avr_t *avr, mpu6050_t *p, uint8_t addr7)
{
	memset(p, 0, sizeof(*p));
	p->addr = addr7;
	p->accel_g[2] = 1.0;   /* at rest on a level bench: 1 g up, until the host says otherwise */
	p->temp_c = 25.0;
	p->answering = 1;
	p->avr = avr;
	power_up(p);
	p->irq = avr_alloc_irq(&avr->irq_pool, 0, 2, irq_names);
	avr_irq_register_notify(p->irq + TWI_IRQ_OUTPUT, on_twi, p);
	avr_connect_irq(p->irq + TWI_IRQ_INPUT, avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
	avr_connect_irq(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), p->irq + TWI_IRQ_OUTPUT);
}

void mpu6050_set_accel(mpu6050_t *p, double x_g, double y_g, double z_g)
{
	p->accel_g[0] = x_g;
	p->accel_g[1] = y_g;
	p->accel_g[2] = z_g;
	latch(p);
}

void mpu6050_set_answering(mpu6050_t *p, int on)
{
	p->answering = on != 0;
	if (!p->answering)
		p->selected = 0;
}

void mpu6050_txn_stats(const mpu6050_t *p, uint64_t *count, uint64_t *min, double *mean, uint64_t *max)
{
	*count = p->txn_count;
	*min = p->txn_min;
	*max = p->txn_max;
	*mean = p->txn_count ? (double)p->txn_cycles / (double)p->txn_count : 0.0;
}
