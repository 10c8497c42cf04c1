// Self-test of the harness's Timer1 fix and pulse measurement against emulator/selftest/.
#include "selftest_check.h"

#include <stdint.h>
#include <string.h>

#include "emu_run.h"
#include "pin_timing.h"
#include "selftest/sequence.h"

#define SELFTEST_FRAMES 100
#define SELFTEST_SKIP 2         /* the first frames play the values set before the timer ran */
#define SELFTEST_MAX_OFFSET 4   /* sequence frames the measured ones may lead or lag */
#define TOLERANCE_CYCLES 2u     /* edges are stamped between instructions */
#define CYCLES_PER_TICK 8u

typedef struct frame_log_t {
	int count;
	uint64_t start[SELFTEST_FRAMES];
	uint32_t high[SELFTEST_FRAMES][2];
} frame_log_t;

static void store_frame(void *ctx, uint64_t start_cycle, const uint32_t high_cycles[2])
{
	frame_log_t *log = ctx;
	if (log->count >= SELFTEST_FRAMES)
		return;
	log->start[log->count] = start_cycle;
	memcpy(log->high[log->count], high_cycles, sizeof(log->high[0]));
	log->count++;
}

static int near(uint64_t measured, uint64_t expected)
{
	uint64_t d = measured > expected ? measured - expected : expected - measured;
	return d <= TOLERANCE_CYCLES;
}

static int frame_matches(const frame_log_t *log, int j, int offset)
{
	for (uint8_t ch = 0; ch < 2; ch++) {
		uint32_t want = selftest_pulse_ticks(ch, (uint16_t)(j + offset)) * CYCLES_PER_TICK;
		if (!near(log->high[j][ch], want))
			return 0;
	}
	return 1;
}

static int check_log(const frame_log_t *log, FILE *out)
{
	const uint64_t period = (uint64_t)SNAIL_FRAME_US * EMU_CYCLES_PER_US;
	int offset;

	if (log->count < SELFTEST_FRAMES) {
		fprintf(out, "SELFTEST FAIL: %d servo frames measured, %d expected\n",
				log->count, SELFTEST_FRAMES);
		return 1;
	}
	for (offset = -SELFTEST_MAX_OFFSET; offset <= SELFTEST_MAX_OFFSET; offset++)
		if (frame_matches(log, SELFTEST_SKIP, offset))
			break;
	if (offset > SELFTEST_MAX_OFFSET) {
		fprintf(out, "SELFTEST FAIL: frame %d widths %u %u cycles match no sequence frame near it\n",
				SELFTEST_SKIP, log->high[SELFTEST_SKIP][0], log->high[SELFTEST_SKIP][1]);
		return 1;
	}
	for (int j = SELFTEST_SKIP; j < log->count; j++) {
		if (!frame_matches(log, j, offset)) {
			fprintf(out, "SELFTEST FAIL: frame %d widths %u %u cycles, expected %u %u "
					"(OCR updates are not reaching the pins)\n", j,
					log->high[j][0], log->high[j][1],
					selftest_pulse_ticks(0, (uint16_t)(j + offset)) * CYCLES_PER_TICK,
					selftest_pulse_ticks(1, (uint16_t)(j + offset)) * CYCLES_PER_TICK);
			return 1;
		}
		if (!near(log->start[j] - log->start[j - 1], period)) {
			fprintf(out, "SELFTEST FAIL: frame %d lasted %llu cycles, expected %llu\n", j - 1,
					(unsigned long long)(log->start[j] - log->start[j - 1]),
					(unsigned long long)period);
			return 1;
		}
	}
	fprintf(out, "SELFTEST PASS frames=%d offset=%d period_cycles=%llu\n", log->count - SELFTEST_SKIP,
			offset, (unsigned long long)period);
	return 0;
}

int selftest_run(avr_t *avr, FILE *out)
{
	static frame_log_t log;
	pin_timing_t timing;
	const uint64_t slice = 1000u * EMU_CYCLES_PER_US;
	const uint64_t end = (uint64_t)(SELFTEST_FRAMES + 5) * SNAIL_FRAME_US * EMU_CYCLES_PER_US;

	memset(&log, 0, sizeof(log));
	pin_timing_attach(&timing, avr, store_frame, &log);
	while (avr->cycle < end) {
		int state = emu_run_until(avr, avr->cycle + slice);
		pin_timing_poll(&timing);
		if (emu_state_is_final(state)) {
			fprintf(out, "SELFTEST FAIL: the firmware stopped (simavr state %d)\n", state);
			return 1;
		}
	}
	return check_log(&log, out);
}
