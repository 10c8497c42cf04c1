// The UNO around the ATmega328P: optiboot, fuses, power-on / external / watchdog resets, boot log.
#include "uno_board.h"

#include <string.h>

#include "avr_uart.h"
#include "sim_io.h"
#include "sim_irq.h"

#define MCUSR_ADDR 0x54u   /* data address of MCUSR */
#define MCUSR_PORF 0x01u
#define MCUSR_EXTRF 0x02u
#define UCSR0B_ADDR 0xC1u
#define UCSR0B_RXEN0 0x10u
#define UDR0_ADDR 0xC6u

static uno_board_t *board; /* simavr's reset and IO hooks carry no context */

static void log_line(uno_board_t *u, const char *what)
{
	fprintf(u->log, "RESET %llu %s\n", (unsigned long long)u->avr->cycle, what);
	fflush(u->log);
}

// Runs inside avr_reset(), after the IO registers were cleared and before the IO modules reset
// (the watchdog's sets WDRF there itself).
static void on_core_reset(avr_t *avr)
{
	uno_board_t *u = board;
	u->core_reset(avr);
	if (u->external) {
		avr->data[MCUSR_ADDR] |= MCUSR_EXTRF;
		u->external = 0;
		u->in_boot = 1;
		u->boot_read = u->boot_lost = 0;
		log_line(u, "external");
	} else {
		log_line(u, "watchdog");
	}
	if (u->on_reset)
		u->on_reset(u->on_reset_ctx);
}

static uint8_t on_udr_read(avr_t *avr, avr_io_addr_t addr, void *param)
{
	uno_board_t *u = param;
	uint8_t v = u->udr_read(avr, addr, u->udr_param);
	if (u->in_boot && avr->pc >= UNO_BOOT_START) {
		if (u->boot_read < UNO_BOOT_LOG_BYTES)
			u->boot_bytes[u->boot_read] = v;
		u->boot_read++;
	}
	return v;
}

static void on_uart_input(struct avr_irq_t *irq, uint32_t value, void *param)
{
	uno_board_t *u = param;
	(void)irq;
	(void)value;
	if (u->in_boot && (u->avr->cycle < u->hold_until || !(u->avr->data[UCSR0B_ADDR] & UCSR0B_RXEN0)))
		u->boot_lost++;
}

static int hex_byte(const char *p)
{
	unsigned v;
	return sscanf(p, "%2x", &v) == 1 ? (int)v : -1;
}

// Reads an Intel hex file into the boot section (data records; extended and start addresses ignored,
// as an ATmega328P has only 32 KB); 0, or -1 with a message.
static int load_hex(avr_t *avr, const char *path)
{
	FILE *f = fopen(path, "r");
	char line[600];
	int lineno = 0, done = 0;
	if (!f) {
		fprintf(stderr, "snail-emu: cannot read the bootloader %s\n", path);
		return -1;
	}
	while (!done && fgets(line, sizeof(line), f)) {
		lineno++;
		if (line[0] != ':')
			continue;
		int count = hex_byte(line + 1), hi = hex_byte(line + 3), lo = hex_byte(line + 5), type = hex_byte(line + 7);
		if (count < 0 || hi < 0 || lo < 0 || type < 0 || strlen(line) < 11u + 2u * (unsigned)count)
			break;
		unsigned sum = (unsigned)(count + hi + lo + type), address = (unsigned)(hi << 8 | lo);
		uint8_t data[256];
		for (int i = 0; i <= count; i++) {
			int v = hex_byte(line + 9 + 2 * i);
			if (v < 0)
				goto bad;
			sum += (unsigned)v;
			if (i < count)
				data[i] = (uint8_t)v;
		}
		if ((sum & 0xFFu) != 0)
			goto bad;
		if (type == 1)
			done = 1;
		if (type != 0)
			continue;
		if (address < UNO_BOOT_START || address + (unsigned)count > avr->flashend + 1) {
			fprintf(stderr, "snail-emu: %s does not fit the UNO's boot section: line %d writes 0x%04x-0x%04x, "
					"outside 0x7e00-0x7fff\n", path, lineno, address, address + (unsigned)count - 1);
			fclose(f);
			return -1;
		}
		memcpy(avr->flash + address, data, (size_t)count);
	}
	fclose(f);
	if (done)
		return 0;
	fprintf(stderr, "snail-emu: %s is not an Intel hex file (no end record)\n", path);
	return -1;
bad:
	fprintf(stderr, "snail-emu: %s: bad Intel hex record on line %d\n", path, lineno);
	fclose(f);
	return -1;
}

int uno_board_attach(uno_board_t *u, avr_t *avr, const char *bootloader_hex, uint32_t hold_us, FILE *log)
{
	memset(u, 0, sizeof(*u));
	u->avr = avr;
	u->log = log;
	u->hold_cycles = hold_us * (avr->frequency / 1000000u);
	if (load_hex(avr, bootloader_hex) != 0)
		return -1;
	avr->fuse[0] = UNO_FUSE_LOW;
	avr->fuse[1] = UNO_FUSE_HIGH;
	avr->fuse[2] = UNO_FUSE_EXT;
	avr->codeend = avr->flashend;
	avr->reset_pc = UNO_BOOT_START;   /* BOOTRST programmed */

	avr_io_addr_t io = AVR_DATA_TO_IO(UDR0_ADDR);
	u->udr_read = avr->io[io].r.c;
	u->udr_param = avr->io[io].r.param;
	if (!u->udr_read) {
		fprintf(stderr, "snail-emu: simavr has no UDR0 read handler to watch\n");
		return -1;
	}
	avr->io[io].r.c = on_udr_read;
	avr->io[io].r.param = u;
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT), on_uart_input, u);

	board = u;
	u->core_reset = avr->reset;
	avr_reset(avr);                   /* from the boot section, with the original hook */
	avr->reset = on_core_reset;
	avr->data[MCUSR_ADDR] = MCUSR_PORF;
	return 0;
}

void uno_board_report_power_on(uno_board_t *u)
{
	log_line(u, "power-on");
}

void uno_board_external_reset(uno_board_t *u)
{
	u->external = 1;
	u->halted = 0;
	avr_reset(u->avr);
	u->hold_until = u->avr->cycle + u->hold_cycles;
}

uint64_t uno_board_held_until(const uno_board_t *u)
{
	return u->halted ? UINT64_MAX : u->hold_until;
}

void uno_board_halt(uno_board_t *u)
{
	u->halted = 1;
	u->in_boot = 0;
	fprintf(u->log, "HALT %llu crashed\n", (unsigned long long)u->avr->cycle);
	fflush(u->log);
}

void uno_board_poll(uno_board_t *u)
{
	if (!u->in_boot || u->avr->pc >= UNO_BOOT_START || u->avr->cycle < u->hold_until)
		return;
	u->in_boot = 0;
	fprintf(u->log, "BOOT %llu %llu %llu", (unsigned long long)u->avr->cycle,
			(unsigned long long)u->boot_lost, (unsigned long long)u->boot_read);
	for (uint64_t i = 0; i < u->boot_read && i < UNO_BOOT_LOG_BYTES; i++)
		fprintf(u->log, " %02x", u->boot_bytes[i]);
	fputc('\n', u->log);
	fflush(u->log);
}

void uno_board_app_flash(const avr_t *avr, uint32_t *crc32, uint32_t *used)
{
	uint32_t crc = 0xFFFFFFFFu;
	*used = 0;
	for (uint32_t i = 0; i < UNO_BOOT_START; i++) {
		uint8_t v = avr->flash[i];
		if (v != 0xFF)
			*used = i + 1;
		crc ^= v;
		for (int k = 0; k < 8; k++)
			crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
	}
	*crc32 = ~crc;
}
