/* SPDX-License-Identifier: MIT */
/* sup_script against a fake robot with a fast clock: the API, the sandbox's
 * walls, the limits, and the one abort path. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_reap.h"
#include "sup_script.h"
#include "script_internal.h" /* the parent's message checks */

#define MAX_TRIALS 2000

struct fake {
	int64_t t_ns;
	int64_t step_ns;         /* the clock advances this much per reading */
	int mode_polls_left;     /* mode_poll answers 0 this many times, then mode_rc */
	int mode_rc;             /* 1 done, or -errno */
	int row_rc;
	char calls[4096];        /* what the robot was asked, in order */
	int rows, heats, trials_n, aborts;
	char abort_reason[SUP_SCRIPT_REASON_LEN];
	struct sup_script_trial trials[MAX_TRIALS];
	int rests;               /* stop() calls */
	struct sup_script_progress progress[16];
	int progress_n;
	bool real_slow;          /* the clock: real time / 10 instead of steps */
};

__attribute__((format(printf, 2, 3))) static void note(struct fake *f, const char *fmt, ...)
{
	size_t at = strlen(f->calls);
	va_list ap;

	if (at + 64 >= sizeof(f->calls))
		return; /* long runs: the counters say the rest */
	va_start(ap, fmt);
	vsnprintf(f->calls + at, sizeof(f->calls) - at, fmt, ap);
	va_end(ap);
}

static int64_t fk_now(void *ctx)
{
	struct fake *f = ctx;
	struct timespec t;

	if (f->real_slow) {
		clock_gettime(CLOCK_MONOTONIC, &t);
		return ((int64_t)t.tv_sec * 1000000000 + t.tv_nsec) / 10;
	}
	f->t_ns += f->step_ns;
	return f->t_ns;
}

static int fk_mode_begin(void *ctx, enum sup_script_mode m)
{
	note(ctx, "mode:%s ", m == SUP_SCRIPT_AQUATIC ? "aquatic" : "aerial");
	return 0;
}

static int fk_mode_poll(void *ctx)
{
	struct fake *f = ctx;

	if (f->mode_polls_left > 0) {
		f->mode_polls_left--;
		return 0;
	}
	return f->mode_rc;
}

static int fk_row(void *ctx, const struct sup_script_row *r)
{
	struct fake *f = ctx;

	f->rows++;
	note(f, "row:%g/%g/%g/%g ", r->amplitude_deg, r->freq_hz, r->accel_dps2, r->offset_deg);
	return f->row_rc;
}

static int fk_stop(void *ctx)
{
	struct fake *f = ctx;

	f->rests++;
	note(f, "stop ");
	return 0;
}

static int fk_heat(void *ctx, uint32_t mask, double target_c)
{
	struct fake *f = ctx;

	f->heats++;
	note(f, "heat:%x/%g ", mask, target_c);
	return 0;
}

static int fk_probe_begin(void *ctx)
{
	note(ctx, "probe ");
	return 0;
}

static int fk_probe_poll(void *ctx, double *k, bool *rigid)
{
	(void)ctx;
	*k = 0.054;
	*rigid = true;
	return 1;
}

static int fk_sample(void *ctx, struct sup_script_sample *o)
{
	struct fake *f = ctx;

	o->t_ns = f->t_ns;
	o->seq = (uint64_t)(f->t_ns / 2000000); /* a 500 Hz RT */
	snprintf(o->mode, sizeof(o->mode), "aquatic");
	o->rowing = true;
	o->n_zones = 2;
	o->temp_c[0] = 41.5;
	o->temp_c[1] = 40.5;
	return 0;
}

static int fk_mark(void *ctx, const char *label)
{
	note(ctx, "mark:%s ", label);
	return 0;
}

static int fk_log(void *ctx, const char *text)
{
	note(ctx, "log:%s ", text);
	return 0;
}

static int fk_trial(void *ctx, struct sup_script_trial *t)
{
	struct fake *f = ctx;

	t->speed_truth_mm_s = 0.4 * t->p.amplitude_deg;
	t->speed_pred_mm_s = 0.38 * t->p.amplitude_deg;
	t->n_zones = 1;
	t->temp_c[0] = 41.0;
	if (f->trials_n < MAX_TRIALS)
		f->trials[f->trials_n] = *t;
	f->trials_n++;
	return 0;
}

static int fk_progress(void *ctx, const struct sup_script_progress *p)
{
	struct fake *f = ctx;

	if (f->progress_n < 16)
		f->progress[f->progress_n] = *p;
	f->progress_n++;
	note(f, "progress:%u/%u ", p->done, p->total);
	return 0;
}

static void fk_abort(void *ctx, const char *reason)
{
	struct fake *f = ctx;

	f->aborts++;
	snprintf(f->abort_reason, sizeof(f->abort_reason), "%s", reason);
}

static struct fake fake;

static struct sup_script_host host_of(struct fake *f)
{
	return (struct sup_script_host){
		.ctx = f, .now_ns = fk_now, .mode_begin = fk_mode_begin, .mode_poll = fk_mode_poll,
		.row = fk_row, .stop = fk_stop, .heat = fk_heat, .probe_begin = fk_probe_begin,
		.probe_poll = fk_probe_poll, .sample = fk_sample, .mark = fk_mark, .log = fk_log,
		.trial = fk_trial, .progress = fk_progress, .on_abort = fk_abort,
	};
}

static int setup(void **state)
{
	(void)state;
	memset(&fake, 0, sizeof(fake));
	fake.step_ns = 500000000; /* half a second per reading: wait(30) is 60 polls */
	fake.mode_polls_left = 3;
	fake.mode_rc = 1;
	return 0;
}

static struct sup_script_config test_cfg(void)
{
	struct sup_script_config c;

	sup_script_config_default(&c);
	c.poll_ms = 0; /* the fake clock runs as fast as it is read */
	c.wall_max_s = 60.0;
	return c;
}

/* Run @text as @name; the result, and on_abort called at most once. */
static int run(const char *name, const char *text, const struct sup_script_config *cfg,
	       struct sup_script_result *res)
{
	struct sup_script_host h = host_of(&fake);
	struct sup_script_config c = cfg ? *cfg : test_cfg();
	char err[256] = "";
	int rc = sup_script_run(name, text, strlen(text), &h, &c, res, err, sizeof(err));

	assert_true(fake.aborts <= 1);
	return rc;
}

/* The run ended aborted with exactly @reason, and on_abort had it, once. */
static void assert_aborted(const char *name, const char *text, const struct sup_script_config *cfg,
			   const char *reason)
{
	struct sup_script_result res;

	assert_int_equal(run(name, text, cfg, &res), -ECANCELED);
	assert_int_equal(res.state, SUP_SCRIPT_ABORTED);
	assert_string_equal(res.reason, reason);
	assert_int_equal(fake.aborts, 1);
	assert_string_equal(fake.abort_reason, reason);
}

static char *read_experiment(const char *file)
{
	char path[512];

	snprintf(path, sizeof(path), "%s/%s", AALR_EXPERIMENTS, file);
	FILE *fp = fopen(path, "r");

	assert_non_null(fp);
	static char buf[8192];
	size_t n = fread(buf, 1, sizeof(buf) - 1, fp);

	fclose(fp);
	buf[n] = '\0';
	return buf;
}

/* ---- the API ------------------------------------------------------------- */

static void every_api_call_reaches_the_host_in_order_with_its_arguments(void **state)
{
	struct sup_script_result res;
	const char *text =
		"mode('aquatic')\n"
		"heat('all', 40)\n"
		"heat(2, 35.5)\n"
		"row{amplitude = 110, freq = 1.0, accel = 2145.77, offset = 20}\n"
		"wait(2)\n"
		"mark('first')\n"
		"local s = sample()\n"
		"assert(s.mode == 'aquatic' and s.rowing and #s.temps == 2 and s.temps[1] == 41.5)\n"
		"assert(s.speed == nil and s.angle == nil and math.type(s.seq) == 'integer')\n"
		"local k, rigid = probe_stiffness()\n"
		"log('k', k, rigid, nil)\n"
		"stop()\n"
		"rest(1)\n"
		"mode('aerial')\n";

	(void)state;
	assert_int_equal(run("api", text, NULL, &res), 0);
	assert_int_equal(res.state, SUP_SCRIPT_DONE);
	assert_string_equal(res.reason, "");
	assert_int_equal(fake.aborts, 0);
	assert_string_equal(fake.calls, "mode:aquatic heat:f/40 heat:2/35.5 row:110/1/2145.77/20 mark:first "
					"probe log:k 0.054 true nil stop stop mode:aerial ");
	assert_int_equal(res.requests, 12);
}

static void wait_runs_on_the_hosts_clock(void **state)
{
	struct sup_script_result res;

	(void)state;
	assert_int_equal(run("clock", "local a = sample().t\nwait(30)\nlocal b = sample().t\n"
				      "assert(b - a >= 30 and b - a <= 31, b - a)\n", NULL, &res), 0);
}

static void a_trial_rows_settles_measures_and_returns_its_record(void **state)
{
	struct sup_script_result res;
	const char *text =
		"local r = trial{amplitude = 90, freq = 0.5, offset = 10, settle = 5, measure = 10,"
		" label = 'one'}\n"
		"assert(r.index == 0 and r.label == 'one' and r.amplitude == 90 and r.freq == 0.5)\n"
		"assert(r.accel == 0 and r.offset == 10 and r.speed == 36 and r.faults == 0)\n"
		"assert(r.finish - r.start >= 10 and r.seq_last - r.seq_first >= 5000, r.finish - r.start)\n"
		"assert(#r.temps == 1 and r.temps[1] == 41)\n";

	(void)state;
	assert_int_equal(run("trial", text, NULL, &res), 0);
	assert_int_equal(res.trials, 1);
	assert_int_equal(fake.trials_n, 1);
	struct sup_script_trial *t = &fake.trials[0];

	assert_string_equal(t->label, "one");
	assert_true(t->p.amplitude_deg == 90 && t->p.freq_hz == 0.5 && t->p.offset_deg == 10);
	assert_true(t->settle_s == 5 && t->measure_s == 10);
	assert_true(t->end_ns - t->start_ns >= 10000000000LL);
	assert_true(t->seq_last > t->seq_first);
	assert_string_equal(fake.calls, "row:90/0.5/0/10 ");
}

static void the_quick_protocol_parses_and_runs_its_corners_then_the_best_two(void **state)
{
	struct sup_script_result res;
	char err[256];
	const char *text = read_experiment("paper-quick.lua");
	/* the grid's corners, slow ones first, then the paper's best accelerated
	 * and best offset points */
	static const double want[6][4] = {{60, 0.3, 0, 0},   {120, 0.3, 0, 0},
					  {120, 1.0, 0, 0},  {60, 1.0, 0, 0},
					  {110, 1.0, 2145.77, 0}, {110, 1.0, 0, 20}};

	(void)state;
	assert_int_equal(sup_script_check("paper-quick.lua", text, strlen(text), NULL, err, sizeof(err)), 0);
	assert_int_equal(run("paper-quick.lua", text, NULL, &res), 0);
	assert_int_equal(res.trials, 6);
	assert_int_equal(fake.trials_n, 6);
	for (int i = 0; i < 6; i++) {
		const struct sup_script_trial *t = &fake.trials[i];
		double cycles = t->measure_s * t->p.freq_hz;

		assert_int_equal(t->index, i);
		assert_true(t->p.amplitude_deg == want[i][0]);
		assert_true(t->p.freq_hz == want[i][1]);
		assert_true(t->p.accel_dps2 == want[i][2]);
		assert_true(t->p.offset_deg == want[i][3]);
		/* whole cycles measured, after at least one whole cycle of settle */
		if (!(fabs(cycles - round(cycles)) < 1e-9 && cycles >= 1 &&
		      t->settle_s * t->p.freq_hz >= 1))
			fail_msg("trial %d: settle %g s, measure %g s at %g Hz", i, t->settle_s,
				 t->measure_s, t->p.freq_hz);
	}
	assert_string_equal(fake.trials[3].label, "grid");
	assert_string_equal(fake.trials[4].label, "accelerated");
	assert_string_equal(fake.trials[5].label, "offset");
	/* the robot rows on from trial to trial: a stop would leave the arms at
	 * a stroke end, and the next approach would eat the settle */
	assert_int_equal(fake.rests, 0);
	assert_non_null(strstr(fake.calls, "log:paper-quick: 6 trials mode:aerial "));
}

static void the_full_protocol_runs_1680_trials_in_its_documented_order(void **state)
{
	struct sup_script_result res;
	char err[256];
	const char *text = read_experiment("paper-full.lua");
	static const double amp[] = {60, 70, 80, 90, 100, 110, 120};
	static const double fr[] = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
	static const double off[] = {0, 10, 20};
	static const double acc[] = {0, 2145.77};
	int i = 0;

	(void)state;
	fake.step_ns = 5000000000; /* 5 s per reading: hours of sweep in a second */
	assert_int_equal(sup_script_check("paper-full.lua", text, strlen(text), NULL, err, sizeof(err)), 0);
	assert_int_equal(run("paper-full.lua", text, NULL, &res), 0);
	assert_int_equal(res.trials, 1680);
	assert_int_equal(fake.trials_n, 1680);
	for (int a = 0; a < 2; a++)
		for (int o = 0; o < 3; o++)
			for (int m = 0; m < 7; m++)
				for (int f = 0; f < 8; f++)
					for (int k = 0; k < 5; k++, i++) {
						const struct sup_script_trial *t = &fake.trials[i];

						assert_int_equal(t->index, i);
						assert_true(t->p.accel_dps2 == acc[a]);
						assert_true(t->p.offset_deg == off[o]);
						assert_true(t->p.amplitude_deg == amp[m]);
						assert_true(t->p.freq_hz == fr[f]);
						assert_true(t->settle_s == 10 && t->measure_s == 20);
					}
	assert_string_equal(fake.trials[1679].label, "a120 f1 x2145.77 o20 r5");
	assert_int_equal(fake.rests, 1680); /* 1679 rests and the final stop */
}

/* A sweep says where it is before each trial (done, total, the script's
 * own seconds left, the label starting) and once at its end; its trials
 * carry k of n; a trial{} carries 0 of 0 and says no progress. */
static void a_sweep_says_trial_k_of_n_and_its_time_left_before_each_trial(void **state)
{
	static const char text[] = "sweep{amplitude = {60, 120}, freq = {0.3, 1.0}, rest = 1, settle = 2,"
				   " measure = 3}\n"
				   "trial{amplitude = 110, freq = 1, measure = 4}\n";
	static const double left[] = {23, 18, 12, 6, 0};
	static const char *const labels[] = {"a60 f0.3 x0 o0 r1", "a60 f1 x0 o0 r1", "a120 f0.3 x0 o0 r1",
					     "a120 f1 x0 o0 r1", ""};
	struct sup_script_result res;

	(void)state;
	assert_int_equal(run("progress", text, NULL, &res), 0);
	assert_int_equal(fake.progress_n, 5);
	for (int i = 0; i < 5; i++) {
		assert_int_equal(fake.progress[i].done, i);
		assert_int_equal(fake.progress[i].total, 4);
		assert_true(fake.progress[i].left_s == left[i]);
		assert_string_equal(fake.progress[i].label, labels[i]);
	}
	assert_int_equal(fake.trials_n, 5);
	for (int i = 0; i < 4; i++) {
		assert_int_equal(fake.trials[i].sweep_k, i + 1);
		assert_int_equal(fake.trials[i].sweep_n, 4);
		assert_true(fake.trials[i].sweep_left_s == left[i + 1]);
	}
	assert_int_equal(fake.trials[4].sweep_k, 0);
	assert_int_equal(fake.trials[4].sweep_n, 0);
	/* progress before the rest that precedes the trial it announces */
	assert_non_null(strstr(fake.calls, "progress:1/4 stop "));
}

/* done > total, total 0 or above the cap, a left_s NaN/Inf/negative: each
 * refused by the parent's check. */
static void a_progress_message_out_of_range_is_refused(void **state)
{
	struct sup_script_progress ok = {.done = 0, .total = 4, .left_s = 23}, p;
	const char *why = NULL;

	(void)state;
	assert_int_equal(sup_script__progress_check(&ok, &why), 0);
	p = ok, p.done = 5;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	assert_string_equal(why, "progress done must be in [0, total]");
	p = ok, p.total = 0, p.done = 0;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	p = ok, p.total = SUP_SCRIPT_MAX_TRIALS + 1;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	assert_string_equal(why, "progress total must be in [1, 100000]");
	p = ok, p.left_s = NAN;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	p = ok, p.left_s = INFINITY;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	p = ok, p.left_s = -1;
	assert_int_equal(sup_script__progress_check(&p, &why), -EINVAL);
	assert_string_equal(why, "progress left_s must be a finite number >= 0");
}

/* ---- bad arguments: a clear error, nothing reaches the robot ------------- */

static void bad_arguments_raise_script_line_errors_naming_the_argument(void **state)
{
	static const struct {
		const char *text, *reason;
	} cases[] = {
		{"\nrow{amplitude = 0/0, freq = 1}", "bad:2: row: amplitude must be a finite number, got nan"},
		{"row{amplitude = math.huge, freq = 1}", "bad:1: row: amplitude must be a finite number, got inf"},
		{"row{amplitude = -math.huge, freq = 1}", "bad:1: row: amplitude must be a finite number, got -inf"},
		{"row{amplitude = '110', freq = 1}", "bad:1: row: amplitude must be a number, got string"},
		{"row{amplitude = 200, freq = 1}", "bad:1: row: amplitude must be in (0, 180] deg, got 200"},
		{"row{amplitude = 110, freq = 0/0}", "bad:1: row: freq must be a finite number, got nan"},
		{"row{amplitude = 110, freq = 1, frq = 2}", "bad:1: row: unknown key 'frq'"},
		{"row{amplitude = 110}", "bad:1: row: freq is required"},
		{"row{110, 1}", "bad:1: row: keys must be names, got a number key"},
		{"row(110, 1)", "bad:1: row: want one table argument, row{...}"},
		{"row{amplitude = 110, freq = 1, offset = 180}", "bad:1: row: offset must be in (-180, 180) deg, got 180"},
		{"row{amplitude = 110, freq = 1, accel = -1}",
		 "bad:1: row: accel must be in [0, inf) deg/s^2 (0: constant speed), got -1"},
		{"heat(5, 40)", "bad:1: heat: zone must be \"all\" or a zone number in [1, 4], got 5"},
		{"heat('some', 40)", "bad:1: heat: zone must be \"all\" or a zone number in [1, 4], got string"},
		{"heat(2.5, 40)", "bad:1: heat: zone must be \"all\" or a zone number in [1, 4], got number"},
		{"heat(0/0, 40)", "bad:1: heat: zone must be \"all\" or a zone number in [1, 4], got number"},
		{"heat(0, 40)", "bad:1: heat: zone must be \"all\" or a zone number in [1, 4], got 0"},
		{"heat('all', 0/0)", "bad:1: heat: target_c must be a finite number, got nan"},
		{"heat('all', 90)", "bad:1: heat: target_c must be in [0, 60] degC (0: off), got 90"},
		{"wait(-1)", "bad:1: wait: seconds must be in [0, 86400] s, got -1"},
		{"wait(math.huge)", "bad:1: wait: seconds must be a finite number, got inf"},
		{"rest()", "bad:1: rest: seconds must be a number, got no value"},
		{"mode('space')", "bad:1: mode: want \"aquatic\" or \"aerial\", got \"space\""},
		{"mode(1)", "bad:1: mode: want \"aquatic\" or \"aerial\", got number"},
		{"mark(string.rep('m', 64))", "bad:1: mark: label must be shorter than 64 bytes, got 64"},
		{"trial{amplitude = 110, freq = 1}", "bad:1: trial: measure is required"},
		{"trial{amplitude = 110, freq = 1, measure = 0}", "bad:1: trial: measure must be in (0, 86400] s, got 0"},
		{"trial{amplitude = 110, freq = 1, measure = 5, label = 3}", "bad:1: trial: label must be a string, got number"},
		/* one bad value in a list stops the sweep before its first trial */
		{"sweep{amplitude = {60, 120}, freq = {0.5, 9}, measure = 1}",
		 "bad:1: sweep: freq must be in (0, 5] Hz, got 9"},
		{"sweep{amplitude = {60, 0/0}, freq = {1}, measure = 1}",
		 "bad:1: sweep: amplitude[2] must be a finite number, got nan"},
		{"sweep{amplitude = {}, freq = {1}, measure = 1}", "bad:1: sweep: amplitude must list 1 to 64 numbers, got 0"},
		{"sweep{amplitude = {60, x = 1}, freq = {1}, measure = 1}",
		 "bad:1: sweep: amplitude must be a plain list {a, b, ...}"},
		{"sweep{amplitude = {60}, freq = {1}, measure = 1, reps = 2.5}",
		 "bad:1: sweep: reps must be in whole numbers [1, 1000], got 2.5"},
		{"sweep{amplitude = {60}, freq = {1}, measure = 1, rest = 0/0}",
		 "bad:1: sweep: rest must be a finite number, got nan"},
	};

	(void)state;
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		setup(NULL);
		assert_aborted("bad", cases[i].text, NULL, cases[i].reason);
		assert_int_equal(fake.rows, 0);
		assert_int_equal(fake.heats, 0);
		assert_int_equal(fake.trials_n, 0);
	}
}

static void a_zone_is_a_whole_number_written_either_way(void **state)
{
	struct sup_script_result res;

	(void)state;
	assert_int_equal(run("z", "heat(3.0, 30)\nheat(4, 0)", NULL, &res), 0);
	assert_string_equal(fake.calls, "heat:4/30 heat:8/0 ");
}

static void a_refusal_by_the_robot_is_an_error_the_script_may_catch(void **state)
{
	struct sup_script_result res;

	(void)state;
	fake.row_rc = -EBUSY;
	assert_aborted("ref", "row{amplitude = 110, freq = 1}",
		       NULL, "ref:1: row: the robot refused: Device or resource busy");
	setup(NULL);
	fake.row_rc = -EBUSY;
	assert_int_equal(run("ref", "local ok, e = pcall(row, {amplitude = 110, freq = 1})\n"
				    "assert(not ok and e:find('Device or resource busy'))\n", NULL, &res), 0);
	assert_int_equal(fake.aborts, 0);
}

static void a_failed_transition_is_a_script_error(void **state)
{
	(void)state;
	fake.mode_rc = -ETIMEDOUT;
	assert_aborted("m", "\n\nmode('aquatic')", NULL,
		       "m:3: mode: the transition to aquatic failed: Connection timed out");
}

/* ---- the sandbox --------------------------------------------------------- */

static void the_sandbox_has_no_os_io_require_debug_or_file_loading(void **state)
{
	static const struct {
		const char *text, *reason;
	} cases[] = {
		{"os.execute('touch /tmp/aalr-escaped')", "esc:1: attempt to index a nil value (global 'os')"},
		{"io.open('/etc/passwd')", "esc:1: attempt to index a nil value (global 'io')"},
		{"require('os')", "esc:1: attempt to call a nil value (global 'require')"},
		{"debug.getregistry()", "esc:1: attempt to index a nil value (global 'debug')"},
		{"package.loadlib('libc.so.6', 'system')", "esc:1: attempt to index a nil value (global 'package')"},
		{"dofile('/etc/passwd')", "esc:1: attempt to call a nil value (global 'dofile')"},
		{"loadfile('/etc/passwd')", "esc:1: attempt to call a nil value (global 'loadfile')"},
		{"collectgarbage('stop')", "esc:1: attempt to call a nil value (global 'collectgarbage')"},
		{"print('to stdout')", "esc:1: attempt to call a nil value (global 'print')"},
		{"local f = string.dump(print)", "esc:1: attempt to call a nil value (field 'dump')"},
		{"coroutine.wrap(print)", "esc:1: attempt to index a nil value (global 'coroutine')"},
		/* the bytes of a Lua 5.4 binary chunk: load takes text only */
		{"local f, e = load('\\27Lua\\x54\\0')\nerror(e, 0)", "attempt to load a binary chunk (mode is 't')"},
		{"local f, e = load('\\27Lua', 'x', 'b')\nerror(e, 0)", "attempt to load a binary chunk (mode is 't')"},
		{"load(function() return nil end)", "esc:1: load: the chunk must be a string (text only in scripts)"},
	};

	(void)state;
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		setup(NULL);
		assert_aborted("esc", cases[i].text, NULL, cases[i].reason);
	}
	assert_int_equal(access("/tmp/aalr-escaped", F_OK), -1);
}

static void text_load_still_works_in_its_own_environment(void **state)
{
	struct sup_script_result res;

	(void)state;
	assert_int_equal(run("ld", "local f = assert(load('return 1 + x', 'chunk', 't', {x = 41}))\n"
				   "assert(f() == 42)\n"
				   "assert(string.format('%d', 7) == '7' and table.concat({1, 2}) == '12')\n"
				   "assert(math.floor(2.5) == 2)\n", NULL, &res), 0);
}

static void a_string_rep_memory_bomb_ends_the_run_with_the_memory_limit(void **state)
{
	struct sup_script_config c = test_cfg();

	(void)state;
	c.mem_max_bytes = 8u << 20;
	assert_aborted("bomb", "local s = 'x'\n\nlocal big = string.rep(s, 1 << 30)", &c,
		       "bomb:3: memory limit of 8388608 bytes reached");
}

static void a_memory_bomb_caught_by_pcall_still_ends_the_run(void **state)
{
	struct sup_script_config c = test_cfg();

	(void)state;
	c.mem_max_bytes = 8u << 20;
	assert_aborted("bomb", "while true do\n  pcall(string.rep, 'x', 1 << 30)\nend", &c,
		       "bomb:2: memory limit of 8388608 bytes reached");
}

static void a_growing_table_ends_the_run_with_the_memory_limit(void **state)
{
	struct sup_script_config c = test_cfg();
	struct sup_script_result res;

	(void)state;
	c.mem_max_bytes = 1u << 20;
	assert_int_equal(run("grow", "local t = {}\nfor i = 1, 1e9 do t[i] = i end", &c, &res), -ECANCELED);
	assert_non_null(strstr(res.reason, "memory limit of 1048576 bytes reached"));
	assert_int_equal(fake.aborts, 1);
}

static void while_true_ends_at_the_instruction_limit(void **state)
{
	struct sup_script_config c = test_cfg();

	(void)state;
	c.max_instructions = 1000000;
	assert_aborted("loop", "local n = 0\nwhile true do n = n + 1 end", &c,
		       "loop:2: instruction limit of 1000000 reached");
}

static void pcall_cannot_catch_the_instruction_limit(void **state)
{
	struct sup_script_config c = test_cfg();
	struct sup_script_result res;

	(void)state;
	c.max_instructions = 1000000;
	assert_int_equal(run("loop", "while true do\n  pcall(function() while true do end end)\nend", &c, &res),
			 -ECANCELED);
	assert_non_null(strstr(res.reason, "instruction limit of 1000000 reached"));
	assert_int_equal(fake.aborts, 1);
}

/* string.find backtracks over every split of 40 a's among 20 "a*": the
 * matcher is C and never returns to the count hook. */
#define CATASTROPHIC "string.find(string.rep('a', 40), string.rep('a*', 20) .. 'b')"

static void a_catastrophic_pattern_is_stopped_by_the_wall_time_limit(void **state)
{
	struct sup_script_config c = test_cfg();
	struct sup_script_result res;

	(void)state;
	c.wall_max_s = 1.0;
	c.max_instructions = 1000000;
	assert_int_equal(run("pat", "log('before')\n" CATASTROPHIC "\nlog('after')", &c, &res), -ECANCELED);
	assert_string_equal(res.reason, "pat: wall-time limit of 1 s reached outside robot calls (stopped: a "
					"loop, or a library call such as a pattern match that did not return)");
	assert_string_equal(fake.abort_reason, res.reason);
	assert_int_equal(fake.aborts, 1);
	assert_string_equal(fake.calls, "log:before ");
	assert_true(res.wall_used_s >= 1.0);
}

static void waiting_on_the_robot_costs_no_wall_time(void **state)
{
	struct sup_script_config c = test_cfg();
	struct sup_script_result res;

	(void)state;
	/* the robot's clock runs at a tenth of real time: wait(0.6) lasts 6 s,
	 * more than the script's limit, all of it in wait() */
	fake.real_slow = true;
	c.wall_max_s = 5.0;
	c.poll_ms = 5;
	assert_int_equal(run("slow", "wait(0.6)", &c, &res), 0);
	assert_true(res.wall_used_s < 5.0);
}

static void syntax_errors_read_script_line(void **state)
{
	char err[256];
	const char *text = "mode('aquatic')\n\nx = = 1\n";

	(void)state;
	assert_int_equal(sup_script_check("syn.lua", text, strlen(text), NULL, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "syn.lua:3: unexpected symbol near '='");
	assert_aborted("syn.lua", text, NULL, "syn.lua:3: unexpected symbol near '='");
	assert_string_equal(fake.calls, "");
}

static void runtime_errors_read_script_line(void **state)
{
	(void)state;
	assert_aborted("err", "log('x')\nerror('boom')", NULL, "err:2: boom");
	setup(NULL);
	assert_aborted("err", "error({})", NULL, "err: error object is a table value");
}

/* ---- aborts -------------------------------------------------------------- */

static void an_abort_from_outside_calls_on_abort_once(void **state)
{
	struct sup_script_host h = host_of(&fake);
	struct sup_script_config c = test_cfg();
	struct sup_script *s;
	char err[256];
	const char *text = "log('going')\nwait(3600)\nlog('never')";

	(void)state;
	fake.step_ns = 0; /* the clock stands still: wait() never ends by itself */
	assert_int_equal(sup_script_start(&s, "ab", text, strlen(text), &h, &c, err, sizeof(err)), 0);
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	/* bounded: the child's first request arrives, then the wait is pending */
	while (strstr(fake.calls, "log:going") == NULL && aalr_ms_since(&t0) < 30000) {
		struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

		poll(&p, 1, 100);
		assert_int_equal(sup_script_step(s), 1);
	}
	assert_string_equal(fake.calls, "log:going ");
	assert_int_equal(sup_script_step(s), 1);
	assert_int_equal(sup_script_abort(s, "operator: abort"), 0);
	assert_int_equal(sup_script_step(s), 0);
	assert_int_equal(sup_script_abort(s, "again"), -EALREADY);
	assert_int_equal(sup_script_result(s)->state, SUP_SCRIPT_ABORTED);
	assert_string_equal(sup_script_result(s)->reason, "operator: abort");
	sup_script_free(s);
	assert_int_equal(fake.aborts, 1);
	assert_string_equal(fake.abort_reason, "operator: abort");
}

/* The test process's only child: the script's process. */
static pid_t only_child(void)
{
	char path[64], buf[256] = "";

	snprintf(path, sizeof(path), "/proc/self/task/%d/children", getpid());
	FILE *fp = fopen(path, "r");

	if (!fp)
		return -1;
	if (!fgets(buf, sizeof(buf), fp))
		buf[0] = '\0';
	fclose(fp);
	return (pid_t)atoi(buf);
}

static void a_script_process_that_dies_aborts_the_run_once(void **state)
{
	struct sup_script_host h = host_of(&fake);
	struct sup_script *s;
	char err[256];
	struct timespec t0;
	const char *text = "log('up')\nwait(3600)";

	(void)state;
	fake.step_ns = 0;
	assert_int_equal(sup_script_start(&s, "die", text, strlen(text), &h, NULL, err, sizeof(err)), 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (strstr(fake.calls, "log:up") == NULL && aalr_ms_since(&t0) < 30000) {
		struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

		poll(&p, 1, 100);
		sup_script_step(s);
	}
	/* the wait(3600) is pending: the next request, on the standing clock */
	while (sup_script_timeout_ms(s) != 10 && aalr_ms_since(&t0) < 30000) {
		struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

		poll(&p, 1, 100);
		sup_script_step(s);
	}
	assert_int_equal(sup_script_timeout_ms(s), 10);
	pid_t child = only_child();

	assert_true(child > 0);
	assert_int_equal(kill(child, SIGKILL), 0);
	/* bounded: the socket's end arrives once the kernel has torn it down */
	while (sup_script_step(s) && aalr_ms_since(&t0) < 30000) {
		struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

		poll(&p, 1, 100);
	}
	assert_int_equal(sup_script_result(s)->state, SUP_SCRIPT_ABORTED);
	assert_string_equal(sup_script_result(s)->reason,
			    "die: the script's process died (signal 9) without a result");
	sup_script_free(s);
	assert_int_equal(fake.aborts, 1);
	assert_int_equal(only_child(), 0);
}

static void freeing_a_running_script_aborts_it_once(void **state)
{
	struct sup_script_host h = host_of(&fake);
	struct sup_script *s;
	char err[256];

	(void)state;
	assert_int_equal(sup_script_start(&s, "fr", "wait(10)", 8, &h, NULL, err, sizeof(err)), 0);
	sup_script_free(s);
	assert_int_equal(fake.aborts, 1);
	assert_string_equal(fake.abort_reason, "freed while running");
}

static void a_successful_run_never_calls_on_abort(void **state)
{
	struct sup_script_result res;

	(void)state;
	assert_int_equal(run("ok", "local x = 1", NULL, &res), 0);
	assert_int_equal(fake.aborts, 0);
	assert_int_equal(res.requests, 0);
}

/* The supervisor dies (kill -9): its script's process dies with it. */
static void the_script_dies_with_its_supervisor(void **state)
{
	int sv[2];

	(void)state;
	assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
	pid_t sup = fork();

	assert_true(sup >= 0);
	if (sup == 0) {
		/* the supervisor: starts a script that loops on wait(), reports
		 * its own pid tree through the socket, then serves forever */
		struct sup_script_host h = host_of(&fake);
		struct sup_script *s;
		char err[256];

		close(sv[0]);
		/* bounded even if the test fails before its kill: SIGALRM ends
		 * this process, and PR_SET_PDEATHSIG its script */
		alarm(120);
		fake.step_ns = 0;
		if (sup_script_start(&s, "orphan", "log('up')\nwait(1)", 17, &h, NULL, err, sizeof(err)))
			_exit(2);
		for (;;) {
			struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

			poll(&p, 1, 100);
			sup_script_step(s);
			if (strstr(fake.calls, "log:up") && write(sv[1], "R", 1) != 1)
				_exit(3);
			if (strstr(fake.calls, "log:up"))
				fake.calls[0] = '\0';
		}
	}
	close(sv[1]);
	char c = 0;
	struct pollfd p = {.fd = sv[0], .events = POLLIN};

	/* positive readiness: the script's first request was served */
	assert_int_equal(poll(&p, 1, 30000), 1);
	assert_int_equal(read(sv[0], &c, 1), 1);
	assert_int_equal(c, 'R');
	/* the script's process is the supervisor's only child: find it */
	char path[64], buf[4096];

	snprintf(path, sizeof(path), "/proc/%d/task/%d/children", sup, sup);
	FILE *fp = fopen(path, "r");

	assert_non_null(fp);
	assert_non_null(fgets(buf, sizeof(buf), fp));
	fclose(fp);
	pid_t child = (pid_t)atoi(buf);

	assert_true(child > 0);
	assert_int_equal(kill(sup, SIGKILL), 0);
	int status = aalr_reap_bounded(sup, 30000);

	assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
	close(sv[0]);
	/* reparented and killed by PR_SET_PDEATHSIG: gone within the bound */
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	snprintf(path, sizeof(path), "/proc/%d/stat", child);
	bool gone = false;

	while (!gone && aalr_ms_since(&t0) < 30000) {
		fp = fopen(path, "r");
		if (!fp) {
			gone = true;
			break;
		}
		/* a zombie waiting for its new parent counts as gone */
		gone = fgets(buf, sizeof(buf), fp) && strstr(buf, ") Z ");
		fclose(fp);
		if (!gone) {
			struct timespec tick = {0, 10 * 1000 * 1000};

			nanosleep(&tick, NULL);
		}
	}
	assert_true(gone);
}

static void start_refuses_a_missing_callback_and_a_bad_config(void **state)
{
	struct sup_script_host h = host_of(&fake);
	struct sup_script_config c = test_cfg();
	struct sup_script *s = NULL;
	char err[256];

	(void)state;
	h.on_abort = NULL;
	assert_int_equal(sup_script_start(&s, "x", "", 0, &h, NULL, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "script: every host callback must be set");
	h = host_of(&fake);
	c.wall_max_s = NAN;
	assert_int_equal(sup_script_start(&s, "x", "", 0, &h, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "script: wall_max_s must be in (0, 86400]");
	c = test_cfg();
	c.heat_max_c = INFINITY;
	assert_int_equal(sup_script_start(&s, "x", "", 0, &h, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "script: heat_max_c must be in (0, 100]");
	assert_int_equal(sup_script_start(&s, "", "", 0, &h, NULL, err, sizeof(err)), -EINVAL);
	assert_null(s);
	assert_int_equal(fake.aborts, 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup(every_api_call_reaches_the_host_in_order_with_its_arguments, setup),
		cmocka_unit_test_setup(wait_runs_on_the_hosts_clock, setup),
		cmocka_unit_test_setup(a_trial_rows_settles_measures_and_returns_its_record, setup),
		cmocka_unit_test_setup(the_quick_protocol_parses_and_runs_its_corners_then_the_best_two, setup),
		cmocka_unit_test_setup(the_full_protocol_runs_1680_trials_in_its_documented_order, setup),
		cmocka_unit_test_setup(a_sweep_says_trial_k_of_n_and_its_time_left_before_each_trial, setup),
		cmocka_unit_test_setup(a_progress_message_out_of_range_is_refused, setup),
		cmocka_unit_test_setup(bad_arguments_raise_script_line_errors_naming_the_argument, setup),
		cmocka_unit_test_setup(a_zone_is_a_whole_number_written_either_way, setup),
		cmocka_unit_test_setup(a_refusal_by_the_robot_is_an_error_the_script_may_catch, setup),
		cmocka_unit_test_setup(a_failed_transition_is_a_script_error, setup),
		cmocka_unit_test_setup(the_sandbox_has_no_os_io_require_debug_or_file_loading, setup),
		cmocka_unit_test_setup(text_load_still_works_in_its_own_environment, setup),
		cmocka_unit_test_setup(a_string_rep_memory_bomb_ends_the_run_with_the_memory_limit, setup),
		cmocka_unit_test_setup(a_memory_bomb_caught_by_pcall_still_ends_the_run, setup),
		cmocka_unit_test_setup(a_growing_table_ends_the_run_with_the_memory_limit, setup),
		cmocka_unit_test_setup(while_true_ends_at_the_instruction_limit, setup),
		cmocka_unit_test_setup(pcall_cannot_catch_the_instruction_limit, setup),
		cmocka_unit_test_setup(a_catastrophic_pattern_is_stopped_by_the_wall_time_limit, setup),
		cmocka_unit_test_setup(waiting_on_the_robot_costs_no_wall_time, setup),
		cmocka_unit_test_setup(syntax_errors_read_script_line, setup),
		cmocka_unit_test_setup(runtime_errors_read_script_line, setup),
		cmocka_unit_test_setup(an_abort_from_outside_calls_on_abort_once, setup),
		cmocka_unit_test_setup(a_script_process_that_dies_aborts_the_run_once, setup),
		cmocka_unit_test_setup(freeing_a_running_script_aborts_it_once, setup),
		cmocka_unit_test_setup(a_successful_run_never_calls_on_abort, setup),
		cmocka_unit_test_setup(the_script_dies_with_its_supervisor, setup),
		cmocka_unit_test_setup(start_refuses_a_missing_callback_and_a_bad_config, setup),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
