// simavr 1.6 watchdog: apply a prescaler change at once (see watchdog_fix.h).
#include "watchdog_fix.h"

#include "avr_watchdog.h"
#include "sim_io.h"

#define WDTCSR_ADDR 0x60u
#define WDTCSR_WDP_MASK 0x27u /* WDP3 (bit 5), WDP2..0 */
#define WDTCSR_WDE 0x08u
#define WDTCSR_WDIE 0x40u

static avr_io_write_t simavr_write;
static void *simavr_param;

static void on_wdtcsr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	(void)param;
	uint8_t before = avr->data[WDTCSR_ADDR];
	simavr_write(avr, addr, v, simavr_param);
	uint8_t after = avr->data[WDTCSR_ADDR];
	if ((before ^ after) & WDTCSR_WDP_MASK && after & (WDTCSR_WDE | WDTCSR_WDIE))
		avr_ioctl(avr, AVR_IOCTL_WATCHDOG_RESET, 0);
}

int watchdog_fix_prescaler(avr_t *avr)
{
	avr_io_addr_t io = AVR_DATA_TO_IO(WDTCSR_ADDR);
	if (!avr->io[io].w.c)
		return -1;
	simavr_write = avr->io[io].w.c;
	simavr_param = avr->io[io].w.param;
	avr->io[io].w.c = on_wdtcsr_write;
	return 0;
}
