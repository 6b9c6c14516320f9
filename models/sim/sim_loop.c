/* SPDX-License-Identifier: MIT */
/*
 * aalr-sim's threads: the plant step at 1 ms on absolute deadlines, the bus
 * (the pty, with the wire's time), and the main loop (the command FIFO and
 * the sensor files). One mutex serialises the plant; nobody holds it across
 * a sleep or a file write.
 */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_time.h"
#include "aalr_tty.h"
#include "sim_app.h"

#define STEP_NS 1000000
/* Behind by more steps than this, the plant gives the time up rather than
 * running a burst (a stalled machine must not see the arms jump). */
#define MAX_CATCHUP_STEPS 5
#define MAX_REPLIES 32
#define REPLY_BYTES 8192
#define BUS_POLL_MS 20
#define MAIN_POLL_MS 50
#define CMD_LINE_MAX 256

static void sleep_until(int64_t t_ns)
{
	struct timespec ts = {.tv_sec = t_ns / 1000000000, .tv_nsec = t_ns % 1000000000};

	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
		;
}

static bool stopping(struct sim_app *a)
{
	return atomic_load_explicit(&a->stop, memory_order_relaxed);
}

/* One plant step: the heater files (outside the lock: file I/O), the
 * plant, the truth. Returns the step's wall time, ns. */
static int64_t plant_step(struct sim_app *a)
{
	bool on[SIM_MAX_ZONES] = {false}, alive[SIM_MAX_ZONES] = {false};
	struct sim_truth t;
	int64_t t0 = aalr_mono_ns(), dt;

	for (unsigned z = 0; z < a->cfg.n_zones; z++)
		(void)sim_heater_poll(&a->heat[z], a->cfg.zone[z].value_file, &on[z], &alive[z]);
	pthread_mutex_lock(&a->lock);
	sim_plant_step(a->plant, on, alive);
	sim_plant_truth(a->plant, &t);
	pthread_mutex_unlock(&a->lock);
	t.pid = (uint32_t)getpid();
	for (unsigned z = 0; z < a->cfg.n_zones; z++)
		t.zone[z].bad_values = a->heat[z].bad_values;
	aalr_status_write(&a->truth, &t);
	dt = aalr_mono_ns() - t0;
	a->hist[dt / 1000 < SIM_APP_HIST_US ? dt / 1000 : SIM_APP_HIST_US]++;
	return dt;
}

void *sim_app__step_thread(void *arg)
{
	struct sim_app *a = arg;
	int64_t next = aalr_mono_ns();

	while (!stopping(a)) {
		int64_t behind, owed, worst = 0;
		uint64_t late = 0, skipped = 0;

		next += STEP_NS;
		sleep_until(next);
		behind = aalr_mono_ns() - next;
		owed = 1 + (behind > 0 ? behind / STEP_NS : 0);
		if (owed > 1)
			late = 1;
		if (owed > MAX_CATCHUP_STEPS) {
			skipped = (uint64_t)(owed - MAX_CATCHUP_STEPS);
			owed = MAX_CATCHUP_STEPS;
		}
		/* The deadline of the last step run: catching up, or jumping
		 * over the time given up. */
		next += (owed - 1 + (int64_t)skipped) * STEP_NS;
		for (int64_t k = 0; k < owed; k++) {
			int64_t dt = plant_step(a);

			worst = dt > worst ? dt : worst;
		}
		a->late += late;
		a->skipped += skipped;
		pthread_mutex_lock(&a->lock);
		sim_plant_note_timing(a->plant, late, skipped, (uint64_t)worst);
		pthread_mutex_unlock(&a->lock);
		atomic_fetch_add_explicit(&a->steps_run, (uint64_t)owed, memory_order_release);
	}
	return NULL;
}

/* What goes to the host, in pieces as the adapter sends them (a reply may
 * be split by a full USB packet; several share a timeout). */
#define MAX_PIECES (REPLY_BYTES / SIM_WIRE_USB_DATA + 2 * MAX_REPLIES)

struct pending {
	size_t n, bytes;
	const uint8_t *data[MAX_PIECES];
	size_t len[MAX_PIECES];
	int64_t due_ns[MAX_PIECES];
	uint8_t store[REPLY_BYTES];
	int64_t arrive_ns[REPLY_BYTES], deliver_ns[REPLY_BYTES]; /* per byte */
};

/* Which bytes of the queued stream @all (@total bytes) belong to a silent
 * servo's status packet: walked packet by packet (header, ID, LEN), since
 * the split switch cuts packets into pieces anywhere, the header too.
 * Bytes that are no packet (a corrupted one's tail) pass. The number of
 * packets silenced. */
static uint64_t mark_silenced(const struct sim_plant *pl, const uint8_t *all, size_t total,
			      bool *drop)
{
	uint64_t packets = 0;

	for (size_t pos = 0; pos < total;) {
		size_t plen = 1;
		bool silent = false;

		if (total - pos >= 7 && all[pos] == 0xFF && all[pos + 1] == 0xFF &&
		    all[pos + 2] == 0xFD && all[pos + 3] == 0x00) {
			plen = 7 + (size_t)(all[pos + 5] | all[pos + 6] << 8);
			silent = sim_plant_reply_silenced(pl, all + pos, total - pos);
			packets += silent;
		}
		for (size_t k = pos; k < pos + plen && k < total; k++)
			drop[k] = silent;
		pos += plen;
	}
	return packets;
}

/* Take the emulator's replies (the lock held): each one's bytes, and when
 * its last byte has crossed the line; silent servos' bytes never do. */
static uint64_t take_replies(struct sim_app *a, struct pending *p, int64_t end_ns)
{
	static uint8_t all[REPLY_BYTES]; /* the bus thread's */
	static bool drop[REPLY_BYTES];
	struct dxl_emu *e = sim_plant_emu(a->plant);
	size_t total = 0, n = dxl_emu_replies(e), start[MAX_REPLIES + 1];
	int64_t delay[MAX_REPLIES];
	uint64_t silenced;

	/* More than any instruction to four servos causes is cut off. */
	n = n < MAX_REPLIES ? n : MAX_REPLIES;
	for (size_t i = 0; i < n; i++) {
		const struct dxl_emu_reply *r = dxl_emu_reply(e, i);
		size_t len = r->len < REPLY_BYTES - total ? r->len : REPLY_BYTES - total;

		start[i] = total;
		delay[i] = r->delay_ns;
		memcpy(all + total, r->data, len);
		total += len;
	}
	start[n] = total;
	dxl_emu_clear_replies(e);
	silenced = mark_silenced(a->plant, all, total, drop);
	p->n = p->bytes = 0;
	for (size_t i = 0; i < n; i++) {
		size_t kept = 0;
		int64_t last;

		for (size_t k = start[i]; k < start[i + 1]; k++)
			if (!drop[k])
				p->store[p->bytes + kept++] = all[k];
		if (!kept)
			continue;
		last = sim_wire_reply(&a->wire, end_ns, delay[i], kept);
		/* Byte by byte for the adapter; without one, each reply as a
		 * whole when its last byte is in. */
		for (size_t k = 0; k < kept; k++)
			p->arrive_ns[p->bytes + k] =
				a->wire.latency_ns ? last - (int64_t)(kept - 1 - k) * a->wire.byte_ns
						   : last;
		p->bytes += kept;
	}
	sim_wire_usb(&a->wire, p->arrive_ns, p->deliver_ns, p->bytes);
	for (size_t k = 0; k < p->bytes; k++) {
		if (p->n && p->due_ns[p->n - 1] == p->deliver_ns[k]) {
			p->len[p->n - 1]++;
		} else if (p->n < MAX_PIECES) {
			p->data[p->n] = p->store + k;
			p->len[p->n] = 1;
			p->due_ns[p->n++] = p->deliver_ns[k];
		}
	}
	return silenced;
}

static size_t write_all(struct sim_app *a, const uint8_t *d, size_t len)
{
	size_t done = 0;

	while (done < len && !stopping(a)) {
		ssize_t w = write(a->pty, d + done, len - done);
		struct pollfd p = {.fd = a->pty, .events = POLLOUT};

		if (w > 0)
			done += (size_t)w;
		else if (w < 0 && errno != EAGAIN && errno != EINTR)
			break;
		else if (poll(&p, 1, BUS_POLL_MS) == 0)
			break; /* nobody reads: the bytes are lost, as on a line */
	}
	return done;
}

static void serve(struct sim_app *a, const uint8_t *in, size_t n, struct pending *p)
{
	int64_t end = sim_wire_receive(&a->wire, aalr_mono_ns(), n);
	uint64_t silenced, tx = 0;
	uint32_t rate = 0;

	/* Servos set to another rate than the driver's hear garbage. */
	if (aalr_tty_get_baud(a->pty, &rate) != 0)
		rate = 0;
	pthread_mutex_lock(&a->lock);
	dxl_emu_set_line_baud(sim_plant_emu(a->plant), rate);
	dxl_emu_receive(sim_plant_emu(a->plant), in, n);
	silenced = take_replies(a, p, end);
	pthread_mutex_unlock(&a->lock);
	for (size_t i = 0; i < p->n; i++) {
		sleep_until(p->due_ns[i]);
		tx += write_all(a, p->data[i], p->len[i]);
	}
	pthread_mutex_lock(&a->lock);
	sim_plant_note_bus(a->plant, n, tx, p->n, silenced);
	pthread_mutex_unlock(&a->lock);
}

void *sim_app__bus_thread(void *arg)
{
	static struct pending p; /* one bus thread */
	struct sim_app *a = arg;
	uint8_t buf[4096];

	while (!stopping(a)) {
		struct pollfd pfd = {.fd = a->pty, .events = POLLIN};
		ssize_t n;

		if (poll(&pfd, 1, BUS_POLL_MS) <= 0)
			continue;
		n = read(a->pty, buf, sizeof(buf));
		if (n > 0)
			serve(a, buf, (size_t)n, &p);
		else if (n < 0 && errno != EAGAIN && errno != EINTR)
			usleep(1000); /* EIO while no one has the slave open */
	}
	return NULL;
}

int sim_app__write_sensors(struct sim_app *a)
{
	int first = 0;

	for (unsigned z = 0; z < a->cfg.n_zones; z++) {
		uint32_t faults;
		double c;
		int ret;

		pthread_mutex_lock(&a->lock);
		faults = sim_plant_zone_faults(a->plant, z);
		c = sim_plant_sensor_c(a->plant, z);
		pthread_mutex_unlock(&a->lock);
		if (faults & SIM_FAULT_SENSOR_FROZEN) {
			if (!a->sensor_hung[z] && a->sensor_made[z]) {
				ret = sim_w1_hang(&a->cfg.zone[z]);
				if (ret == 0)
					a->sensor_hung[z] = true;
				else if (!first)
					first = ret;
			}
			continue;
		}
		if (a->sensor_hung[z]) {
			sim_w1_release(&a->cfg.zone[z]);
			a->sensor_hung[z] = false;
		}
		ret = sim_w1_write(&a->cfg.zone[z], c, faults & SIM_FAULT_SENSOR_CRC);
		if (ret == 0) {
			a->sensor_made[z] = true;
			pthread_mutex_lock(&a->lock);
			sim_plant_note_written(a->plant, z, sim_w1_mC(c) / 1000.0);
			pthread_mutex_unlock(&a->lock);
		} else if (!first) {
			first = ret;
		}
	}
	return first;
}

/* One line of the FIFO: applied and acknowledged, or refused and said why. */
static void command(struct sim_app *a, const char *line)
{
	struct sim_cmd c;
	const char *why = NULL;
	int ret = sim_cmd_parse(line, &c, &why);

	if (ret == 0) {
		pthread_mutex_lock(&a->lock);
		ret = sim_plant_command(a->plant, &c, &why);
		pthread_mutex_unlock(&a->lock);
	}
	if (ret == 0)
		printf("%s: ok: %s\n", aalr_cli_name(), line);
	else
		printf("%s: refused: %.64s: %s\n", aalr_cli_name(), line, why);
}

struct line_buf {
	char text[CMD_LINE_MAX];
	size_t n;
	bool overlong; /* dropping the rest of a line that did not fit */
};

static void read_commands(struct sim_app *a, struct line_buf *lb)
{
	char chunk[512];
	ssize_t n;

	while ((n = read(a->fifo, chunk, sizeof(chunk))) > 0) {
		for (ssize_t i = 0; i < n; i++) {
			char ch = chunk[i];

			if (ch == '\n') {
				lb->text[lb->n] = '\0';
				if (lb->overlong)
					printf("%s: refused: a line of more than %d characters\n",
					       aalr_cli_name(), CMD_LINE_MAX - 1);
				else
					command(a, lb->text);
				lb->n = 0;
				lb->overlong = false;
			} else if (lb->n + 1 < sizeof(lb->text)) {
				lb->text[lb->n++] = ch;
			} else {
				lb->overlong = true;
			}
		}
	}
}

void sim_app__main_loop(struct sim_app *a)
{
	static struct line_buf lb;
	int64_t start = aalr_mono_ns(), next_sensor = start + a->cfg.sensor_period_ms * 1000000LL;
	int64_t end = a->duration_s > 0 ? start + (int64_t)(a->duration_s * 1e9) : INT64_MAX;

	while (!sim_app__signalled) {
		struct pollfd p = {.fd = a->fifo, .events = POLLIN};
		int64_t now = aalr_mono_ns();

		if (now >= end)
			break;
		if (now >= next_sensor) {
			(void)sim_app__write_sensors(a);
			next_sensor += a->cfg.sensor_period_ms * 1000000LL;
			if (next_sensor <= now)
				next_sensor = now + a->cfg.sensor_period_ms * 1000000LL;
		}
		int64_t wait = next_sensor < end ? next_sensor - now : end - now;
		int ms = (int)(wait / 1000000 + 1);

		if (poll(&p, 1, ms < MAIN_POLL_MS ? ms : MAIN_POLL_MS) > 0)
			read_commands(a, &lb);
	}
}

void sim_app__step_stats(const struct sim_app *a, double *p50_us, double *p99_us, double *max_us)
{
	uint64_t total = 0, acc = 0;

	*p50_us = *p99_us = *max_us = 0;
	for (int i = 0; i <= SIM_APP_HIST_US; i++)
		total += a->hist[i];
	for (int i = 0; i <= SIM_APP_HIST_US && total; i++) {
		if (a->hist[i] == 0)
			continue;
		if (acc < total / 2 && acc + a->hist[i] >= total / 2)
			*p50_us = i + 1;
		if (acc < total - total / 100 && acc + a->hist[i] >= total - total / 100)
			*p99_us = i + 1;
		acc += a->hist[i];
		*max_us = i + 1;
	}
}
