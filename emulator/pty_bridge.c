// Pseudo-terminal bridge for UART0: pty master <-> byte queues <-> simavr UART IRQs.
#include "pty_bridge.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <string.h>
#include <sys/inotify.h>
#include <termios.h>
#include <unistd.h>

#include "avr_uart.h"
#include "sim_io.h"
#include "sim_irq.h"

static uint32_t queue_used(const byte_queue_t *q) { return q->head - q->tail; }
static uint32_t queue_room(const byte_queue_t *q) { return PTY_QUEUE_BYTES - queue_used(q); }

static void queue_push(byte_queue_t *q, uint8_t v)
{
	q->data[q->head % PTY_QUEUE_BYTES] = v;
	q->head++;
}

static uint8_t queue_pop(byte_queue_t *q)
{
	uint8_t v = q->data[q->tail % PTY_QUEUE_BYTES];
	q->tail++;
	return v;
}

static void on_uart_output(struct avr_irq_t *irq, uint32_t value, void *param)
{
	pty_bridge_t *b = param;
	(void)irq;
	if (queue_room(&b->to_pty) == 0) {
		b->dropped++;
		return;
	}
	queue_push(&b->to_pty, (uint8_t)value);
}

static void feed_uart(pty_bridge_t *b)
{
	while (b->xon && queue_used(&b->to_uart) > 0)
		avr_raise_irq(b->uart_in, queue_pop(&b->to_uart));
}

// The UART has room again: refill it at once, so the line never idles while bytes wait.
static void on_uart_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
	pty_bridge_t *b = param;
	(void)irq;
	(void)value;
	b->xon = 1;
	feed_uart(b);
}

static void on_uart_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
	pty_bridge_t *b = param;
	(void)irq;
	if (value)
		b->xon = 0;
}

int pty_bridge_open(pty_bridge_t *b, avr_t *avr, int watch_opens)
{
	struct termios tio;
	uint32_t flags = 0;

	memset(b, 0, sizeof(*b));
	b->avr = avr;
	if (openpty(&b->master_fd, &b->slave_fd, b->slave_path, NULL, NULL) < 0)
		return -1;
	if (tcgetattr(b->slave_fd, &tio) == 0) {
		cfmakeraw(&tio);
		tcsetattr(b->slave_fd, TCSANOW, &tio);
	}
	fcntl(b->master_fd, F_SETFL, fcntl(b->master_fd, F_GETFL) | O_NONBLOCK);
	b->opens_fd = -1;
	if (watch_opens) {
		b->opens_fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
		if (b->opens_fd < 0 || inotify_add_watch(b->opens_fd, b->slave_path, IN_OPEN) < 0)
			return -1;
	}

	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	b->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
			on_uart_output, b);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
			on_uart_xon, b);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
			on_uart_xoff, b);
	return 0;
}

static void read_master(pty_bridge_t *b)
{
	uint8_t buf[4096];
	for (;;) {
		uint32_t room = queue_room(&b->to_uart);
		if (room == 0)
			return;
		ssize_t n = read(b->master_fd, buf, room < sizeof(buf) ? room : sizeof(buf));
		if (n <= 0)
			return;
		for (ssize_t i = 0; i < n; i++)
			queue_push(&b->to_uart, buf[i]);
		b->read_total += (uint64_t)n;
	}
}

static void write_master(pty_bridge_t *b)
{
	uint8_t buf[4096];
	while (queue_used(&b->to_pty) > 0) {
		uint32_t n = 0;
		uint32_t tail = b->to_pty.tail;
		while (n < sizeof(buf) && tail + n != b->to_pty.head) {
			buf[n] = b->to_pty.data[(tail + n) % PTY_QUEUE_BYTES];
			n++;
		}
		ssize_t w = write(b->master_fd, buf, n);
		if (w <= 0)
			return;
		b->to_pty.tail += (uint32_t)w;
		b->written_total += (uint64_t)w;
	}
}

void pty_bridge_service(pty_bridge_t *b)
{
	read_master(b);
	feed_uart(b);
	write_master(b);
}

int pty_bridge_opened(pty_bridge_t *b)
{
	char events[4096] __attribute__((aligned(__alignof__(struct inotify_event))));
	int opened = 0;
	if (b->opens_fd < 0)
		return 0;
	while (read(b->opens_fd, events, sizeof(events)) > 0)
		opened = 1;
	if (!opened)
		return 0;
	tcflush(b->slave_fd, TCIFLUSH);
	b->to_uart.tail = b->to_uart.head;
	b->to_pty.tail = b->to_pty.head;
	return 1;
}

void pty_bridge_on_reset(void *bridge)
{
	pty_bridge_t *b = bridge;
	b->xon = 1;
}

int pty_bridge_wait_read_total(pty_bridge_t *b, uint64_t total, int timeout_ms)
{
	int waited_ms = 0;
	read_master(b);
	while (b->read_total < total && queue_room(&b->to_uart) > 0) {
		struct pollfd p = { .fd = b->master_fd, .events = POLLIN };
		if (waited_ms >= timeout_ms)
			return -1;
		if (poll(&p, 1, 10) < 0 && errno != EINTR)
			return -1;
		waited_ms += 10;
		read_master(b);
	}
	feed_uart(b);
	return 0;
}

uint32_t pty_bridge_pending_input(const pty_bridge_t *b)
{
	return queue_used(&b->to_uart);
}
