/* SPDX-License-Identifier: MIT */
/* `aalr-rt status`: the status block as a table or as one JSON object
 * whose names are a contract for scripts (README, "aalr-rt status"). */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>

#include "rtapp.h"

static void json_string(FILE *f, const char *s, size_t max)
{
	fputc('"', f);
	for (size_t i = 0; i < max && s[i]; i++) {
		unsigned char ch = (unsigned char)s[i];

		if (ch == '"' || ch == '\\')
			fprintf(f, "\\%c", ch);
		else if (ch < 0x20 || ch == 0x7f)
			fprintf(f, "\\u%04x", ch);
		else
			fputc(ch, f);
	}
	fputc('"', f);
}

static const char *yes(unsigned v)
{
	return v ? "true" : "false";
}

static void print_json(FILE *f, const struct aalr_abi_status *st)
{
	uint32_t n_arms = st->n_arms < AALR_ABI_MAX_ARMS ? st->n_arms : AALR_ABI_MAX_ARMS;
	uint32_t n_zones = st->n_zones < AALR_ABI_MAX_ZONES ? st->n_zones : AALR_ABI_MAX_ZONES;

	fprintf(f, "{\"mode\":\"%s\",\"fault\":{\"code\":\"%s\",\"code_num\":%" PRIu32
		   ",\"reason\":",
		aalr_abi_state_name(st->state), aalr_abi_fault_name(st->fault), st->fault);
	json_string(f, st->fault_reason, sizeof(st->fault_reason));
	fprintf(f, "},\"degraded\":%s,\"medium\":%" PRIu32, yes(st->degraded), st->medium);
	fprintf(f, ",\"loop\":{\"cycles\":%" PRIu64 ",\"overruns\":%" PRIu64
		   ",\"period_us\":%.3f,\"wake_p99_us\":%.3f,\"wake_max_us\":%.3f"
		   ",\"step_p99_us\":%.3f,\"step_max_us\":%.3f}",
		st->cycles, st->overruns, st->period_ns / 1e3, st->wake_p99_ns / 1e3,
		st->wake_max_ns / 1e3, st->step_p99_ns / 1e3, st->step_max_ns / 1e3);
	fprintf(f, ",\"stroke\":{\"amplitude_deg\":%.3f,\"freq_hz\":%.4f,\"offset_deg\":%.3f"
		   ",\"centre_deg\":%.3f,\"accel_reg\":%" PRIu32 ",\"strokes\":%" PRIu32 "}",
		st->amplitude_deg, st->freq_hz, st->offset_deg, st->centre_deg, st->accel_reg,
		st->strokes);
	fputs(",\"arms\":[", f);
	for (uint32_t i = 0; i < n_arms; i++) {
		const struct aalr_abi_arm_status *a = &st->arms[i];

		fprintf(f, "%s{\"servo_id\":%" PRIu32 ",\"goal_deg\":%.3f,\"present_deg\":%.3f"
			   ",\"velocity_deg_s\":%.3f,\"current_a\":%.3f,\"hw_error\":%u"
			   ",\"alert\":%s,\"torque_on\":%s,\"reply_ok\":%s,\"comm_errors\":%" PRIu32
			   ",\"goal_clamps\":%" PRIu32 "}",
			i ? "," : "", a->servo_id, a->now.goal_mdeg / 1e3, a->now.present_mdeg / 1e3,
			a->now.velocity_mdeg_s / 1e3, a->now.current_ma / 1e3, a->now.hw_error,
			yes(a->now.alert), yes(a->now.torque_on), yes(a->now.reply_ok),
			a->comm_errors, a->goal_clamps);
	}
	fputs("],\"heaters\":[", f);
	for (uint32_t z = 0; z < n_zones; z++) {
		const struct aalr_abi_zone_status *h = &st->zones[z];

		fprintf(f, "%s{\"zone\":%" PRIu32 ",\"temp_c\":", z ? "," : "", z + 1);
		if (h->now.temp_mc == INT32_MAX)
			fputs("null", f);
		else
			fprintf(f, "%.3f", h->now.temp_mc / 1e3);
		fprintf(f, ",\"target_c\":%.3f,\"duty\":%.3f,\"heater_on\":%s,\"fault\":\"%s\""
			   ",\"sample_age_ms\":",
			h->now.target_mc / 1e3, h->now.duty_permille / 1e3, yes(h->now.heater_on),
			aalr_abi_fault_name(h->now.fault));
		if (h->now.sample_age_ms == UINT32_MAX)
			fputs("null", f);
		else
			fprintf(f, "%" PRIu32, h->now.sample_age_ms);
		fprintf(f, ",\"unreachable\":%s}", yes(h->unreachable));
	}
	fputs("],\"lease\":{\"age_ms\":", f);
	if (st->lease_age_ms == UINT32_MAX)
		fputs("null", f);
	else
		fprintf(f, "%" PRIu32, st->lease_age_ms);
	fprintf(f, ",\"expired\":%s},\"telemetry\":{\"drops\":%" PRIu64 "},\"events\":{\"drops\":%"
		   PRIu64 "},\"setpoints\":{\"applied\":%" PRIu64 ",\"rejected\":%" PRIu64
		   ",\"last_seq\":%" PRIu64 "}}\n",
		yes(st->lease_expired), st->telemetry_drops, st->event_drops,
		st->setpoints_applied, st->setpoints_rejected, st->last_setpoint_seq);
}

static void print_text(FILE *f, const struct aalr_abi_status *st)
{
	uint32_t n_arms = st->n_arms < AALR_ABI_MAX_ARMS ? st->n_arms : AALR_ABI_MAX_ARMS;
	uint32_t n_zones = st->n_zones < AALR_ABI_MAX_ZONES ? st->n_zones : AALR_ABI_MAX_ZONES;

	fprintf(f, "mode       %s%s\n", aalr_abi_state_name(st->state),
		st->degraded ? " (degraded: no real-time scheduling)" : "");
	if (st->fault)
		fprintf(f, "fault      %s: %.*s\n", aalr_abi_fault_name(st->fault),
			(int)sizeof(st->fault_reason), st->fault_reason);
	else
		fputs("fault      none\n", f);
	fprintf(f, "loop       %" PRIu64 " cycles at %.0f Hz, %" PRIu64 " overruns; wake p99 %.1f us"
		   " max %.1f us; step p99 %.1f us max %.1f us\n",
		st->cycles, st->period_ns ? 1e9 / st->period_ns : 0.0, st->overruns,
		st->wake_p99_ns / 1e3, st->wake_max_ns / 1e3, st->step_p99_ns / 1e3,
		st->step_max_ns / 1e3);
	if (st->lease_age_ms == UINT32_MAX)
		fputs("lease      never renewed\n", f);
	else
		fprintf(f, "lease      renewed %" PRIu32 " ms ago%s\n", st->lease_age_ms,
			st->lease_expired ? " (expired)" : "");
	fprintf(f, "drops      telemetry %" PRIu64 ", events %" PRIu64 "\n", st->telemetry_drops,
		st->event_drops);
	fputs("arm  id  torque  goal_deg  present_deg  current_a  hw_error  reply\n", f);
	for (uint32_t i = 0; i < n_arms; i++) {
		const struct aalr_abi_arm_status *a = &st->arms[i];

		fprintf(f, "%-4" PRIu32 " %-3" PRIu32 " %-7s %8.2f  %11.2f  %9.3f  0x%02x      %s\n",
			i + 1, a->servo_id, a->now.torque_on ? "on" : "off", a->now.goal_mdeg / 1e3,
			a->now.present_mdeg / 1e3, a->now.current_ma / 1e3, a->now.hw_error,
			a->now.reply_ok ? "ok" : "missed");
	}
	fputs("zone  temp_c  target_c  duty   heater  fault\n", f);
	for (uint32_t z = 0; z < n_zones; z++) {
		const struct aalr_abi_zone_status *h = &st->zones[z];
		char temp[16];

		if (h->now.temp_mc == INT32_MAX)
			snprintf(temp, sizeof(temp), "%s", "-");
		else
			snprintf(temp, sizeof(temp), "%.2f", h->now.temp_mc / 1e3);
		fprintf(f, "%-5" PRIu32 " %6s  %8.2f  %5.3f  %-6s  %s\n", z + 1, temp,
			h->now.target_mc / 1e3, h->now.duty_permille / 1e3,
			h->now.heater_on ? "on" : "off", aalr_abi_fault_name(h->now.fault));
	}
}

int rtapp_print_status(FILE *f, const struct aalr_abi_status *st, bool json)
{
	if (json)
		print_json(f, st);
	else
		print_text(f, st);
	return ferror(f) ? -EIO : 0;
}
