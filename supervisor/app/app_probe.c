/* SPDX-License-Identifier: MIT */
/* The stiffness probe in the loop: started by the mode machine (its
 * probe_wanted, in TO_AERIAL.PROBING) or by a script's probe_stiffness()
 * (in AERIAL), stepped once per tick on the status just read, each
 * setpoint it asks for pushed with the ring's next seq. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aalr_err.h"
#include "aalr_time.h"
#include "app_internal.h"

int sup_app_probe_config(struct sup_probe_config *out, const struct aalr_conf_supervisor *s,
			 char *err, size_t errlen)
{
	struct sup_probe_config c;
	char why[200];

	sup_probe_config_default(&c);
	c.deflection_deg = s->probe_deflection_deg;
	c.settle_s = s->probe_settle_s;
	c.measure_s = s->probe_measure_s;
	c.kt_nm_a = s->probe_kt_nm_a;
	c.rigid_nm_rad = s->probe_rigid_nm_rad;
	c.held_deg = s->home_centre_deg; /* modes homes the arms there before PROBING */
	/* The probe's own bound ends it (with its reason) before the machine's
	 * probe_timeout_s would fault it with none. */
	c.timeout_s = 0.9 * s->probe_timeout_s;
	if (!(c.timeout_s <= 600))
		c.timeout_s = 600;
	if (sup_probe_config_check(&c, why, sizeof(why)) != 0)
		return aalr_fail(err, errlen, -EINVAL, "supervisor.probe_*: %s", why);
	*out = c;
	return 0;
}

static void say_result(struct sup_app *a, const struct modes_probe *res, bool rigid,
		       const char *why)
{
	char text[256];
	size_t n = 0;

	text[0] = '\0';
	for (uint32_t i = 0; i < res->n_arms && n < sizeof(text); i++)
		n += (size_t)snprintf(text + n, sizeof(text) - n, "%sarm %" PRIu32 " %.4f",
				      i ? ", " : "", i + 1, res->k_nm_rad[i]);
	sup_app__say(a, "probe", "K_J (N m/rad): %s; %s%s%s", text, rigid ? "rigid" : "not rigid",
		     why[0] ? ": " : "", why);
}

/* A script's answer: the weakest arm (NaN when any arm has none). */
static double weakest(const struct modes_probe *res)
{
	double k = INFINITY;

	for (uint32_t i = 0; i < res->n_arms; i++)
		k = isnan(res->k_nm_rad[i]) || isnan(k) ? NAN : fmin(k, res->k_nm_rad[i]);
	return res->n_arms ? k : NAN;
}

static void finish(struct sup_app *a, int rc, int64_t now)
{
	struct modes_probe res = {.n_arms = a->st.n_arms};
	bool rigid = false;
	char why[160] = "";
	enum sup_app__probe_owner owner = a->probe_owner;

	a->probe_owner = SUP_APP__PROBE_NONE;
	if (rc == SUP_PROBE_DONE && sup_probe_result(&a->probe, &res, &rigid, why, sizeof(why)) == 0) {
		say_result(a, &res, rigid, why);
	} else {
		/* Failed: no K_J, so no arm is rigid (the machine faults on it now). */
		for (uint32_t i = 0; i < res.n_arms && i < AALR_ABI_MAX_ARMS; i++)
			res.k_nm_rad[i] = NAN;
		const char *f = a->probe_started ? sup_probe_failure(&a->probe) : "";

		if (!f || !f[0])
			f = rc == -ETIMEDOUT ? "the arms did not hold at the held angle in time"
					     : strerror(rc < 0 ? -rc : EPROTO);
		sup_app__say(a, "probe", "failed: %s", f);
	}
	if (owner == SUP_APP__PROBE_MODES) {
		struct modes_input in = {.kind = MODES_IN_PROBE, .now_ns = now, .probe = res};

		(void)modes_feed(&a->m, &in, &a->out);
		sup_app__handle_out(a);
		return;
	}
	a->probe_rc = rc == SUP_PROBE_DONE ? 1 : rc < 0 ? rc : -EPROTO;
	a->probe_k = weakest(&res);
	a->probe_rigid = rigid;
}

/* Begin once the arms hold (the status a tick after the HOME may not show
 * it yet: -EAGAIN is tried again at the next tick). */
static int begin(struct sup_app *a, int64_t now)
{
	int rc = sup_probe_begin(&a->probe, &a->cfg.probe, &a->st, now);

	if (rc == 0)
		a->probe_started = true;
	return rc;
}

void sup_app__probe_tick(struct sup_app *a)
{
	struct aalr_abi_setpoint sp;
	int64_t now = aalr_mono_ns();
	int rc;

	if (a->probe_owner == SUP_APP__PROBE_NONE)
		return;
	if (a->probe_owner == SUP_APP__PROBE_MODES && a->m.state != MODES_TO_AERIAL_PROBING) {
		/* a fault, an emergency stop or a timeout took the machine away */
		sup_app__say(a, "probe", "abandoned: the mode is %s", modes_state_name(a->m.state));
		a->probe_owner = SUP_APP__PROBE_NONE;
		return;
	}
	if (!a->have_status)
		return;
	if (!a->probe_started) {
		rc = begin(a, now);
		if (rc == -EAGAIN && now - a->probe_wanted_ns < (int64_t)(a->cfg.probe.timeout_s * 1e9))
			return;
		if (rc != 0) {
			finish(a, rc == -EAGAIN ? -ETIMEDOUT : rc, now);
			return;
		}
		sup_app__say(a, "probe", "begins: %g deg from %g deg, every arm", a->cfg.probe.deflection_deg,
			     a->cfg.probe.held_deg);
	}
	rc = sup_probe_step(&a->probe, &a->st, now, &sp);
	if (rc == SUP_PROBE_PUSH) {
		if (sup_app__push_own(a, &sp) != 0)
			finish(a, -EIO, now);
		return;
	}
	if (rc != SUP_PROBE_WAIT)
		finish(a, rc, now);
}

void sup_app__probe_want(struct sup_app *a, enum sup_app__probe_owner owner)
{
	memset(&a->probe, 0, sizeof(a->probe));
	a->probe_owner = owner;
	a->probe_started = false;
	a->probe_wanted_ns = aalr_mono_ns();
	a->probe_rc = 0;
}
