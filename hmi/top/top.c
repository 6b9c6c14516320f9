/* SPDX-License-Identifier: MIT */
/* `aalr top`: the terminal, the keys, the signals and aalr-rt's status block. */
#include <curses.h>
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_client.h"
#include "aalr_conf.h"
#include "aalr_time.h"
#include "aalr_top.h"
#include "top_internal.h"

static const struct aalr_cli_doc doc = {
	.summary = "top: a live terminal view of the robot (aalr-rt's status, the supervisor, "
		   "the last events)",
	.usage = "top [--config FILE] [--socket PATH] [--hz N]",
	.options =
	"  -c, --config FILE   the configuration aalr-rt runs: its [shm] segment, its\n"
	"                      [supervisor] socket and melting point (default: the built-in\n"
	"                      defaults: segment /aalr, socket /run/aalr/supervisor.sock)\n"
	"  -s, --socket PATH   the supervisor's control socket (default: the configuration's)\n"
	"      --hz N          refreshes a second, 1 .. 10 (default 4)\n",
	.example = "  build/bin/aalr top --config config/sim.ini\n",
	.notes =
	"Keys: q quits, r redraws (a resized terminal is redrawn by itself).\n"
	"steal (the loop line) is the machine's: the time the hypervisor took from all its\n"
	"CPUs together (/proc/stat), over the last refresh in ms per s and in all since top\n"
	"started. The kernel counts it in ticks (10 ms at USER_HZ 100), so one refresh's\n"
	"figure is coarse, and it cannot say whether a single late wake was the hypervisor's.\n"
	"A zone's time to its target is the supervisor's thermal model's, \"(model)\", or where\n"
	"it has none the heating rate seen here, \"(rate)\". A script's sweep shows the trial\n"
	"under way (K of N) and its time left; on the way to aquatic, the melt's time left.\n"
	"It only looks: the status block is mapped read-only and every socket call is bounded\n"
	"(300 ms), so it never holds aalr-rt or the supervisor. Without the supervisor the RT\n"
	"part still shows and a line says why the supervisor is not there. It needs a terminal\n"
	"(for scripts: aalr status --json). q, SIGINT and SIGTERM restore the terminal and\n"
	"exit 0.\n",
};

struct opts {
	const char *config, *socket;
	uint64_t hz;
};

static int parse(int argc, char **argv, struct opts *o)
{
	static const struct option longs[] = {
		{"config", required_argument, NULL, 'c'}, {"socket", required_argument, NULL, 's'},
		{"hz", required_argument, NULL, 'z'},     {"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},      {NULL, 0, NULL, 0},
	};
	char err[160];
	int c;

	o->hz = 4;
	opterr = 0;
	optind = 1;
	while ((c = getopt_long(argc, argv, ":c:s:h", longs, NULL)) != -1) {
		switch (c) {
		case 'c': o->config = optarg; break;
		case 's': o->socket = optarg; break;
		case 'z':
			if (aalr_cli_parse_u64("--hz", optarg, 1, 10, &o->hz, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'h': return -1;
		case 'V': return -2;
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (o->socket && !(o->socket[0] && strlen(o->socket) < 108))
		return aalr_cli_usage("--socket %s: want a path of 1 .. 107 bytes", o->socket);
	return 0;
}

/* ---- aalr-rt's status, read-only ---- */

struct rt_view {
	struct aalr_client_where where;
	struct aalr_client cl;
	bool attached, have;
	struct aalr_abi_status st;
	int64_t retry_ns;
	char why[AALR_TOP_COLS];
};

/* Clipped to the screen's width, which is all the reader sees. */
static __attribute__((format(printf, 2, 3))) void rt_why(struct rt_view *r, const char *fmt,
							  ...)
{
	va_list ap;

	va_start(ap, fmt);
	(void)vsnprintf(r->why, sizeof(r->why), fmt, ap);
	va_end(ap);
}

static void rt_detach(struct rt_view *r)
{
	if (r->attached)
		aalr_client_close(&r->cl);
	r->attached = r->have = false;
}

/* Attach when due; a segment whose creator is gone (aalr-rt restarted: a
 * new segment under the same name) is left for the new one. */
static void rt_refresh(struct rt_view *r, int64_t now_ns)
{
	char err[256] = "";
	int rc;

	if (r->attached && !aalr_shm_creator_alive(r->cl.shm)) {
		rt_detach(r);
		rt_why(r, "aalr-rt stopped (segment %s)", r->where.name);
	}
	if (!r->attached) {
		if (now_ns < r->retry_ns)
			return;
		r->retry_ns = now_ns + 1000000000LL;
		rc = aalr_client_attach(&r->cl, &r->where, 0, err, sizeof(err));
		if (rc) {
			rt_why(r, "aalr-rt is not running%s: %s",
				 rc == -ENOENT ? " (no segment)" : "", err);
			return;
		}
		r->attached = true;
	}
	/* -EAGAIN: the writer was busy every try; the last record stays */
	rc = aalr_client_status(&r->cl, &r->st);
	if (rc == 0)
		r->have = true;
	else if (rc == -EBADMSG) {
		rt_detach(r);
		rt_why(r, "segment %s: the status block changed under us",
			 r->where.name);
	} else if (rc == -ENODATA)
		rt_why(r, "aalr-rt has not written its status yet");
}

/* ---- the machine's steal ---- */

/* One read of /proc/stat's head a refresh (the cpu line comes first);
 * no stdio, so nothing is allocated. */
static void steal_refresh(struct aalr_top_steal *s, int64_t now_ns)
{
	char buf[512];
	uint64_t ticks;
	ssize_t n = -1;
	int fd = open("/proc/stat", O_RDONLY | O_CLOEXEC);

	if (fd >= 0) {
		n = read(fd, buf, sizeof(buf));
		close(fd);
	}
	if (n > 0 && aalr_top_steal_parse(buf, (size_t)n, &ticks) == 0)
		aalr_top_steal_sample(s, ticks, now_ns);
	else
		aalr_top_steal_none(s);
}

/* ---- the terminal ---- */

static volatile sig_atomic_t stop_signal;

static void on_stop(int sig)
{
	stop_signal = sig;
}

/* Before newterm(): ncurses leaves a handler it finds in place, and ours
 * only sets a flag (no SA_RESTART: getch() returns at once). */
static void catch_signals(void)
{
	struct sigaction sa = {.sa_handler = on_stop};

	sigemptyset(&sa.sa_mask);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGHUP, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
}

static chtype attr_of(uint8_t a)
{
	switch (a) {
	case AALR_TOP_TITLE: return A_BOLD;
	case AALR_TOP_WARN: return A_BOLD | (has_colors() ? COLOR_PAIR(1) : A_REVERSE);
	case AALR_TOP_BAD: return A_BOLD | (has_colors() ? COLOR_PAIR(2) : A_REVERSE);
	default: return A_NORMAL;
	}
}

static void draw(const struct aalr_top_model *m)
{
	erase();
	for (uint32_t i = 0; i < m->n_lines && (int)i < LINES; i++) {
		attrset(attr_of(m->lines[i].attr));
		mvaddnstr((int)i, 0, m->lines[i].text, COLS);
	}
	attrset(A_NORMAL);
	refresh();
}

static int screen_open(void)
{
	if (!newterm(NULL, stdout, stdin))
		return -ENOTTY;
	cbreak();
	noecho();
	keypad(stdscr, TRUE);
	curs_set(0);
	if (has_colors()) {
		start_color();
		use_default_colors();
		init_pair(1, COLOR_YELLOW, -1);
		init_pair(2, COLOR_RED, -1);
	}
	return 0;
}

static int run(const struct opts *o, const struct aalr_conf *conf)
{
	static struct aalr_top_model model;
	static struct top_sup sup;
	static struct rt_view rt;
	int period_ms = (int)(1000 / o->hz);
	bool quit = false;

	if (aalr_top_model_init(&model, conf->supervisor.melt_c, conf->supervisor.nucleation_c))
		return aalr_cli_fail("top: melt_c %g, nucleation_c %g: want nucleation below melt",
				     conf->supervisor.melt_c, conf->supervisor.nucleation_c);
	/* a USER_HZ sysconf cannot tell leaves steal shown as "-" */
	(void)aalr_top_steal_init(&model.steal, sysconf(_SC_CLK_TCK));
	rt.where = (struct aalr_client_where){
		.name = conf->shm.name[0] ? conf->shm.name : NULL,
		.transport = conf->shm.transport == AALR_CONF_SHM_SEALED ? AALR_SHM_SEALED
									 : AALR_SHM_POSIX,
		.socket_path = conf->shm.socket[0] ? conf->shm.socket : NULL,
	};
	if (!rt.where.name)
		rt.where.name = AALR_SHM_DEFAULT_NAME;
	top_sup__init(&sup, o->socket ? o->socket : conf->supervisor.socket);
	catch_signals();
	if (screen_open())
		return aalr_cli_fail("top: cannot drive this terminal (TERM=%s)",
				     getenv("TERM") ? getenv("TERM") : "");
	timeout(period_ms);
	while (!quit && !stop_signal) {
		int64_t now = aalr_mono_ns();
		int key;

		rt_refresh(&rt, now);
		steal_refresh(&model.steal, now);
		top_sup__refresh(&sup, now);
		aalr_top_model_build(&model, rt.have ? &rt.st : NULL, rt.why, &sup.view,
				     aalr_mono_ns());
		draw(&model);
		key = getch();
		if (key == 'q' || key == 'Q')
			quit = true;
		else if (key == 'r' || key == 'R' || key == 12 /* ^L */)
			clearok(curscr, TRUE);
		/* KEY_RESIZE: ncurses has taken the new size; the next draw fits it */
	}
	endwin();
	top_sup__close(&sup);
	rt_detach(&rt);
	return 0;
}

int aalr_top_main(int argc, char **argv)
{
	static struct aalr_conf conf;
	struct opts o = {0};
	char err[512];
	int rc = parse(argc, argv, &o);

	if (rc == -1)
		return aalr_cli_help(&doc);
	if (rc == -2)
		return aalr_cli_version();
	if (rc > 0)
		return rc;
	aalr_conf_default(&conf);
	if (o.config && aalr_conf_load(&conf, o.config, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	/* stdin too: getch() on a file returns at once, and the loop would spin */
	if (!isatty(STDOUT_FILENO) || !isatty(STDIN_FILENO))
		return aalr_cli_usage("top: needs a terminal; use aalr status --json");
	return run(&o, &conf);
}
