// snail-emu: runs a firmware ELF on an emulated Arduino UNO (ATmega328P, 16 MHz) with UART0 on a pty,
// servo pulse widths on D9/D10 reported per frame, and emulated time granted by the host.
//
// --uno: the whole board: optiboot in the boot section with the UNO's fuses and lock bits (reset starts
// it; SPM cannot write the boot section), and a reset each time a program opens the pty, as the DTR pulse resets an UNO (--no-reset-on-open: an UNO
// with its auto-reset cut); FIRMWARE.elf is then optional: without it the flash is empty (0xFF) until
// a program (avrdude) writes it through the bootloader.
//
// stdout (line protocol; simavr's own chatter goes to stderr):
//   PTY <slave path>                 first line: open it like a serial port
//   P <frame_start_cycle> <ch0_high_cycles> <ch1_high_cycles>   one line per servo frame
//   AT <cycle> <pty_bytes_written>   after RUN (once the granted time has run) or NOW
//   SAVED | BYE | ERR <text> | END <done|crashed> <cycle>
//   ISR <count> <min> <mean> <max>   --isr-stats: TIMER1_OVF_vect cycles, on STATS and at exit
//   FLASH <crc32> <used bytes>       on FLASH: CRC-32 (hex) of the flash below the boot section, and
//                                    the length up to its last programmed (non-0xFF) byte
//   BOOT_FLASH <crc32> <refused>     on BOOT_FLASH: CRC-32 (hex) of the boot section (0x7E00 on), and
//                                    the SPM erases and writes the UNO's lock bits refused (0 without --uno)
//   --uno, at any time:
//   RESET <cycle> power-on|external|watchdog   external: a program opened the pty (the DTR pulse)
//   HALT <cycle> crashed             the CPU crashed; it stays halted until the next external reset
//   BOOT <cycle> <lost> <read> <byte>...       the CPU left the boot section after an external reset:
//                                    bytes that reached the UART while it was held in reset or off,
//                                    bytes the bootloader read from UDR0, and the first 64 of those
//   STACK <max used> <free>          --stack-paint: stack high-water mark in bytes, same times
//   IMU <transactions> <read> <written> <awake>   --imu: the virtual MPU-6050's TWI traffic (transactions
//                                    addressed to it, data bytes read and written) and 1 if not asleep, same times
//   TWI <count> <min> <mean> <max>   --imu: the bus time of those transactions, START to STOP, in CPU cycles
// stdin (control):
//   RUN <us> [<pty_bytes_read> [<until_written>]]   stepped mode: emulate <us> more microseconds, first
//                                    waiting until the host's bytes (counted since start) have been read;
//                                    with <until_written>, stop early once the firmware has written that many
//                                    bytes in all and then a slice (1 ms) passed with no more: one command for
//                                    a whole reply, not one per 1 ms slice
//   NOW | SAVE_EEPROM | FLASH | BOOT_FLASH | QUIT (save EEPROM, exit) | CUT (exit at once: a power cut, no save)
//   STATS                            the ISR, STACK and IMU lines of the measurements on, then AT
//   IMU <x_g> <y_g> <z_g>            --imu: the acceleration the MPU-6050 measures from now on, in g
//   IMU_ANSWER 0|1                   --imu: 0 makes the MPU-6050 stop answering (its address NACKed, as if
//                                    unplugged), 1 makes it answer again
//
// --imu: a virtual MPU-6050 at 0x68 on the TWI (A4 SDA, A5 SCL), as a GY-521 on the robot's body (mpu6050.h).
#include <errno.h>
#include <math.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include "eeprom_image.h"
#include "emu_run.h"
#include "isr_stats.h"
#include "mpu6050.h"
#include "pin_timing.h"
#include "pty_bridge.h"
#include "selftest_check.h"
#include "stack_paint.h"
#include "uno_board.h"

#define SLICE_US 1000u
#define HOST_BYTES_TIMEOUT_MS 10000

enum time_mode { MODE_STEPPED, MODE_FREE, MODE_REALTIME };

typedef struct harness_t {
	avr_t *avr;
	enum time_mode mode;
	const char *eeprom_path;
	FILE *ctl;       /* the line protocol, on the original stdout */
	FILE *pulses;    /* where P lines go (ctl unless --pulses) */
	pty_bridge_t pty;
	pin_timing_t timing;
	int isr_on, stack_on;  /* --isr-stats, --stack-paint */
	isr_stats_t isr;
	stack_paint_t stack;
	int uno_on, reset_on_open;  /* --uno, and its reset when a program opens the pty */
	uno_board_t uno;
	int imu_on;       /* --imu */
	mpu6050_t imu;
	uint64_t granted; /* stepped mode: run until this cycle */
	uint64_t until_written; /* stepped mode: or until the pty has this many bytes from the firmware (0: no) */
	char line[256];
	size_t line_len;
	struct timespec wall_start;
} harness_t;

static harness_t h;

static void usage(void)
{
	fprintf(stderr,
		"usage: snail-emu [--stepped|--free|--realtime] [--eeprom FILE] [--pulses FILE] [--verbose]\n"
		"                 [--no-fix] [--isr-stats] [--stack-paint] [--imu] FIRMWARE.elf\n"
		"       snail-emu --uno [--bootloader OPTIBOOT.hex] [--no-reset-on-open] [--reset-hold-us US]\n"
		"                 [the options above] [FIRMWARE.elf]\n"
		"       snail-emu --self-test [--no-fix] SELFTEST.elf\n");
	exit(2);
}

// The default bootloader: optiboot_atmega328.hex in the folder of this program (where make builds it).
static const char *bootloader_beside_me(char *buf, size_t size)
{
	ssize_t n = readlink("/proc/self/exe", buf, size - sizeof(UNO_BOOTLOADER_HEX) - 1);
	if (n <= 0)
		return UNO_BOOTLOADER_HEX;
	buf[n] = '\0';
	char *slash = strrchr(buf, '/');
	strcpy(slash ? slash + 1 : buf, UNO_BOOTLOADER_HEX);
	return buf;
}

static void emit_frame(void *ctx, uint64_t start_cycle, const uint32_t high_cycles[2])
{
	harness_t *hh = ctx;
	fprintf(hh->pulses, "P %llu %u %u\n", (unsigned long long)start_cycle,
			high_cycles[0], high_cycles[1]);
}

static void save_eeprom(void)
{
	if (h.eeprom_path && eeprom_image_save(h.avr, h.eeprom_path) != 0)
		fprintf(stderr, "snail-emu: cannot save EEPROM image %s: %s\n", h.eeprom_path, strerror(errno));
}

static void report_stats(void)
{
	if (h.isr_on)
		isr_stats_report(&h.isr, h.ctl);
	if (h.stack_on)
		stack_paint_report(&h.stack, h.ctl);
	if (h.imu_on)
		fprintf(h.ctl, "IMU %llu %llu %llu %d\n", (unsigned long long)h.imu.transactions,
				(unsigned long long)h.imu.bytes_read, (unsigned long long)h.imu.bytes_written,
				!(h.imu.regs[MPU6050_REG_PWR_MGMT_1] & MPU6050_PWR_SLEEP));
	if (h.imu_on) {
		uint64_t n, lo, hi;
		double mean;
		mpu6050_txn_stats(&h.imu, &n, &lo, &mean, &hi);
		fprintf(h.ctl, "TWI %llu %llu %.1f %llu\n", (unsigned long long)n, (unsigned long long)lo, mean,
				(unsigned long long)hi);
	}
}

// Ends the process: measurements, then the farewell line (if any), then the EEPROM file (if save).
static void finish(int code, int save, const char *farewell)
{
	report_stats();
	if (farewell)
		fputs(farewell, h.ctl);
	if (save)
		save_eeprom();
	fflush(h.pulses);
	fflush(h.ctl);
	exit(code);
}

// A program opened the pty since the last look: with --uno, the DTR pulse resets the chip.
static void watch_peer(void)
{
	if (pty_bridge_opened(&h.pty) && h.uno_on)
		uno_board_external_reset(&h.uno);
}

static void report_time(void)
{
	pty_bridge_service(&h.pty);
	fflush(h.pulses);
	fprintf(h.ctl, "AT %llu %llu\n", (unsigned long long)h.avr->cycle,
			(unsigned long long)h.pty.written_total);
	fflush(h.ctl);
}

// The grant ends (its time ran out, or the bytes the host waits for were written): report the time.
static void grant_done(void)
{
	h.granted = h.avr->cycle;
	h.until_written = 0;
	report_time();
}

static void run_command(char *line)
{
	unsigned long long us = 0, host_bytes = 0, until_written = 0;
	int fields;

	if ((fields = sscanf(line, "RUN %llu %llu %llu", &us, &host_bytes, &until_written)) >= 1) {
		if (h.mode != MODE_STEPPED) {
			fprintf(h.ctl, "ERR RUN needs --stepped\n");
			fflush(h.ctl);
			return;
		}
		watch_peer();
		h.until_written = fields == 3 ? until_written : 0;
		if (fields >= 2 && pty_bridge_wait_read_total(&h.pty, host_bytes, HOST_BYTES_TIMEOUT_MS) != 0)
			fprintf(stderr, "snail-emu: host bytes did not arrive on the pty\n");
		if (h.granted < h.avr->cycle)
			h.granted = h.avr->cycle;
		h.granted += us * EMU_CYCLES_PER_US;
		if (h.granted <= h.avr->cycle)
			grant_done();
	} else if (strncmp(line, "IMU_ANSWER ", 11) == 0) {
		int on;
		char end;
		if (!h.imu_on) {
			fprintf(h.ctl, "ERR IMU_ANSWER needs --imu\n");
			fflush(h.ctl);
		} else if (sscanf(line, "IMU_ANSWER %d %c", &on, &end) != 1 || (on != 0 && on != 1)) {
			fprintf(h.ctl, "ERR IMU_ANSWER takes 0 or 1: %s\n", line);
			fflush(h.ctl);
		} else {
			mpu6050_set_answering(&h.imu, on);
		}
	} else if (strncmp(line, "IMU ", 4) == 0) {
		double g[3];
		char end;
		if (!h.imu_on) {
			fprintf(h.ctl, "ERR IMU needs --imu\n");
			fflush(h.ctl);
		} else if (sscanf(line, "IMU %lf %lf %lf %c", &g[0], &g[1], &g[2], &end) != 3
				|| !isfinite(g[0]) || !isfinite(g[1]) || !isfinite(g[2])) {
			fprintf(h.ctl, "ERR IMU takes three finite accelerations in g: %s\n", line);
			fflush(h.ctl);
		} else {
			mpu6050_set_accel(&h.imu, g[0], g[1], g[2]);
		}
	} else if (strcmp(line, "NOW") == 0) {
		report_time();
	} else if (strcmp(line, "FLASH") == 0) {
		uint32_t crc, used;
		uno_board_app_flash(h.avr, &crc, &used);
		fprintf(h.ctl, "FLASH %08x %u\n", crc, used);
		fflush(h.ctl);
	} else if (strcmp(line, "BOOT_FLASH") == 0) {
		fprintf(h.ctl, "BOOT_FLASH %08x %llu\n", uno_board_boot_flash(h.avr),
				(unsigned long long)(h.uno_on ? h.uno.spm_refused : 0));
		fflush(h.ctl);
	} else if (strcmp(line, "STATS") == 0) {
		report_stats();
		report_time();
	} else if (strcmp(line, "SAVE_EEPROM") == 0) {
		if (!h.eeprom_path)
			fprintf(h.ctl, "ERR no --eeprom file\n");
		else if (eeprom_image_save(h.avr, h.eeprom_path) != 0)
			fprintf(h.ctl, "ERR cannot save %s\n", h.eeprom_path);
		else
			fprintf(h.ctl, "SAVED\n");
		fflush(h.ctl);
	} else if (strcmp(line, "QUIT") == 0) {
		finish(0, 1, "BYE\n");
	} else if (strcmp(line, "CUT") == 0) {
		finish(0, 0, NULL);
	} else if (line[0] != '\0') {
		fprintf(h.ctl, "ERR unknown command: %s\n", line);
		fflush(h.ctl);
	}
}

// Reads what stdin has and runs every complete line; stdin EOF ends the run like QUIT.
static void read_control(void)
{
	char buf[256];
	ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));
	if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN))
		finish(0, 1, NULL);
	for (ssize_t i = 0; i < n; i++) {
		if (buf[i] == '\n') {
			h.line[h.line_len] = '\0';
			h.line_len = 0;
			run_command(h.line);
		} else if (h.line_len + 1 < sizeof(h.line)) {
			h.line[h.line_len++] = buf[i];
		}
	}
}

// Waits up to timeout_ms for the host (control or pty bytes) and serves what arrived.
static void wait_host(int timeout_ms)
{
	struct pollfd fds[3] = {
		{ .fd = STDIN_FILENO, .events = POLLIN },
		{ .fd = h.pty.master_fd, .events = POLLIN },
		{ .fd = h.pty.opens_fd, .events = POLLIN },  /* -1 (ignored) unless the pty's opens reset */
	};
	int ready = poll(fds, 3, timeout_ms);
	watch_peer();
	if (ready <= 0)
		return;
	if (fds[1].revents & POLLIN)
		pty_bridge_service(&h.pty);
	if (fds[0].revents & (POLLIN | POLLHUP | POLLERR))
		read_control();
}

static int64_t realtime_lead_us(void)
{
	struct timespec now;
	clock_gettime(CLOCK_MONOTONIC, &now);
	int64_t wall_us = (int64_t)(now.tv_sec - h.wall_start.tv_sec) * 1000000
			+ (now.tv_nsec - h.wall_start.tv_nsec) / 1000;
	return (int64_t)(h.avr->cycle / EMU_CYCLES_PER_US) - wall_us;
}

static void run_slice(uint64_t end_cycle)
{
	watch_peer();
	if (h.uno_on && h.avr->cycle < uno_board_held_until(&h.uno)) {
		/* held in reset: time passes, the CPU does not run, bytes reaching the UART are lost */
		uint64_t held = uno_board_held_until(&h.uno);
		h.avr->cycle = end_cycle < held ? end_cycle : held;
		pty_bridge_service(&h.pty);
		pin_timing_poll(&h.timing);
		return;
	}
	int state = emu_run_until(h.avr, end_cycle);
	pin_timing_poll(&h.timing);
	pty_bridge_service(&h.pty);
	if (h.uno_on)
		uno_board_poll(&h.uno);
	if (h.uno_on && emu_state_is_final(state)) {
		uno_board_halt(&h.uno);
		return;
	}
	if (emu_state_is_final(state)) {
		char end[64];
		snprintf(end, sizeof(end), "END %s %llu\n", state == cpu_Done ? "done" : "crashed",
				(unsigned long long)h.avr->cycle);
		finish(3, 1, end);
	}
}

static void main_loop(void)
{
	const uint64_t slice = (uint64_t)SLICE_US * EMU_CYCLES_PER_US;
	for (;;) {
		if (h.mode == MODE_STEPPED) {
			if (h.avr->cycle < h.granted) {
				uint64_t end = h.avr->cycle + slice, before = h.pty.written_total;
				run_slice(end < h.granted ? end : h.granted);
				int reply_done = h.until_written && h.pty.written_total >= h.until_written &&
						h.pty.written_total == before;   /* the bytes came, then a quiet slice */
				if (h.avr->cycle >= h.granted || reply_done)
					grant_done();
			} else {
				wait_host(-1);
			}
			continue;
		}
		run_slice(h.avr->cycle + slice);
		if (h.mode == MODE_REALTIME) {
			int64_t lead = realtime_lead_us();
			wait_host(lead > 1000 ? (int)(lead / 1000) : 0);
		} else {
			wait_host(0);
		}
	}
}

int main(int argc, char **argv)
{
	static const struct option options[] = {
		{ "stepped", no_argument, NULL, 's' },
		{ "free", no_argument, NULL, 'f' },
		{ "realtime", no_argument, NULL, 'r' },
		{ "eeprom", required_argument, NULL, 'e' },
		{ "pulses", required_argument, NULL, 'p' },
		{ "no-fix", no_argument, NULL, 'n' },
		{ "self-test", no_argument, NULL, 't' },
		{ "verbose", no_argument, NULL, 'v' },
		{ "isr-stats", no_argument, NULL, 'i' },
		{ "stack-paint", no_argument, NULL, 'k' },
		{ "uno", no_argument, NULL, 'u' },
		{ "bootloader", required_argument, NULL, 'b' },
		{ "no-reset-on-open", no_argument, NULL, 'o' },
		{ "reset-hold-us", required_argument, NULL, 'h' },
		{ "imu", no_argument, NULL, 'm' },
		{ NULL, 0, NULL, 0 },
	};
	static char beside[4096];
	const char *pulses_path = NULL, *bootloader = NULL, *elf = NULL;
	int fix = 1, self_test = 0, verbose = 0, no_reset_on_open = 0, opt;
	unsigned long hold_us = UNO_RESET_HOLD_US;
	char *end;

	prctl(PR_SET_PDEATHSIG, SIGKILL);
	if (getppid() == 1)
		return 1;
	signal(SIGPIPE, SIG_IGN);
	h.mode = MODE_STEPPED;
	while ((opt = getopt_long(argc, argv, "", options, NULL)) != -1) {
		switch (opt) {
		case 's': h.mode = MODE_STEPPED; break;
		case 'f': h.mode = MODE_FREE; break;
		case 'r': h.mode = MODE_REALTIME; break;
		case 'e': h.eeprom_path = optarg; break;
		case 'p': pulses_path = optarg; break;
		case 'n': fix = 0; break;
		case 't': self_test = 1; break;
		case 'v': verbose = 1; break;
		case 'i': h.isr_on = 1; break;
		case 'k': h.stack_on = 1; break;
		case 'u': h.uno_on = 1; break;
		case 'm': h.imu_on = 1; break;
		case 'b': bootloader = optarg; break;
		case 'o': no_reset_on_open = 1; break;
		case 'h':
			hold_us = strtoul(optarg, &end, 10);
			if (*optarg == '\0' || *end != '\0' || hold_us > 10000000ul)
				usage();
			break;
		default: usage();
		}
	}
	if (optind == argc - 1)
		elf = argv[optind];
	else if (!(h.uno_on && optind == argc && !self_test && !h.stack_on))
		usage();
	h.reset_on_open = h.uno_on && !no_reset_on_open;

	/* keep the original stdout for the line protocol; anything else printing goes to stderr */
	h.ctl = fdopen(dup(STDOUT_FILENO), "w");
	dup2(STDERR_FILENO, STDOUT_FILENO);
	h.pulses = pulses_path ? fopen(pulses_path, "w") : h.ctl;
	if (!h.ctl || !h.pulses) {
		fprintf(stderr, "snail-emu: cannot open output: %s\n", strerror(errno));
		return 2;
	}

	h.avr = emu_load(elf, fix, verbose);
	if (!h.avr)
		return 2;
	if (self_test)
		return selftest_run(h.avr, h.ctl) == 0 ? 0 : 1;
	if (h.uno_on && !bootloader)
		bootloader = bootloader_beside_me(beside, sizeof(beside));
	if (h.uno_on && uno_board_attach(&h.uno, h.avr, bootloader, (uint32_t)hold_us, h.ctl) != 0)
		return 2;
	if (h.stack_on && stack_paint_apply(&h.stack, h.avr, elf) != 0)
		return 2;
	if (h.isr_on && isr_stats_attach(&h.isr, h.avr, ISR_TIMER1_OVF_VECTOR) != 0) {
		fprintf(stderr, "snail-emu: the MCU has no interrupt vector %u to time\n", ISR_TIMER1_OVF_VECTOR);
		return 2;
	}

	if (h.imu_on)
		mpu6050_init(h.avr, &h.imu, MPU6050_ADDR);
	if (h.eeprom_path && eeprom_image_load(h.avr, h.eeprom_path) < 0) {
		fprintf(stderr, "snail-emu: cannot read EEPROM image %s: %s\n", h.eeprom_path, strerror(errno));
		return 2;
	}
	if (pty_bridge_open(&h.pty, h.avr, h.reset_on_open) != 0) {
		fprintf(stderr, "snail-emu: cannot open a pty: %s\n", strerror(errno));
		return 2;
	}
	h.uno.on_reset = pty_bridge_on_reset;
	h.uno.on_reset_ctx = &h.pty;
	pin_timing_attach(&h.timing, h.avr, emit_frame, &h);
	fprintf(h.ctl, "PTY %s\n", h.pty.slave_path);
	fflush(h.ctl);
	if (h.uno_on)
		uno_board_report_power_on(&h.uno);
	clock_gettime(CLOCK_MONOTONIC, &h.wall_start);
	main_loop();
	return 0;
}
