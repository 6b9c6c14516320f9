/* SPDX-License-Identifier: MIT */
/*
 * sup_probe: the stiffness probe (the paper's test, done with the servo),
 * stepped by the supervisor's loop while modes is in TO_AERIAL.PROBING.
 * Pure: no clock, no I/O; it reads the status samples it is given and
 * hands back the setpoints to push.
 *
 * Every arm at once (HOME moves them all): from the held stroke angle
 * held_deg the arms go to held + p (the preload, on the deflection's side),
 * settle, and the present current and angle are averaged over measure_s;
 * then held + d, the same; then HOME back to held. Per arm
 *
 *	K_J = k_t (|I|(d) - |I|(p)) / |theta(d) - theta(p)|
 *
 * from the status's present_mdeg and current_ma, |I| averaged per sample
 * (the servo's frame: a mounting direction changes both signs). Two
 * deflections on one side, not one from the hold: the servo's Present
 * Current is |tau|/k_t plus its no-load current, with the torque's sign,
 * and a gravity or preload adds a constant; all of it cancels in the
 * difference. The magnitude, because near zero torque (a liquid joint at
 * the preload) the sign flips from sample to sample while |I| does not
 * (models.md 3, "The stiffness probe"). On the robot the joints need the
 * stiffness fixture (aalr-sim: clamp on): a free arm loads the servo by
 * K_J/3, under one current unit.
 *
 * A step is taken as done when RT counted a setpoint applied, holds, and
 * every arm's goal_mdeg is the step away from its goal at begin: so the
 * arms must hold at held_deg when the probe begins (else it times out).
 *
 * An arm whose angle moved less than half the step, or with no valid reply
 * in a window, has K_J NaN: not rigid. The probe assumes it is the only
 * sender of setpoints while it runs (modes pushes none in PROBING): it
 * knows its HOME was taken from the status's setpoints_applied counter.
 *
 * One thread owns a struct sup_probe; nothing here locks or allocates.
 */
#ifndef SUP_PROBE_H
#define SUP_PROBE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"
#include "modes.h" /* struct modes_probe */

struct sup_probe_config {
	double deflection_deg;   /* the commanded step from the held angle (10) */
	double settle_s;         /* wait after each step before measuring (0.5) */
	double measure_s;        /* average present current and angle over this (0.5) */
	double timeout_s;        /* the whole probe (30) */
	double rigid_nm_rad;     /* every arm's K_J at least this: rigid (0.03) */
	double kt_nm_a;          /* the servo's torque per ampere (1.408) */
	double held_deg;         /* the stroke angle the arms hold (modes' home_centre_deg, 0) */
	double preload_deg;      /* the first step, on the deflection's side (1) */
};

/*
 * The defaults, and why. deflection 10 deg: aalr-rt's HOME takes a centre
 * within its envelope's +-10 deg (centre_max_abs_deg), so from a hold at 0
 * this is the widest step there is; preload 1 deg fixes the torque's sign
 * (and with it the no-load current's) before the first reading. One
 * Present Current unit (2.69 mA, 3.8 mN m) over the 9 deg between the two
 * readings is 0.024 N m/rad, the probe's resolution. rigid 0.03 N m/rad:
 * K_J at liquid fraction 0.23 in the thermal model's table (solid 0.0537,
 * half 0.0161, liquid 0.0056), near the middle. A solid joint at 10 deg
 * carries 0.009 N m, under its 0.029 N m yield moment. k_t 1.408 N m/A: the
 * XW540-T140-R's 6.9 N m stall at 4.9 A (docs/models.md 4). [any]
 */
void sup_probe_config_default(struct sup_probe_config *c);

/* 0, or -EINVAL with the reason in @err: deflection 1..15 deg either sign,
 * preload 0.1 deg .. half the deflection, settle 0..10 s, measure
 * 0.01..10 s, timeout up to 600 s and longer than two settles and
 * measures, rigid (0, 10] N m/rad, k_t (0, 10] N m/A, held and held +
 * deflection within +-90 deg (aalr-rt refuses a HOME outside its own
 * envelope: the probe then ends with -EIO). NaN and Inf fail. [init] */
int sup_probe_config_check(const struct sup_probe_config *c, char *err, size_t errlen);

#define SUP_PROBE_LEVELS 2

/* All state inline: no allocation. Read through the functions below. */
struct sup_probe {
	struct sup_probe_config cfg;
	uint32_t n_arms;
	uint32_t phase;          /* internal */
	uint32_t level;          /* 0 the preload, 1 the deflection, 2 the way back */
	int result;              /* 0 running or done, else the error it ended with */
	const char *failure;     /* why it ended with an error (static) */
	int64_t begin_ns, timeout_ns;
	uint64_t applied0, rejected0; /* the status's counters when the HOME was pushed */
	int64_t window_ns;       /* settle: from the hold; measure: the window's start */
	uint64_t last_cycles;    /* a status counted once */
	int32_t held_goal_mdeg[AALR_ABI_MAX_ARMS]; /* each arm's goal at begin */
	uint32_t n[SUP_PROBE_LEVELS][AALR_ABI_MAX_ARMS];
	double sum_ma[SUP_PROBE_LEVELS][AALR_ABI_MAX_ARMS];
	double sum_mdeg[SUP_PROBE_LEVELS][AALR_ABI_MAX_ARMS];
};

/* [any] Start on the arms as @st shows them (torque on, holding); 0, -EINVAL (config), -EAGAIN (an arm not holding). */
int sup_probe_begin(struct sup_probe *p, const struct sup_probe_config *c, const struct aalr_abi_status *st, int64_t now_ns);

enum { SUP_PROBE_WAIT = 0, SUP_PROBE_PUSH = 1, SUP_PROBE_DONE = 2 };

/* [any] Once per loop tick with the latest status: SUP_PROBE_PUSH = push *sp (a fully filled aalr_abi_setpoint, seq/sent_mono_ns left to the pusher) now, SUP_PROBE_WAIT = nothing to do, SUP_PROBE_DONE = finished (arms back at the held angle); -ETIMEDOUT, -EIO (a fault in the status) — the probe is over either way. */
int sup_probe_step(struct sup_probe *p, const struct aalr_abi_status *st, int64_t now_ns, struct aalr_abi_setpoint *sp);
/*
 * Also -EIO when RT refused the probe's HOME (setpoints_rejected moved),
 * an arm's torque went off, or the arms left the hold while measured.
 * After an error every further call returns it again and pushes nothing;
 * the arms may be left deflected (at most the deflection from held).
 */

/* [any] After DONE: K_J per arm (feeds modes' MODES_IN_PROBE), every arm rigid or not, and a one-line reason ("arm 2: K_J 0.004 N*m/rad < 0.03: not rigid"). 0 or -EAGAIN (not done). */
int sup_probe_result(const struct sup_probe *p, struct modes_probe *res, bool *rigid, char *why, size_t whylen);

/* [any] Why the probe ended with an error ("timed out waiting for the hold
 * at the deflection"), a static string; "" while running or after DONE. */
const char *sup_probe_failure(const struct sup_probe *p);

#endif /* SUP_PROBE_H */
