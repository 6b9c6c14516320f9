/* SPDX-License-Identifier: MIT */
/*
 * `aalr top`: a live terminal view of the robot. aalr_top_main() is called by
 * hmi/aalr's dispatcher with argv[0] the command's name ("top"); it follows
 * common/aalr_cli.h (usage errors: one line, exit 2; failures: exit 1) and
 * returns the exit code. [init]
 *
 * It only looks: aalr-rt's status block through a read-only mapping (the
 * client's viewer role, no ring taken, the lease untouched) and, when the
 * supervisor runs, its control socket (status and trials a refresh, the
 * events topic), every call bounded. It refreshes a few times a second.
 *
 * The rest of this header is the model of what is shown, pure and
 * OS-free so it is tested without a terminal: the caller fills a
 * struct aalr_top_sup from the socket, hands it with a status record to
 * aalr_top_model_build(), and draws the lines it gets. The model keeps what
 * one record cannot say: each zone's phase (a joint cooled below the
 * melting point stays liquid, supercooled, until it reaches the nucleation
 * temperature) and its heating rate, for the time left to the target.
 * [any]: no allocation, no system call.
 */
#ifndef AALR_TOP_H
#define AALR_TOP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"

int aalr_top_main(int argc, char **argv);

#define AALR_TOP_COLS 160u  /* a line's bytes, NUL included; wider terminals see blanks */
#define AALR_TOP_LINES 40u
#define AALR_TOP_EVENTS 8u  /* the last events kept and shown */

enum aalr_top_attr {
	AALR_TOP_PLAIN = 0,
	AALR_TOP_TITLE = 1, /* a heading */
	AALR_TOP_WARN = 2,  /* something to look at: degraded, stale, not running */
	AALR_TOP_BAD = 3,   /* a fault */
};

struct aalr_top_line {
	char text[AALR_TOP_COLS];
	uint8_t attr; /* enum aalr_top_attr */
};

/* What the supervisor said, as the socket part fills it. */
struct aalr_top_sup {
	bool up;                       /* answered the last status call */
	char why[AALR_TOP_COLS];       /* !up: why, e.g. "aalr-supervisor is not running
					* (no socket at PATH)" */
	char mode[24];                 /* "aerial", "to-aquatic", ... */
	bool script;                   /* a script runs */
	char script_name[64];          /* from its "script: started NAME" line; "" unknown */
	uint32_t trials;               /* trials finished in this session (the trials call) */
	char last_trial[AALR_TOP_COLS];/* the last one, summarised; "" none */
	char events[AALR_TOP_EVENTS][AALR_TOP_COLS]; /* ring, oldest overwritten */
	uint32_t n_events;             /* events received so far (the ring's head) */
	/* Progress, from the last status (shown only while up; each part
	 * false when the status had none or one out of shape): */
	bool sweep;                    /* a script's sweep{} runs */
	uint32_t sweep_done;           /* its trials finished, 0 .. sweep_total */
	uint32_t sweep_total;          /* its trials, at least 1 */
	double sweep_left_s;           /* the script's estimate of the seconds left */
	char sweep_label[64];          /* the trial under way, as sent (the model
					* blanks control bytes) */
	bool has_zone_left[AALR_ABI_MAX_ZONES];
	double zone_left_s[AALR_ABI_MAX_ZONES]; /* the thermal model's seconds to each
						 * zone's target at full power */
	bool has_melt_left;
	double melt_left_s;            /* to_aquatic: the model's seconds until every
					* zone is melted, the dwell not included */
	bool has_melt_dwell;
	double melt_dwell_s;           /* the dwell held after it */
};

/* Add @text (an event or a supervisor line, clipped) to @s's ring; a
 * "script: started NAME" line also sets script_name. [any] */
void aalr_top_sup_event(struct aalr_top_sup *s, const char *text);

/*
 * The machine's steal time: what the hypervisor took from every CPU, from
 * /proc/stat's cpu line (its 8th counter, the sum over the CPUs, in ticks
 * of USER_HZ, sysconf(_SC_CLK_TCK)). The caller reads the file at each
 * refresh and hands the count to aalr_top_steal_sample(); the loop line
 * shows the last interval's steal in ms per s and the total since the
 * first sample. A tick is 10 ms at USER_HZ 100, so a refresh's figure is
 * coarse and says nothing about one late wake.
 */
struct aalr_top_steal {
	uint32_t tick_hz;     /* USER_HZ; 0: not initialised, nothing is counted */
	bool have;            /* a sample taken: last_ticks, last_ns hold it */
	uint64_t last_ticks;
	int64_t last_ns;      /* CLOCK_MONOTONIC */
	double ms_per_s;      /* over the last interval; NaN: no data for it */
	uint64_t total_ticks; /* since the first sample, a step backwards left out */
};

/*
 * The steal counter of @text, the first @len bytes of /proc/stat (need not
 * be NUL-terminated). 0 and *@steal_ticks, or -EINVAL when the first line
 * is not a whole "cpu " line (up to its newline) of at least 8 decimal
 * counters of 64 bits: then *@steal_ticks is untouched. [any]
 */
int aalr_top_steal_parse(const char *text, size_t len, uint64_t *steal_ticks);

/* Start @s for ticks of @tick_hz a second; 0, or -EINVAL (@tick_hz not in
 * 1 .. 1000000, e.g. sysconf's -1: @s untouched). [any] */
int aalr_top_steal_init(struct aalr_top_steal *s, long tick_hz);

/*
 * Take the count @ticks read at @now_ns. The interval since the last
 * sample gets its steal in ms per s and adds to the total; a count below
 * the last (a CPU gone offline takes its share with it) is no data for
 * the interval and the new baseline; the first sample, or one at the same
 * time as the last, has no interval (ms_per_s NaN). [any]
 */
void aalr_top_steal_sample(struct aalr_top_steal *s, uint64_t ticks, int64_t now_ns);

/* This refresh had no reading (the file unreadable, its line refused): no
 * data for it; the next sample measures from the last good one. [any] */
void aalr_top_steal_none(struct aalr_top_steal *s);

enum aalr_top_phase {
	AALR_TOP_PHASE_UNKNOWN = 0,
	AALR_TOP_PHASE_SOLID = 1,
	AALR_TOP_PHASE_LIQUID = 2,      /* at or above the melting point */
	AALR_TOP_PHASE_SUPERCOOLED = 3, /* liquid below it, above nucleation */
};

struct aalr_top_model {
	double melt_c, nucleation_c;
	uint8_t phase[AALR_ABI_MAX_ZONES];       /* enum aalr_top_phase */
	double rate_c_s[AALR_ABI_MAX_ZONES];     /* smoothed dT/dt, NaN before two samples */
	int32_t last_temp_mc[AALR_ABI_MAX_ZONES];
	int64_t last_mono_ns[AALR_ABI_MAX_ZONES];/* when last_temp_mc was taken, 0 none */
	struct aalr_top_steal steal;             /* tick_hz 0 until the caller's
						  * aalr_top_steal_init() */
	struct aalr_top_line lines[AALR_TOP_LINES];
	uint32_t n_lines;
};

/*
 * Start @m for joints melting at @melt_c that freeze when supercooled to
 * @nucleation_c ([supervisor] melt_c and nucleation_c). 0, or -EINVAL
 * (either not finite, or nucleation_c not below melt_c: @m untouched). [any]
 */
int aalr_top_model_init(struct aalr_top_model *m, double melt_c, double nucleation_c);

/*
 * Rebuild @m->lines from @st (NULL: aalr-rt is not attached, @rt_why says
 * why) and @sup (NULL: no supervisor information) as seen at @now_mono_ns
 * (CLOCK_MONOTONIC, to judge the status's age). Every number of the record
 * is shown as it is, bounded first: an n_arms or n_zones above the ABI's
 * maximum is clipped, a temperature outside the sensors' range (or the
 * "none" marker) shows as "-", a reason without its NUL is cut. A zone's
 * time to its target is the supervisor's thermal model's when it has one
 * ("~N s (model)"), else the observed heating rate's ("~N s (rate)"); the
 * sweep under way and the melt's time left get a line each. Returns the
 * number of lines. [any]
 */
uint32_t aalr_top_model_build(struct aalr_top_model *m, const struct aalr_abi_status *st,
			      const char *rt_why, const struct aalr_top_sup *sup,
			      int64_t now_mono_ns);

#endif
