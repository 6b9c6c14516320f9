/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tautotune.h"

int tautotune_init(struct tautotune *a, const struct tautotune_config *c)
{
	if (!(isfinite(c->setpoint_c) && c->hyst_c > 0 && isfinite(c->hyst_c) &&
	      c->duty_low >= 0 && c->duty_low < c->duty_high && c->duty_high <= 1 &&
	      c->cycles >= 2 && c->max_s > 0 && isfinite(c->max_s) && isfinite(c->max_c) &&
	      c->max_c > c->setpoint_c))
		return -EINVAL;
	memset(a, 0, sizeof(*a));
	a->cfg = *c;
	a->high = true;
	a->peak_lo = 1e9;
	a->peak_hi = -1e9;
	return 0;
}

double tautotune_step(struct tautotune *a, double temp, double dt)
{
	const struct tautotune_config *c = &a->cfg;

	/* Stopped, for whatever reason: the heater off, not duty_low. */
	if (a->state != TAUTOTUNE_RUNNING)
		return 0;
	if (!(isfinite(temp) && isfinite(dt))) {
		a->state = TAUTOTUNE_INVALID;
		return 0;
	}
	a->t_s += dt;
	if (!(temp <= c->max_c)) {
		a->state = TAUTOTUNE_TOO_HOT;
		return 0;
	}
	if (!(a->t_s <= c->max_s)) {
		a->state = TAUTOTUNE_NO_OSCILLATION;
		return 0;
	}
	a->peak_hi = fmax(a->peak_hi, temp);
	a->peak_lo = fmin(a->peak_lo, temp);
	if (a->high && temp > c->setpoint_c + c->hyst_c) {
		/* A full cycle ends at each high->low switch. The first one
		 * only ends the initial heat-up: measure from the second. */
		if (a->switches >= 1) {
			a->period_sum += a->t_s - a->t_last_switch;
			a->periods++;
		}
		if (a->switches >= 2) {
			a->amp_sum += (a->peak_hi - a->peak_lo) / 2;
			a->amps++;
		}
		a->switches++;
		a->t_last_switch = a->t_s;
		a->high = false;
		a->peak_hi = temp;
	} else if (!a->high && temp < c->setpoint_c - c->hyst_c) {
		a->high = true;
		a->peak_lo = temp;
		a->peak_hi = temp;
	}
	if (a->periods >= c->cycles && a->amps >= c->cycles - 1) {
		double d = (c->duty_high - c->duty_low) / 2, amp = a->amp_sum / a->amps;

		a->tu = a->period_sum / a->periods;
		a->ku = 4 * d / (M_PI * amp);
		a->state = TAUTOTUNE_DONE;
		return 0;
	}
	return a->high ? c->duty_high : c->duty_low;
}

enum tautotune_state tautotune_state(const struct tautotune *a)
{
	return a->state;
}

void tautotune_gains(const struct tautotune *a, struct tpid_config *pid, double *ku, double *tu)
{
	/* Ziegler-Nichols "some overshoot": Kp = Ku/3, Ti = Tu/2, Td = Tu/3. */
	double kp = a->ku / 3;

	pid->kp = kp;
	pid->ki = a->tu > 0 ? kp / (a->tu / 2) : 0;
	pid->kd = kp * a->tu / 3;
	if (ku)
		*ku = a->ku;
	if (tu)
		*tu = a->tu;
}

const char *tautotune_describe(const struct tautotune *a, char *buf, unsigned len)
{
	switch (a->state) {
	case TAUTOTUNE_RUNNING:
		snprintf(buf, len, "running: %d switches in %.0f s", a->switches, a->t_s);
		break;
	case TAUTOTUNE_DONE:
		snprintf(buf, len, "done: Ku %.4f per degC, Tu %.1f s", a->ku, a->tu);
		break;
	case TAUTOTUNE_NO_OSCILLATION:
		/* What full power reaches depends on the medium and the ambient,
		 * which the tuner does not know: the caller says it. */
		snprintf(buf, len, "no oscillation around %.1f degC within %.0f s: the heater cannot "
			 "hold it there; tune at a lower setpoint, or where the joint loses less heat",
			 a->cfg.setpoint_c, a->cfg.max_s);
		break;
	case TAUTOTUNE_TOO_HOT:
		snprintf(buf, len, "stopped: above max_c %.1f degC; heater off", a->cfg.max_c);
		break;
	case TAUTOTUNE_INVALID:
		snprintf(buf, len, "stopped: the temperature (or the step) not a finite number; "
			 "heater off");
		break;
	}
	return buf;
}
