// Servo pulse measurement: a frame opens at a rising edge on either channel and closes at the
// next rising edge at least half a frame later (or when the pulses stop).
#include "pin_timing.h"

#include <string.h>

#include "avr_ioport.h"
#include "sim_io.h"
#include "sim_irq.h"

typedef struct channel_hook_t {
	pin_timing_t *t;
	int ch;
} channel_hook_t;

static channel_hook_t hooks[PIN_TIMING_CHANNELS];

static void close_frame(pin_timing_t *t)
{
	if (t->open)
		t->sink(t->ctx, t->frame_start, t->high);
	t->open = 0;
	memset(t->high, 0, sizeof(t->high));
}

static void on_rise(pin_timing_t *t, int ch, uint64_t now)
{
	if (!t->open || now - t->frame_start >= t->frame_cycles / 2) {
		close_frame(t);
		t->open = 1;
		t->frame_start = now;
	}
	t->rise[ch] = now;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
	channel_hook_t *h = param;
	pin_timing_t *t = h->t;
	int level = value ? 1 : 0;
	uint64_t now = t->avr->cycle;
	(void)irq;

	if (level == t->level[h->ch])
		return;
	t->level[h->ch] = level;
	if (level)
		on_rise(t, h->ch, now);
	else if (t->open)
		t->high[h->ch] += (uint32_t)(now - t->rise[h->ch]);
}

void pin_timing_attach(pin_timing_t *t, avr_t *avr, frame_sink_t sink, void *ctx)
{
	memset(t, 0, sizeof(*t));
	t->avr = avr;
	t->sink = sink;
	t->ctx = ctx;
	t->frame_cycles = (uint64_t)avr->frequency / 1000000u * SNAIL_FRAME_US;
	for (int ch = 0; ch < PIN_TIMING_CHANNELS; ch++) {
		hooks[ch].t = t;
		hooks[ch].ch = ch;
		avr_irq_register_notify(
				avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN1 + ch),
				on_pin, &hooks[ch]);
	}
}

void pin_timing_poll(pin_timing_t *t)
{
	uint64_t quiet = t->frame_cycles + t->frame_cycles / 100u;
	if (t->open && !t->level[0] && !t->level[1] && t->avr->cycle - t->frame_start > quiet)
		close_frame(t);
}
