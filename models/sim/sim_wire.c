/* SPDX-License-Identifier: MIT */
/* The line's time: bytes at the baud's byte time, half duplex; see sim.h. */
#include "sim.h"

/* A byte on the line: start bit, 8 data bits, stop bit. */
#define BITS_PER_BYTE 10

void sim_wire_init(struct sim_wire *w, uint32_t baud, bool pacing, uint32_t latency_timer_ms)
{
	w->byte_ns = pacing && baud ? (int64_t)BITS_PER_BYTE * 1000000000 / baud : 0;
	w->latency_ns = (int64_t)latency_timer_ms * 1000000;
	w->busy_until_ns = 0;
	w->timer_ns = 0;
}

int64_t sim_wire_receive(struct sim_wire *w, int64_t now_ns, size_t n)
{
	int64_t start = now_ns > w->busy_until_ns ? now_ns : w->busy_until_ns;

	w->busy_until_ns = start + (int64_t)n * w->byte_ns;
	return w->busy_until_ns;
}

int64_t sim_wire_reply(struct sim_wire *w, int64_t end_ns, int64_t delay_ns, size_t len)
{
	int64_t start = end_ns + delay_ns;

	if (start < w->busy_until_ns)
		start = w->busy_until_ns;
	w->busy_until_ns = start + (int64_t)len * w->byte_ns;
	return w->busy_until_ns;
}

void sim_wire_usb(struct sim_wire *w, const int64_t *arrive_ns, int64_t *deliver_ns, size_t n)
{
	int64_t l = w->latency_ns;
	size_t first = 0, held = 0;

	for (size_t i = 0; i < n; i++) {
		int64_t a = arrive_ns[i];

		if (l <= 0) {
			deliver_ns[i] = a;
			continue;
		}
		/* A timeout at or before this byte goes first: what is held
		 * goes with it; idle timeouts send status bytes only. */
		if (held && w->timer_ns + l <= a) {
			w->timer_ns += l;
			for (size_t j = first; j < i; j++)
				deliver_ns[j] = w->timer_ns;
			held = 0;
		}
		if (!held && w->timer_ns + l <= a)
			w->timer_ns += (a - w->timer_ns) / l * l;
		if (!held++)
			first = i;
		if (held == SIM_WIRE_USB_DATA) {
			for (size_t j = first; j <= i; j++)
				deliver_ns[j] = a;
			w->timer_ns = a;
			held = 0;
		}
	}
	/* The rest goes at the next timeout: nothing else arrives before it
	 * (the next instruction is served after these are delivered). */
	if (held) {
		w->timer_ns += l;
		for (size_t j = first; j < n; j++)
			deliver_ns[j] = w->timer_ns;
	}
}
