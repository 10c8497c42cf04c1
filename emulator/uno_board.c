// The UNO around the ATmega328P: optiboot, fuses and lock bits, power-on / external / watchdog resets,
// boot log.
#include "uno_board.h"

#include <string.h>

#include "avr_flash.h"
#include "avr_uart.h"
#include "sim_io.h"
#include "sim_irq.h"

#define MCUSR_ADDR 0x54u   /* data address of MCUSR */
#define MCUSR_PORF 0x01u
#define MCUSR_EXTRF 0x02u
#define UCSR0B_ADDR 0xC1u
#define UCSR0B_RXEN0 0x10u
#define UDR0_ADDR 0xC6u
#define SPMCSR_ADDR 0x57u
#define SPMCSR_SPMEN 0x01u
#define SPMCSR_PGERS 0x02u
#define SPMCSR_PGWRT 0x04u
#define LOCK_BLB01 0x04u   /* programmed (0): SPM may not write the application section */
#define LOCK_BLB11 0x10u   /* programmed (0): SPM may not write the boot section */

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

// The boot section's first byte, as BOOTSZ1:0 (high fuse bits 2:1) sizes it: 11 = 256 words, 10 = 512,
// 01 = 1024, 00 = 2048, at the end of the flash.
static uint32_t boot_start(const avr_t *avr)
{
	uint32_t words = 2048u >> ((avr->fuse[1] >> 1) & 3u);
	return avr->flashend + 1u - 2u * words;
}

// Whether the chip lets the SPM about to run do what SPMCSR asks. SPM works only when executed from
// the boot section (from the application section it has no effect), and a page erase or a page write
// only where the Boot Lock bits let SPM write: BLB11 guards the boot section, BLB01 the application
// section. simavr lets every SPM through. (BLB1 mode 3 also keeps LPM in the application section from
// reading the boot section; simavr's LPM has no hook, and snailfw never reads it.)
static int spm_allowed(const avr_t *avr)
{
	uint8_t spmcsr = avr->data[SPMCSR_ADDR];
	uint32_t start = boot_start(avr);
	if (!(spmcsr & SPMCSR_SPMEN))
		return 1;   /* no operation enabled: simavr's handler does nothing either */
	if (avr->pc < start)
		return 0;
	if (!(spmcsr & (SPMCSR_PGERS | SPMCSR_PGWRT)))
		return 1;   /* a page buffer fill, RWWSRE, BLBSET: no flash written */
	uint32_t z = (uint32_t)avr->data[R_ZL] | ((uint32_t)avr->data[R_ZH] << 8);
	return (avr->lockbits & (z >= start ? LOCK_BLB11 : LOCK_BLB01)) != 0;
}

// simavr's SPM handler, wrapped: a refused SPM changes no flash byte, ends the operation (SPMEN falls,
// so optiboot's busy wait ends as after a real erase or write) and, for a page write, empties the page
// buffer as a write does; optiboot goes on, and avrdude's verify finds the bytes that were not written.
static int on_spm(struct avr_io_t *io, uint32_t ctl, void *param)
{
	uno_board_t *u = board;
	avr_t *avr = u->avr;
	if (ctl != AVR_IOCTL_FLASH_SPM || spm_allowed(avr))
		return u->flash_ioctl(io, ctl, param);
	if (avr_regbit_get(avr, u->flash->pgwrt)) {
		for (int i = 0; i < u->flash->spm_pagesize / 2; i++) {
			u->flash->tmppage[i] = 0xFFFFu;
			u->flash->tmppage_used[i] = 0;
		}
	}
	avr_regbit_clear(avr, u->flash->selfprgen);
	u->spm_refused++;
	return 0;
}

static int hook_spm(uno_board_t *u)
{
	for (avr_io_t *io = u->avr->io_port; io; io = io->next) {
		if (io->kind && strcmp(io->kind, "flash") == 0 && io->ioctl) {
			u->flash = (avr_flash_t *)io;   /* its avr_io_t comes first */
			u->flash_ioctl = io->ioctl;
			io->ioctl = on_spm;
			return 0;
		}
	}
	fprintf(stderr, "snail-emu: simavr has no self-programming (SPM) module to guard\n");
	return -1;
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
	avr->lockbits = UNO_LOCK_BITS;
	if (boot_start(avr) != UNO_BOOT_START) {
		fprintf(stderr, "snail-emu: the UNO's fuses put the boot section at 0x%04x, not 0x%04x\n",
				boot_start(avr), UNO_BOOT_START);
		return -1;
	}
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
	if (hook_spm(u) != 0)
		return -1;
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

// CRC-32 (zlib's) of flash[from, to); *used: the length from `from` up to the last non-0xFF byte.
static uint32_t flash_crc32(const avr_t *avr, uint32_t from, uint32_t to, uint32_t *used)
{
	uint32_t crc = 0xFFFFFFFFu;
	*used = 0;
	for (uint32_t i = from; i < to; i++) {
		uint8_t v = avr->flash[i];
		if (v != 0xFF)
			*used = i + 1 - from;
		crc ^= v;
		for (int k = 0; k < 8; k++)
			crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
	}
	return ~crc;
}

void uno_board_app_flash(const avr_t *avr, uint32_t *crc32, uint32_t *used)
{
	*crc32 = flash_crc32(avr, 0, UNO_BOOT_START, used);
}

uint32_t uno_board_boot_flash(const avr_t *avr)
{
	uint32_t used;
	return flash_crc32(avr, UNO_BOOT_START, avr->flashend + 1u, &used);
}
