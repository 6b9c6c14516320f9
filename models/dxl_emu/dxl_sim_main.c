/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxl-sim: XW540-T140 servos on a pseudo-terminal. The driver opens the
 * pty's slave side (or the --link symlink) as if it were the U2D2; replies
 * leave after each servo's Return Delay Time; the motion runs at 1 kHz. The
 * rate the driver sets on the pty counts: a servo set to another rate does
 * not hear it, as on a real bus.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dxl_proto.h"
#include "dxl_emu.h"
#include "aalr_cli.h"
#include "aalr_time.h"
#include "aalr_tty.h"

static volatile sig_atomic_t stop;


static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

static void sleep_until(int64_t t)
{
	struct timespec ts = {.tv_sec = t / 1000000000, .tv_nsec = t % 1000000000};

	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !stop)
		;
}

static void usage(FILE *out)
{
	fprintf(out,
		"usage: aalr-dxl-sim [--ids 1,2,...] [--link PATH] [--baud N]\n"
		"                    [--drop-every N] [--corrupt-every N] [--delay-us N]\n"
		"                    [--silent-after N] [--split N] [--hw-error ID:BITS] [--any-rate]\n"
		"  --ids        servo IDs (default 1)\n"
		"  --link PATH  make PATH a symlink to the pty the driver opens\n"
		"  --baud N     the servos' Baud Rate setting (default 1000000)\n"
		"  --any-rate   do not check the rate the driver set on the pty (behind qemu's\n"
		"               serial chardev the pty gets the nearest termios rate: 921600\n"
		"               for 1 Mbaud)\n"
		"  faults: drop / corrupt the CRC of every Nth reply, delay every reply,\n"
		"  go silent after N packets, send replies in N-byte pieces, raise\n"
		"  Hardware Error Status BITS (hex or decimal) on servo ID\n");
}

static int parse_ids(const char *s, uint8_t *ids, size_t *n)
{
	char *end;

	*n = 0;
	while (*s && *n < DXL_EMU_MAX_SERVOS) {
		long v = strtol(s, &end, 10);

		if (end == s || v < 0 || v > DXL_MAX_ID)
			return -1;
		ids[(*n)++] = (uint8_t)v;
		s = *end == ',' ? end + 1 : end;
		if (*end && *end != ',')
			return -1;
	}
	return *n ? 0 : -1;
}

/* A fault switch's count, strictly: 0 (off) .. 10^9. 0, or -1 said why. */
static int count_arg(const char *flag, const char *text, uint32_t *out)
{
	char err[160];
	uint64_t v;

	if (aalr_cli_parse_u64(flag, text, 0, 1000000000, &v, err, sizeof(err)) != 0) {
		fprintf(stderr, "aalr-dxl-sim: %s\n", err);
		return -1;
	}
	*out = (uint32_t)v;
	return 0;
}

/* "ID:BITS" of --hw-error (@text is modified); 0, or -1 said why. */
static int parse_hw_error(char *text, uint8_t *id, long *bits)
{
	char *colon = strchr(text, ':'), err[160];
	uint64_t v, b;

	if (!colon) {
		fprintf(stderr, "aalr-dxl-sim: --hw-error wants ID:BITS\n");
		return -1;
	}
	*colon = '\0';
	if (aalr_cli_parse_u64("--hw-error ID", text, 0, DXL_MAX_ID, &v, err, sizeof(err)) != 0 ||
	    aalr_cli_parse_u64("--hw-error BITS", colon + 1, 1, 0xFF, &b, err, sizeof(err)) != 0) {
		fprintf(stderr, "aalr-dxl-sim: %s\n", err);
		return -1;
	}
	*id = (uint8_t)v;
	*bits = (long)b;
	return 0;
}

/* Send the replies queued by the last instruction, each when it is due. */
static void send_replies(struct dxl_emu *e, int fd, int64_t t0)
{
	for (size_t i = 0; i < dxl_emu_replies(e); i++) {
		const struct dxl_emu_reply *r = dxl_emu_reply(e, i);
		size_t done = 0;

		sleep_until(t0 + r->delay_ns);
		while (done < r->len && !stop) {
			ssize_t w = write(fd, r->data + done, r->len - done);

			if (w > 0)
				done += (size_t)w;
			else if (w < 0 && errno != EAGAIN && errno != EINTR)
				break;
		}
	}
	dxl_emu_clear_replies(e);
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"ids", required_argument, NULL, 'i'},
		{"link", required_argument, NULL, 'l'},
		{"baud", required_argument, NULL, 'b'},
		{"drop-every", required_argument, NULL, 'd'},
		{"corrupt-every", required_argument, NULL, 'c'},
		{"delay-us", required_argument, NULL, 'D'},
		{"silent-after", required_argument, NULL, 's'},
		{"split", required_argument, NULL, 'S'},
		{"hw-error", required_argument, NULL, 'E'},
		{"any-rate", no_argument, NULL, 'A'},
		{"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0},
	};
	struct dxl_emu_faults faults = {0};
	uint8_t ids[DXL_EMU_MAX_SERVOS] = {1}, hw_id = 0, buf[4096];
	size_t nids = 1;
	long baud = 1000000, hw_bits = 0;
	const char *link = NULL;
	char slave[64];
	struct dxl_emu *e;
	int64_t last_step;
	int ch, fd, keep;
	bool any_rate = false;
	uint32_t seen_rate = 0;

	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (ch) {
		case 'i':
			if (parse_ids(optarg, ids, &nids) != 0) {
				fprintf(stderr, "aalr-dxl-sim: --ids wants IDs 0..252 like 1,2\n");
				return 2;
			}
			break;
		case 'l': link = optarg; break;
		case 'b': {
			uint32_t v;

			if (count_arg("--baud", optarg, &v) != 0)
				return 2;
			baud = v;
			break;
		}
		case 'd':
			if (count_arg("--drop-every", optarg, &faults.drop_every) != 0)
				return 2;
			break;
		case 'c':
			if (count_arg("--corrupt-every", optarg, &faults.corrupt_crc_every) != 0)
				return 2;
			break;
		case 'D':
			if (count_arg("--delay-us", optarg, &faults.extra_delay_us) != 0)
				return 2;
			break;
		case 's':
			if (count_arg("--silent-after", optarg, &faults.silent_after) != 0)
				return 2;
			break;
		case 'S':
			if (count_arg("--split", optarg, &faults.split_reply_bytes) != 0)
				return 2;
			break;
		case 'E':
			if (parse_hw_error(optarg, &hw_id, &hw_bits) != 0)
				return 2;
			break;
		case 'A': any_rate = true; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 2;
		}
	}
	if (optind != argc || dxl_baud_code((uint32_t)baud) < 0) {
		fprintf(stderr, "aalr-dxl-sim: bad arguments (baud: 9600 57600 115200 1M 2M 3M 4M 4.5M)\n");
		return 2;
	}
	if (dxl_emu_new(&e, ids, nids) != 0) {
		fprintf(stderr, "aalr-dxl-sim: IDs must be distinct, at most %u\n", DXL_EMU_MAX_SERVOS);
		return 2;
	}
	for (size_t i = 0; i < nids; i++)
		dxl_emu_poke(e, ids[i], DXL_ADDR_BAUD_RATE, DXL_SIZE_BAUD_RATE,
			     dxl_baud_code((uint32_t)baud));
	dxl_emu_set_faults(e, &faults);
	if (hw_bits && dxl_emu_raise_hw_error(e, hw_id, (uint8_t)hw_bits) != 0) {
		fprintf(stderr, "aalr-dxl-sim: --hw-error: no servo %u\n", hw_id);
		return 2;
	}
	fd = aalr_tty_open_pty(slave, sizeof(slave));
	if (fd < 0) {
		fprintf(stderr, "aalr-dxl-sim: pty: %s\n", strerror(-fd));
		return 1;
	}
	/* Hold the slave open ourselves: with no slave open, the master reads
	 * EIO and polls as hung up, and the loop would spin. */
	keep = open(slave, O_RDWR | O_NOCTTY | O_CLOEXEC);
	if (link) {
		unlink(link);
		if (symlink(slave, link) != 0) {
			fprintf(stderr, "aalr-dxl-sim: symlink %s: %s\n", link, strerror(errno));
			return 1;
		}
	}
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	/* Whoever read the "servo(s) on" line may have gone (a test closes the
	 * pipe once it knows we serve): later lines are not worth dying for. */
	signal(SIGPIPE, SIG_IGN);
	printf("aalr-dxl-sim: %zu servo(s) on %s%s%s\n", nids, slave, link ? " = " : "",
	       link ? link : "");
	fflush(stdout);
	last_step = aalr_mono_ns();
	while (!stop) {
		struct pollfd p = {.fd = fd, .events = POLLIN};
		int64_t t;
		ssize_t n;

		poll(&p, 1, 1);
		n = read(fd, buf, sizeof(buf));
		/* Servos set to another rate than the driver's hear garbage. */
		if (n > 0 && !any_rate) {
			uint32_t rate = 0;

			aalr_tty_get_baud(fd, &rate);

			if (rate != seen_rate) {
				printf("aalr-dxl-sim: the line runs at %u baud\n", rate);
				fflush(stdout);
				seen_rate = rate;
			}
			dxl_emu_set_line_baud(e, rate);
		}
		if (n > 0 && dxl_emu_receive(e, buf, (size_t)n) > 0)
			send_replies(e, fd, aalr_mono_ns());
		/* Motion at 1 kHz, in whole milliseconds of real time. */
		for (t = aalr_mono_ns(); t - last_step >= 1000000; last_step += 1000000)
			dxl_emu_step(e, 0.001);
	}
	if (link)
		unlink(link);
	dxl_emu_free(e);
	if (keep >= 0)
		close(keep);
	close(fd);
	return 0;
}
