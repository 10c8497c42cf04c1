// Bridges the emulated UART0 to a pseudo-terminal whose slave path a host opens like a port.
#ifndef PTY_BRIDGE_H
#define PTY_BRIDGE_H

#include <stddef.h>
#include <stdint.h>

#include "sim_avr.h"

#define PTY_QUEUE_BYTES 65536u

typedef struct byte_queue_t {
	uint8_t data[PTY_QUEUE_BYTES];
	uint32_t head, tail; /* free-running counters; head - tail bytes are queued */
} byte_queue_t;

typedef struct pty_bridge_t {
	avr_t *avr;
	int master_fd;
	int slave_fd;              /* kept open so the master never sees a hang-up */
	int opens_fd;              /* watch_opens: inotify on the slave's path (IN_OPEN), else -1 */
	int xon;                   /* the UART model has room in its receive fifo */
	struct avr_irq_t *uart_in; /* UART_IRQ_INPUT of UART0 */
	byte_queue_t to_uart;      /* read from the pty, not yet fed to the UART */
	byte_queue_t to_pty;       /* sent by the firmware, not yet written to the pty */
	uint64_t read_total;       /* bytes read from the pty master since the start */
	uint64_t written_total;    /* bytes written to the pty master since the start */
	uint64_t dropped;          /* firmware output lost because the host did not read */
	char slave_path[128];
} pty_bridge_t;

// Opens a raw pty, hooks UART0 (stdio dump and poll-sleep off); returns 0, or -1 with errno.
// watch_opens: also watch the slave's path for programs opening it (inotify sees every open, however
// soon it follows a close; a pty has no DTR line to watch).
int pty_bridge_open(pty_bridge_t *b, avr_t *avr, int watch_opens);

// watch_opens: 1 when a program has opened the slave since the last call, else 0. Bytes of the session
// before are dropped: queued both ways, and unread in the pty.
int pty_bridge_opened(pty_bridge_t *b);

// The MCU reset: its UART's receive fifo is empty again.
void pty_bridge_on_reset(void *bridge);

// Moves bytes both ways without blocking: pty -> queue -> UART (while XON), firmware -> pty.
void pty_bridge_service(pty_bridge_t *b);

// Blocks until read_total reaches total (or the input queue is full); 0 on success, -1 on timeout.
int pty_bridge_wait_read_total(pty_bridge_t *b, uint64_t total, int timeout_ms);

// Number of bytes waiting in the input queue (read from the pty, not yet given to the UART).
uint32_t pty_bridge_pending_input(const pty_bridge_t *b);

#endif
