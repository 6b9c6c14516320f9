/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxl-sim: XW540-T140 servos on a pseudo-terminal. The driver opens the
 * pty's slave side (or the --link symlink) as if it were the U2D2; replies
 * leave after each servo's Return Delay Time; the motion runs at 1 kHz. The
 * rate the driver sets on the pty counts: a servo set to another rate does
 * not hear it, as on a real bus.
 *
 * Exit status: 0 stopped by SIGINT/SIGTERM; 1 no pty, or --link cannot be
 * ours (a live simulator holds it, or something not a simulator's is
 * there): the command line is right and may work later or elsewhere, so
 * not a usage error; 2 usage, found before any pty or file is made.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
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

static const struct aalr_cli_doc doc = {
	.summary = "XW540-T140 servos (Protocol 2.0) emulated on a pseudo-terminal, for aalr-dxl "
		   "and the driver",
	.usage = "[OPTIONS]",
	.options =
	"  --ids ID,...          the servos' IDs, distinct, 0..252, at most 8 (default 1)\n"
	"  --link PATH           make PATH a symlink to the pty the driver opens (default none:\n"
	"                        the pty's own /dev/pts/N is printed); PATH.lock is held while\n"
	"                        the simulator serves, so a second simulator on a live PATH is\n"
	"                        refused (exit 1) and a stale PATH (its owner gone) is replaced\n"
	"  --baud N              the servos' Baud Rate setting (baud; default 1000000): 9600\n"
	"                        57600 115200 1000000 2000000 3000000 4000000 4500000\n"
	"  --any-rate            do not check the rate the driver set on the pty (default: a\n"
	"                        driver at another rate is not heard); behind qemu's serial\n"
	"                        chardev the pty gets the nearest termios rate (921600 for 1M)\n"
	"Faults (0, the default, is off):\n"
	"  --drop-every N        drop every Nth reply (replies; 0..1000000; 1 drops all)\n"
	"  --corrupt-every N     flip a CRC bit in every Nth reply (replies; 0..1000000)\n"
	"  --delay-us N          add N to every reply's Return Delay Time (us; 0..1000000)\n"
	"  --silent-after N      stop answering after N packets received (packets;\n"
	"                        0..1000000000)\n"
	"  --split N             send replies in pieces of N bytes (bytes; 0..1024)\n"
	"  --hw-error ID:BITS    raise Hardware Error Status BITS on servo ID (BITS 0x01..0xFF,\n"
	"                        hex or decimal: 0x01 voltage, 0x04 overheating, 0x08 encoder,\n"
	"                        0x10 shock, 0x20 overload; default none)\n",
	.example =
	"  aalr-dxl-sim --ids 1,2 --link /tmp/dxl &\n"
	"  aalr-dxl --baud 1000000 ping /tmp/dxl 1\n",
	.notes =
	"Output (stdout, a line each, flushed): \"aalr-dxl-sim: N servo(s) on /dev/pts/M = PATH\"\n"
	"once it serves (wait for this line, not for PATH to exist), then \"the line runs at B\n"
	"baud\" whenever the driver sets another rate. SIGINT/SIGTERM stop it (exit 0) and remove\n"
	"PATH if it still points at its pty.\n",
};

/* --ids "1,2,...": each strictly, distinct (the emulator checks that). 0 or 2 said why. */
static int parse_ids(const char *text, uint8_t *ids, size_t *n)
{
	const char *s = text;
	char item[16], err[160];

	*n = 0;
	for (;;) {
		size_t len = strcspn(s, ",");
		uint64_t v;

		if (*n == DXL_EMU_MAX_SERVOS)
			return aalr_cli_usage("--ids %s: at most %u servos", text,
					      DXL_EMU_MAX_SERVOS);
		if (len >= sizeof(item))
			len = sizeof(item) - 1; /* too long for an ID: refused below */
		memcpy(item, s, len);
		item[len] = '\0';
		if (aalr_cli_parse_u64("--ids", item, 0, DXL_MAX_ID, &v, err, sizeof(err)) != 0)
			return aalr_cli_usage("--ids %s: want integers in [0, %u] like 1,2",
					      text[0] ? text : "''", DXL_MAX_ID);
		ids[(*n)++] = (uint8_t)v;
		s += strcspn(s, ",");
		if (!*s)
			return 0;
		s++;
	}
}

/* A fault switch's count, strictly, in [0, @hi]: 0 or 2 said why. */
static int count_arg(const char *flag, const char *text, uint64_t hi, uint32_t *out)
{
	char err[160];
	uint64_t v;

	if (aalr_cli_parse_u64(flag, text, 0, hi, &v, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	*out = (uint32_t)v;
	return 0;
}

/* A rate the servos have a Baud Rate code for: 0 or 2 said why. */
static int baud_arg(const char *text, long *baud)
{
	char err[160];
	uint64_t v;

	if (aalr_cli_parse_u64("--baud", text, 9600, 4500000, &v, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	if (dxl_baud_code((uint32_t)v) < 0)
		return aalr_cli_usage("--baud %s: want 9600 57600 115200 1000000 2000000 3000000 "
				      "4000000 4500000", text);
	*baud = (long)v;
	return 0;
}

/* "ID:BITS" of --hw-error: 0 or 2 said why. */
static int parse_hw_error(const char *text, uint8_t *id, long *bits)
{
	const char *colon = strchr(text, ':');
	char idtext[16], err[160];
	uint64_t v, b;

	if (!colon || (size_t)(colon - text) >= sizeof(idtext))
		return aalr_cli_usage("--hw-error %s: want ID:BITS like 1:0x20", text);
	memcpy(idtext, text, (size_t)(colon - text));
	idtext[colon - text] = '\0';
	if (aalr_cli_parse_u64("--hw-error ID", idtext, 0, DXL_MAX_ID, &v, err, sizeof(err)) != 0 ||
	    aalr_cli_parse_u64("--hw-error BITS", colon + 1, 1, 0xFF, &b, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	*id = (uint8_t)v;
	*bits = (long)b;
	return 0;
}

/*
 * Who owns --link: the simulator that holds an flock on PATH.lock, for as
 * long as it serves. The kernel drops the lock when the owner dies however
 * it dies, so a lock that can be taken means any PATH left there is stale.
 * The lock file holds the owner's PID, for the refusal to name.
 */
struct link_claim {
	const char *link;
	char lock[4096];
	char target[64]; /* the pty the link was made to point at */
	int fd;
};

/* Take PATH.lock: 0; -EBUSY when a live simulator holds it (said why);
 * another -errno (said why). */
static int claim_lock(struct link_claim *c)
{
	/* An owner unlinks the lock file as it exits: a file opened just
	 * before that is not the lock any more, so check it still is. */
	for (int tries = 0; tries < 8; tries++) {
		struct stat held, named;
		char pid[24] = "";
		ssize_t n;
		int fd = open(c->lock, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);

		if (fd < 0) {
			int e = errno;

			aalr_cli_fail("--link %s: cannot create %s: %s", c->link, c->lock,
				      strerror(e));
			return -e;
		}
		if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
			int e = errno;

			n = pread(fd, pid, sizeof(pid) - 1, 0);
			close(fd);
			pid[n > 0 ? strcspn(pid, "\n") : 0] = '\0';
			if (e != EWOULDBLOCK) {
				aalr_cli_fail("--link %s: cannot lock %s: %s", c->link, c->lock,
					      strerror(e));
				return -e;
			}
			aalr_cli_fail("--link %s: in use by the aalr-dxl-sim %s%s (it holds %s): stop "
				      "it or choose another --link", c->link, pid[0] ? "of PID " : "",
				      pid[0] ? pid : "still starting", c->lock);
			return -EBUSY;
		}
		if (fstat(fd, &held) == 0 && stat(c->lock, &named) == 0 &&
		    held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
			n = snprintf(pid, sizeof(pid), "%d\n", (int)getpid());
			if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)n, 0) != n) {
				aalr_cli_fail("--link %s: cannot write %s: %s", c->link, c->lock,
					      strerror(errno));
				close(fd);
				return -EIO;
			}
			c->fd = fd;
			return 0;
		}
		close(fd);
	}
	aalr_cli_fail("--link %s: %s keeps changing under us", c->link, c->lock);
	return -EAGAIN;
}

/* With the lock held: the link is ours to make. Only a simulator's stale
 * link (a symlink into /dev/pts) is replaced; anything else at PATH is
 * someone else's and stays. 0, or -errno said why. */
static int make_link(struct link_claim *c, const char *slave)
{
	char old[256];
	struct stat st;
	ssize_t n;

	if (lstat(c->link, &st) == 0) {
		if (!S_ISLNK(st.st_mode)) {
			aalr_cli_fail("--link %s: exists and is not a symlink: not replacing it",
				      c->link);
			return -EEXIST;
		}
		n = readlink(c->link, old, sizeof(old) - 1);
		old[n > 0 ? n : 0] = '\0';
		if (strncmp(old, "/dev/pts/", 9) != 0) {
			aalr_cli_fail("--link %s: points at %s, not at a simulator's pty: not "
				      "replacing it", c->link, old);
			return -EEXIST;
		}
		/* A simulator's link with no simulator holding the lock: stale. */
		if (unlink(c->link) != 0 && errno != ENOENT) {
			aalr_cli_fail("--link %s: cannot remove the stale link: %s", c->link,
				      strerror(errno));
			return -errno;
		}
	}
	if (symlink(slave, c->link) != 0) {
		aalr_cli_fail("--link %s: symlink: %s", c->link, strerror(errno));
		return -errno;
	}
	snprintf(c->target, sizeof(c->target), "%s", slave);
	return 0;
}

/* Remove the link only if it is still the one we made, then the lock. */
static void release_link(struct link_claim *c)
{
	char now[256];
	ssize_t n;

	if (c->fd < 0)
		return;
	n = c->target[0] ? readlink(c->link, now, sizeof(now) - 1) : -1;
	if (n > 0) {
		now[n] = '\0';
		if (strcmp(now, c->target) == 0)
			unlink(c->link);
	}
	/* Unlinked while still held: a simulator that opened it meanwhile
	 * finds it is not the named file any more and opens the new one. */
	unlink(c->lock);
	close(c->fd);
	c->fd = -1;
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
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	struct dxl_emu_faults faults = {0};
	struct link_claim claim = {.fd = -1};
	uint8_t ids[DXL_EMU_MAX_SERVOS] = {1}, hw_id = 0, buf[4096];
	size_t nids = 1;
	long baud = 1000000, hw_bits = 0;
	const char *link = NULL;
	char slave[64];
	struct dxl_emu *e;
	int64_t last_step;
	int ch, fd, keep, ret = 0;
	bool any_rate = false;
	uint32_t seen_rate = 0;

	aalr_cli_begin(argv[0]);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'i': ret = parse_ids(optarg, ids, &nids); break;
		case 'l': link = optarg; break;
		case 'b': ret = baud_arg(optarg, &baud); break;
		case 'd': ret = count_arg("--drop-every", optarg, 1000000, &faults.drop_every); break;
		case 'c':
			ret = count_arg("--corrupt-every", optarg, 1000000, &faults.corrupt_crc_every);
			break;
		case 'D': ret = count_arg("--delay-us", optarg, 1000000, &faults.extra_delay_us); break;
		case 's':
			ret = count_arg("--silent-after", optarg, 1000000000, &faults.silent_after);
			break;
		case 'S':
			ret = count_arg("--split", optarg, DXL_MAX_FRAME, &faults.split_reply_bytes);
			break;
		case 'E': ret = parse_hw_error(optarg, &hw_id, &hw_bits); break;
		case 'A': any_rate = true; break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
		if (ret != 0)
			return ret;
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (link && !link[0])
		return aalr_cli_usage("--link '': want a path");
	if (link && strlen(link) + sizeof(".lock") > sizeof(claim.lock))
		return aalr_cli_usage("--link: the path is too long");
	ret = dxl_emu_new(&e, ids, nids);
	if (ret == -ENOMEM)
		return aalr_cli_fail("out of memory");
	if (ret != 0) /* all parse_ids leaves to it: an ID given twice */
		return aalr_cli_usage("--ids: an ID given twice (want distinct IDs)");
	if (hw_bits && dxl_emu_raise_hw_error(e, hw_id, (uint8_t)hw_bits) != 0) {
		dxl_emu_free(e);
		return aalr_cli_usage("--hw-error %u: no servo %u in --ids", hw_id, hw_id);
	}
	for (size_t i = 0; i < nids; i++)
		dxl_emu_poke(e, ids[i], DXL_ADDR_BAUD_RATE, DXL_SIZE_BAUD_RATE,
			     dxl_baud_code((uint32_t)baud));
	dxl_emu_set_faults(e, &faults);
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	/* Whoever read the "servo(s) on" line may have gone (a test closes the
	 * pipe once it knows we serve): later lines are not worth dying for. */
	signal(SIGPIPE, SIG_IGN);
	if (link) {
		claim.link = link;
		snprintf(claim.lock, sizeof(claim.lock), "%s.lock", link);
		if (claim_lock(&claim) != 0) {
			dxl_emu_free(e);
			return 1;
		}
	}
	fd = aalr_tty_open_pty(slave, sizeof(slave));
	if (fd < 0) {
		release_link(&claim);
		dxl_emu_free(e);
		return aalr_cli_fail("cannot open a pty: %s", strerror(-fd));
	}
	/* Hold the slave open ourselves: with no slave open, the master reads
	 * EIO and polls as hung up, and the loop would spin. */
	keep = open(slave, O_RDWR | O_NOCTTY | O_CLOEXEC);
	if (keep < 0 || (link && make_link(&claim, slave) != 0)) {
		if (keep < 0)
			aalr_cli_fail("cannot open %s: %s", slave, strerror(errno));
		else
			close(keep);
		release_link(&claim);
		close(fd);
		dxl_emu_free(e);
		return 1;
	}
	printf("aalr-dxl-sim: %zu servo(s) on %s%s%s\n", nids, slave, link ? " = " : "",
	       link ? link : "");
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
	release_link(&claim);
	dxl_emu_free(e);
	close(keep);
	close(fd);
	return 0;
}
