/* SPDX-License-Identifier: MIT */
/*
 * tsafe: the heater's safety checks. Any trip turns the heater off from
 * then on, latches a fault and keeps what tripped it, the setting it broke
 * and, for HEATING_FAILED, the reason.
 *
 *   invalid               a reading, the ambient, the duty, the target or
 *                         the medium not a finite, valid value
 *   min/max temperature   a reading outside [min_c, max_c]
 *   stale sensor          the sample older than stale_ns
 *   heating failed        the reading below what a working heater must
 *                         have reached (tobserve: the VSJ at the applied
 *                         duty, the lowest credible heater power, the
 *                         medium's highest credible loss, its latent heat)
 *                         by more than fail_margin_c for fail_ns. The melt
 *                         plateau is legitimate only as long as the latent
 *                         heat at the applied power explains it; a plateau
 *                         elsewhere, a fall while heating, or a reading
 *                         that tracks the medium fall below the bound.
 *   runaway               once at the target (within 0.5 degC: reached,
 *                         re-armed by any target change), below it by more than
 *                         runaway_hyst_c for runaway_ns while *not*
 *                         heating hard (heating hard below the target is
 *                         the observer's to judge)
 *   disagreement          two fresh sensors more than disagree_c apart for
 *                         disagree_ns
 *   lease                 no tsafe_renew() (fresh PID output) for lease_ns;
 *                         checked every RT cycle by tsafe_check_cycle()
 *
 * The medium is the supervisor's and may change a little before the joint
 * does (reported in air while still wet): for medium_grace_ns after a change
 * the bound takes the lossier of the two.
 *
 * Not a fault: "target unreachable", a working heater at its maximum below
 * the target, no longer rising (in 20 degC still water full power holds the
 * gallium near 29.4 degC). The heater stays on (it keeps supercooled
 * gallium from nucleating, models.md 3); tsafe_unreachable() tells the
 * supervisor.
 *
 * A reset is refused while an instantaneous cause persists, and after a
 * min/max trip until the reading is back inside [min_c + reset_hyst_c,
 * max_c - reset_hyst_c]; the history checks restart from the reset.
 * No allocation, no formatting on the RT path: tsafe_describe() formats.
 * [rt] except tsafe_config_default(), tsafe_init() and tsafe_describe().
 */
#ifndef TSAFE_H
#define TSAFE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "tobserve.h"

enum tsafe_fault {
	TSAFE_OK = 0,
	TSAFE_MIN_TEMP,
	TSAFE_MAX_TEMP,
	TSAFE_STALE,
	TSAFE_HEATING_FAILED,
	TSAFE_RUNAWAY,
	TSAFE_DISAGREE,
	TSAFE_LEASE,
	TSAFE_INVALID,
};

struct tsafe_config {
	double min_c, max_c;
	double target_margin_c;  /* targets in [min_c, max_c - target_margin_c] */
	double reset_hyst_c;
	int64_t stale_ns;
	double fail_margin_c;    /* reading below the observer's bound by more */
	int64_t fail_ns;         /* ... for this long: HEATING_FAILED */
	double melt_band_c;      /* a plateau within melt_c +- band is the melt */
	double runaway_hyst_c;
	int64_t runaway_ns;
	int64_t unreachable_ns;  /* at the maximum, not rising, this long */
	double disagree_c;
	int64_t disagree_ns;
	int64_t lease_ns;
	int64_t medium_grace_ns; /* after a medium change the lossier one counts */
	double ambient_margin_c; /* the bound takes the ambient this much colder */
	struct tobserve_config model;
};

struct tsafe_input {
	int64_t now_ns;
	double temp_c;
	int64_t age_ns;          /* of temp_c's sample */
	bool redundant;          /* a second sensor on the same zone */
	double temp2_c;
	int64_t age2_ns;
	double target_c;         /* 0: heating off, nothing to hold */
	double duty;             /* applied since the last check (the PID's) */
	double duty_max;         /* the PID's out_max; 0 is taken as 1 */
	enum tobserve_medium medium; /* the supervisor's: air, still water, rowing */
	double ambient_c;        /* of that medium */
	double supply_v;         /* at the heater's supply while it conducts; 0:
				  * not measured (the bound then assumes the
				  * lowest pack, model.heater_w) */
};

#define TSAFE_HIST 4

struct tsafe {
	struct tsafe_config cfg;
	enum tsafe_fault fault;
	double value, limit;     /* what tripped, and the setting it broke */
	const char *reason;      /* HEATING_FAILED's, static */
	int64_t lease_ns;        /* last renewal */
	struct tobserve obs;
	int64_t last_ns;         /* last check; 0 with !primed */
	bool primed;
	double bound_c;          /* the observer's, at the last check */
	int64_t below_since;     /* 0: not below the bound */
	double hist_c[TSAFE_HIST];  /* a reading each second, for the slope */
	unsigned hist_n;         /* seconds recorded since the restart */
	int64_t hist_ns;         /* when the last one was taken */
	double slope_c_s;        /* over the last TSAFE_HIST - 1 s */
	double target_c;         /* the target the history belongs to */
	bool at_target;
	int64_t low_since;       /* runaway: below the band, not heating hard */
	int64_t flat_since;      /* unreachable: at the maximum, not rising */
	bool unreachable;
	int64_t disagree_since;
	enum tobserve_medium medium, medium_before; /* reported now, and before the change */
	int64_t medium_ns;       /* when it changed */
};

/* The VSJ's defaults, each derived in tsafe.c; the config file's start. [any] */
void tsafe_config_default(struct tsafe_config *cfg);

/* 0 or -EINVAL: non-finite or crossed limits, non-positive times or
 * margins, an invalid model (tobserve_init()), with the broken rule in
 * *@why (static; @why may be NULL), for the config file's loader to name.
 * Nothing changes on -EINVAL. [init] */
int tsafe_init(struct tsafe *s, const struct tsafe_config *cfg, int64_t now_ns, const char **why);

/* 0, or -EINVAL when @target_c is not within [min_c, max_c -
 * target_margin_c] (NaN and Inf are not), with the reason in *@why (static;
 * @why may be NULL). The controller answers a setpoint with it and keeps
 * the current target. [any] */
int tsafe_target_check(const struct tsafe_config *cfg, double target_c, const char **why);

/* A fresh PID output: the lease runs again from @now_ns. [rt] */
void tsafe_renew(struct tsafe *s, int64_t now_ns);

/* Every RT cycle: the lease. True when the heater may be on. [rt] */
bool tsafe_check_cycle(struct tsafe *s, int64_t now_ns);

/* At the PID rate: every check on @in. True when the heater may be on;
 * false once anything tripped (latched until tsafe_reset()). [rt] */
bool tsafe_check(struct tsafe *s, const struct tsafe_input *in);

/* Clear the fault: 0, or -EBUSY while its cause persists in @in. [rt] */
int tsafe_reset(struct tsafe *s, const struct tsafe_input *in);

enum tsafe_fault tsafe_fault(const struct tsafe *s);

/* A working heater at its maximum, below the target, no longer rising. [rt] */
bool tsafe_unreachable(const struct tsafe *s);

/* The observer's least expected reading at the last check. [rt] */
double tsafe_bound_c(const struct tsafe *s);

/* One line naming the check, the value and its setting ("max_temp: 61.2
 * degC above max_c 60.0 degC"), "ok" when clear. Returns @buf. [init/any] */
const char *tsafe_describe(const struct tsafe *s, char *buf, size_t len);

#endif /* TSAFE_H */
