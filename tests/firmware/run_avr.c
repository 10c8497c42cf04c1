/* Runs an AVR test ELF in simavr for at most a number of simulated cycles, unthrottled, its USART0
 * output on stdout: the bound is the emulated time, so a slow or loaded machine takes longer but never
 * fails a test that would pass on an idle one.
 * Usage: run_avr MAX_CYCLES FILE.elf
 * Exit: 0 when the ELF ended (cli + sleep), 3 when it crashed, 4 when it used up MAX_CYCLES (a hang);
 * the last line on stderr says which, and the cycles it ran. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>

#define CPU_HZ 16000000

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long)
{
	(void)avr;
	(void)how_long;
}

static void uart_byte(struct avr_irq_t *irq, uint32_t value, void *param)
{
	(void)irq;
	(void)param;
	putchar((int)(value & 0xFF));
}

int main(int argc, char **argv)
{
	char *end;
	unsigned long long max_cycles = argc == 3 ? strtoull(argv[1], &end, 10) : 0;
	if (argc != 3 || *end != '\0' || max_cycles == 0) {
		fprintf(stderr, "usage: %s MAX_CYCLES FILE.elf\n", argv[0]);
		return 2;
	}
	elf_firmware_t fw;
	memset(&fw, 0, sizeof fw);
	if (elf_read_firmware(argv[2], &fw) != 0) {
		fprintf(stderr, "run_avr: cannot read %s\n", argv[2]);
		return 2;
	}
	avr_t *avr = avr_make_mcu_by_name("atmega328p");
	if (!avr)
		return 2;
	avr_init(avr);
	avr_load_firmware(avr, &fw);
	avr->frequency = CPU_HZ;
	avr->sleep = no_sleep; /* emulated time only: never wait for the wall clock */
	avr->log = LOG_ERROR;
	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
	flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP); /* the bytes come here, raw */
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_byte, NULL);
	int state = avr->state;
	while (avr->cycle < max_cycles) {
		state = avr_run(avr);
		if (state == cpu_Done || state == cpu_Crashed)
			break;
	}
	fflush(stdout);
	const char *how = state == cpu_Done ? "ended" : state == cpu_Crashed ? "crashed" : "ran out of cycles";
	const char *name = strrchr(argv[2], '/') ? strrchr(argv[2], '/') + 1 : argv[2];
	fprintf(stderr, "run_avr: %s %s after %llu cycles (%.2f s emulated)\n", name, how,
		(unsigned long long)avr->cycle, (double)avr->cycle / CPU_HZ);
	return state == cpu_Done ? 0 : state == cpu_Crashed ? 3 : 4;
}
