/* SPDX-License-Identifier: MIT */
/*
 * The control socket's methods (supervisor/socket carries the transport and
 * JSON-RPC): each a thin handler over what the loop does anyway, the mode
 * machine's requests, the script host, the run log's status. Every param
 * is checked before anything is done, so a refusal changes nothing.
 */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "aalr_time.h"
#include "app_internal.h"

/* An application error: the machine or RT would not (outside -32768..-32000). */
#define RPC_REFUSED 1

static int refused(struct sup_rpc_error *err, int rc, const char *what)
{
	return sup_rpc_fail(err, RPC_REFUSED, "refused: %s: %s", what, strerror(-rc));
}

static int no_params(const json_t *params, struct sup_rpc_error *err)
{
	static const char *const none[] = {NULL};

	return sup_rpc_params_only(params, none, err);
}

static json_t *num(double v);

/* What an operator watches, from RT's latest status block: the loop's
 * timing, the stroke in force, each arm and each zone (temperatures in
 * degC, angles in deg; a zone without a reading has temp_c null); and how
 * far the mode machine's targets are (melt_c, the aquatic target), so a
 * client can show heating progress without reading the config; the thermal
 * model's time left (each zone to its target, every zone melted in
 * to_aquatic) and the sweep under way. */
static json_t *zone_left(const struct sup_app *a, uint32_t z, const struct aalr_abi_zone_sample *s)
{
	if (!(s->target_mc > 0 && s->temp_mc != INT32_MAX && s->temp_mc < s->target_mc))
		return json_null();
	return num(sup_app_heat_left_s(&a->heat, z, s->target_mc / 1000.0));
}

/* The slowest zone's time to melt_c + melted_margin_k; null outside
 * to_aquatic or when a zone cannot tell. */
static json_t *melt_left(const struct sup_app *a)
{
	const struct aalr_conf_supervisor *c = &a->cfg.conf.supervisor;
	double worst = 0;

	if (!(a->have_status && a->m.state == MODES_TO_AQUATIC && a->st.n_zones > 0))
		return json_null();
	for (uint32_t z = 0; z < a->st.n_zones && z < AALR_ABI_MAX_ZONES; z++) {
		double s = sup_app_heat_left_s(&a->heat, z, c->melt_c + c->melted_margin_k);

		if (!isfinite(s))
			return json_null();
		worst = s > worst ? s : worst;
	}
	return json_real(worst);
}

static json_t *sweep_status(const struct sup_app *a)
{
	double left;

	if (!a->sweep_on)
		return json_null();
	left = a->sweep.left_s - (double)(aalr_mono_ns() - a->sweep_ns) / 1e9;
	return json_pack("{s:i, s:i, s:f, s:s}", "done", (int)a->sweep.done, "total",
			 (int)a->sweep.total, "left_s", left > 0 ? left : 0.0, "label", a->sweep.label);
}

static json_t *status_detail(const struct sup_app *a)
{
	const struct aalr_abi_status *st = &a->st;
	const struct aalr_conf_supervisor *c = &a->cfg.conf.supervisor;
	uint32_t na = a->have_status ? st->n_arms : 0, nz = a->have_status ? st->n_zones : 0;
	json_t *arms = json_array(), *zones = json_array(), *d;

	for (uint32_t i = 0; arms && i < na && i < AALR_ABI_MAX_ARMS; i++) {
		const struct aalr_abi_arm_sample *s = &st->arms[i].now;

		json_array_append_new(arms, json_pack("{s:i, s:f, s:f, s:i, s:i, s:b, s:I}", "arm",
						      (int)i + 1, "goal_deg", s->goal_mdeg / 1000.0,
						      "present_deg", s->present_mdeg / 1000.0,
						      "current_ma", (int)s->current_ma, "hw_error",
						      (int)s->hw_error, "torque_on", s->torque_on != 0,
						      "comm_errors", (json_int_t)st->arms[i].comm_errors));
	}
	for (uint32_t i = 0; zones && i < nz && i < AALR_ABI_MAX_ZONES; i++) {
		const struct aalr_abi_zone_sample *s = &st->zones[i].now;

		json_array_append_new(
			zones, json_pack("{s:i, s:o, s:f, s:i, s:b, s:i, s:s, s:o}", "zone", (int)i + 1,
					 "temp_c", s->temp_mc == INT32_MAX ? json_null()
									   : num(s->temp_mc / 1000.0),
					 "target_c", s->target_mc / 1000.0, "duty_permille",
					 (int)s->duty_permille, "heater_on", s->heater_on != 0, "fault",
					 (int)s->fault, "fault_name", aalr_abi_fault_name(s->fault),
					 "left_s", zone_left(a, i, s)));
	}
	d = json_pack("{s:{s:s, s:s, s:I, s:I, s:i, s:i, s:i, s:i, s:i, s:I, s:I}, "
		      "s:{s:f, s:f, s:f, s:i, s:i}, s:o, s:o, s:f, s:f, s:f, s:f, s:i, s:o, s:o}",
		      "loop", "state_name", aalr_abi_state_name(st->state), "fault_name",
		      aalr_abi_fault_name(st->fault), "cycles", (json_int_t)st->cycles, "overruns",
		      (json_int_t)st->overruns, "period_ns", (int)st->period_ns, "wake_p99_ns",
		      (int)st->wake_p99_ns, "wake_max_ns", (int)st->wake_max_ns, "step_p99_ns",
		      (int)st->step_p99_ns, "step_max_ns", (int)st->step_max_ns, "telemetry_drops",
		      (json_int_t)st->telemetry_drops, "event_drops", (json_int_t)st->event_drops,
		      "stroke", "amplitude_deg", st->amplitude_deg, "freq_hz", st->freq_hz,
		      "offset_deg", st->offset_deg, "accel_reg", (int)st->accel_reg, "strokes",
		      (int)st->strokes, "arms", arms ? arms : json_array(), "zones",
		      zones ? zones : json_array(), "melt_c", c->melt_c, "melted_margin_k",
		      c->melted_margin_k, "melted_dwell_s", c->melted_dwell_s, "aquatic_target_c",
		      c->aquatic_target_c, "trials", (int)a->n_trials, "melt_left_s", melt_left(a),
		      "sweep", sweep_status(a));
	return d;
}

static int m_status(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		    json_t **result, struct sup_rpc_error *err)
{
	struct sup_app *a = ctx;
	struct sup_log_status ls;
	json_t *log = json_null();

	(void)peer;
	if (no_params(params, err))
		return -EINVAL;
	if (a->log) {
		sup_log_status(a->log, &ls);
		log = json_pack("{s:s, s:s, s:s, s:I, s:I}", "dir", ls.dir, "backend", ls.backend,
				"state", ls.state == SUP_LOG_LOGGING ? "logging" : "stopped",
				"records_written", (json_int_t)a->counts.log_written, "records_lost",
				(json_int_t)a->counts.log_lost);
	}
	*result = json_pack("{s:s, s:b, s:{s:i, s:i, s:s, s:b, s:i}, s:I, s:I, s:I, s:o}", "mode",
			    sup_app__mode_name(a->m.state), "script", a->script != NULL, "rt",
			    "state", (int)a->st.state, "fault", (int)a->st.fault, "fault_reason",
			    a->have_status ? a->st.fault_reason : "", "degraded",
			    a->st.degraded != 0, "lease_age_ms", (int)a->st.lease_age_ms,
			    "telemetry_seq", (json_int_t)a->last_tel_seq, "telemetry_lost",
			    (json_int_t)a->counts.telemetry_lost, "setpoints",
			    (json_int_t)a->counts.setpoints, "log", log ? log : json_null());
	if (*result && json_object_update_new(*result, status_detail(a)) != 0) {
		json_decref(*result);
		*result = NULL;
	}
	return *result ? 0 : -ENOMEM;
}

/* A machine request: its refusal (-EBUSY in the wrong state) is the client's. */
static int request(struct sup_app *a, enum modes_in kind, json_t **result,
		   struct sup_rpc_error *err, const char *what)
{
	int rc = modes_request(&a->m, kind, aalr_mono_ns(), &a->out);

	sup_app__handle_out(a);
	if (rc)
		return refused(err, rc, what);
	*result = json_pack("{s:s}", "mode", sup_app__mode_name(a->m.state));
	return *result ? 0 : -ENOMEM;
}

static int m_mode(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"mode", NULL};
	const char *m = NULL;

	(void)peer;
	if (sup_rpc_params_only(params, names, err) ||
	    sup_rpc_param_string(params, "mode", true, 16, &m, err) < 0)
		return -EINVAL;
	if (strcmp(m, "aquatic") != 0 && strcmp(m, "aerial") != 0)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: mode: want \"aquatic\" or \"aerial\"");
	return request(ctx, m[1] == 'q' ? MODES_IN_REQ_AQUATIC : MODES_IN_REQ_AERIAL, result, err,
		       m);
}

static int m_row(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		 json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"amplitude", "freq", "accel", "offset", NULL};
	struct sup_app *a = ctx;
	const struct aalr_conf_envelope *env = &a->cfg.conf.envelope;
	struct sup_script_row r = {0};
	struct modes_input in = {.kind = MODES_IN_REQ_ROW};
	const char *why = NULL;
	int rc;

	(void)peer;
	if (sup_rpc_params_only(params, names, err) ||
	    sup_rpc_param_double(params, "amplitude", true, 1e-9, env->max_amplitude_deg,
				 &r.amplitude_deg, err) < 0 ||
	    sup_rpc_param_double(params, "freq", true, 1e-9, env->max_freq_hz, &r.freq_hz, err) < 0 ||
	    sup_rpc_param_double(params, "accel", false, 0,
				 env->max_accel_reg * SUP_APP_ACCEL_REG_DPS2, &r.accel_dps2, err) < 0 ||
	    sup_rpc_param_double(params, "offset", false, -env->max_offset_deg,
				 env->max_offset_deg, &r.offset_deg, err) < 0)
		return -EINVAL;
	if (sup_app_row_params(&r, env, &in.row, &why) != 0)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS, "invalid params: %s", why);
	in.now_ns = aalr_mono_ns();
	rc = modes_feed(&a->m, &in, &a->out);
	sup_app__handle_out(a);
	if (rc)
		return refused(err, rc, "row");
	*result = json_pack("{s:s}", "mode", sup_app__mode_name(a->m.state));
	return *result ? 0 : -ENOMEM;
}

static int m_stop(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	(void)peer;
	return no_params(params, err) ? -EINVAL : request(ctx, MODES_IN_REQ_STOP, result, err, "stop");
}

static int m_estop(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		   json_t **result, struct sup_rpc_error *err)
{
	(void)peer;
	return no_params(params, err) ? -EINVAL
				      : request(ctx, MODES_IN_REQ_ESTOP, result, err, "estop");
}

static int m_reset(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		   json_t **result, struct sup_rpc_error *err)
{
	(void)peer;
	return no_params(params, err) ? -EINVAL
				      : request(ctx, MODES_IN_REQ_RESET, result, err, "reset");
}

/* {"zone": "all" | 1..n_zones, "target_c": 0 (off) .. the zones' lowest max} */
static int m_heat(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"zone", "target_c", NULL};
	struct sup_app *a = ctx;
	uint32_t n = a->cfg.conf.n_zones, mask;
	const json_t *z = params ? json_object_get(params, "zone") : NULL;
	long long zone = 0;
	double target = 0;
	int rc;

	(void)peer;
	if (sup_rpc_params_only(params, names, err) ||
	    sup_rpc_param_double(params, "target_c", true, 0, a->cfg.script.heat_max_c, &target,
				 err) < 0)
		return -EINVAL;
	if (json_is_string(z) && strcmp(json_string_value(z), "all") == 0) {
		mask = n ? (1u << n) - 1u : 0;
	} else if (n && sup_rpc_param_int(params, "zone", true, 1, n, &zone, err) == 1) {
		mask = 1u << (zone - 1);
	} else {
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: zone: want \"all\" or 1 .. %u", n);
	}
	rc = sup_app__heat(a, mask, target);
	if (rc)
		return refused(err, rc, "heat");
	*result = json_pack("{s:i, s:f}", "zone_mask", (int)mask, "target_c", target);
	return *result ? 0 : -ENOMEM;
}

/* {"medium": "air" | "water" | "rowing", "ambient_c"?: -20..50}: RT's
 * heater safety judges the heat loss by the medium (tsafe), and neither RT
 * nor the mode machine can tell air from water: whoever puts the robot in
 * the water says so, and how warm it is (the thermal model's time left). */
static int m_medium(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		    json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"medium", "ambient_c", NULL};
	static const char *const media[] = {
		[AALR_MEDIUM_AIR] = "air", [AALR_MEDIUM_WATER] = "water",
		[AALR_MEDIUM_ROWING] = "rowing"};
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_MEDIUM};
	struct sup_app *a = ctx;
	const char *m = NULL;
	double ambient_c = NAN;
	uint32_t i = 0;
	int rc;

	(void)peer;
	if (sup_rpc_params_only(params, names, err) ||
	    sup_rpc_param_string(params, "medium", true, 16, &m, err) < 0 ||
	    sup_rpc_param_double(params, "ambient_c", false, -20, 50, &ambient_c, err) < 0)
		return -EINVAL;
	while (i < sizeof(media) / sizeof(media[0]) && strcmp(m, media[i]) != 0)
		i++;
	if (i == sizeof(media) / sizeof(media[0]))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: medium: want \"air\", \"water\" or \"rowing\"");
	sp.medium = i;
	rc = sup_app__push_own(ctx, &sp);
	if (rc)
		return refused(err, rc, "medium");
	sup_app_heat_medium(&a->heat, i, ambient_c);
	if (isfinite(ambient_c))
		sup_app__say(ctx, "rt", "medium %s at %.1f degC (setpoint %llu)", media[i], ambient_c,
			     (unsigned long long)sp.seq);
	else
		sup_app__say(ctx, "rt", "medium %s (setpoint %llu)", media[i],
			     (unsigned long long)sp.seq);
	*result = json_pack("{s:s, s:I, s:f}", "medium", media[i], "seq", (json_int_t)sp.seq,
			    "ambient_c", a->heat.ambient_c);
	return *result ? 0 : -ENOMEM;
}

/* {"path": FILE} or {"text": LUA, "name": NAME}: one of path and text. */
static int m_run(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		 json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"path", "text", "name", NULL};
	struct sup_app *a = ctx;
	const char *path = NULL, *text = NULL, *name = "rpc.lua";
	char why[256];
	int p, t, rc;

	(void)peer;
	if (sup_rpc_params_only(params, names, err))
		return -EINVAL;
	p = sup_rpc_param_string(params, "path", false, 4096, &path, err);
	t = p < 0 ? 0 : sup_rpc_param_string(params, "text", false, 1024 * 1024, &text, err);
	if (p < 0 || t < 0 || sup_rpc_param_string(params, "name", false, 63, &name, err) < 0)
		return -EINVAL;
	if (p + t != 1)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: path: want one of path and text");
	if (!name[0] || strchr(name, '/'))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: name: want 1 .. 63 characters without '/'");
	rc = path ? sup_app_run_script(a, path, why, sizeof(why))
		  : sup_app__run_text(a, name, text, strlen(text), why, sizeof(why));
	if (rc)
		return sup_rpc_fail(err, RPC_REFUSED, "refused: run: %s", why);
	*result = json_pack("{s:b}", "started", 1);
	return *result ? 0 : -ENOMEM;
}

static int m_abort(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		   json_t **result, struct sup_rpc_error *err)
{
	struct sup_app *a = ctx;

	(void)peer;
	if (no_params(params, err))
		return -EINVAL;
	if (!a->script)
		return refused(err, -ENOENT, "abort: no script runs");
	(void)sup_script_abort(a->script, "aborted over the control socket");
	sup_app__script_end(a);
	*result = json_pack("{s:b}", "aborted", 1);
	return *result ? 0 : -ENOMEM;
}

static json_t *num(double v)
{
	return isfinite(v) ? json_real(v) : json_null();
}

/* A sweep's trial: which of how many, and the script's seconds left after
 * it; null for a trial{}. */
static void sweep_fields(json_t *o, const struct sup_script_trial *t)
{
	if (!o)
		return;
	json_object_set_new(o, "sweep_k", t->sweep_n ? json_integer(t->sweep_k) : json_null());
	json_object_set_new(o, "sweep_n", t->sweep_n ? json_integer(t->sweep_n) : json_null());
	json_object_set_new(o, "sweep_left_s", t->sweep_n ? json_real(t->sweep_left_s) : json_null());
}

static int m_trials(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		    json_t **result, struct sup_rpc_error *err)
{
	struct sup_app *a = ctx;
	uint32_t have = a->n_trials < SUP_APP__TRIALS ? a->n_trials : SUP_APP__TRIALS;
	json_t *arr = json_array();

	(void)peer;
	if (no_params(params, err) || !arr) {
		json_decref(arr);
		return -EINVAL;
	}
	for (uint32_t i = a->n_trials - have; i < a->n_trials; i++) {
		const struct sup_script_trial *t = &a->trials[i % SUP_APP__TRIALS];

		json_array_append_new(
			arr, json_pack("{s:i, s:s, s:f, s:f, s:f, s:f, s:I, s:I, s:o, s:o, s:i}",
				       "index", (int)t->index, "label", t->label, "amplitude_deg",
				       t->p.amplitude_deg, "freq_hz", t->p.freq_hz, "accel_dps2",
				       t->p.accel_dps2, "offset_deg", t->p.offset_deg, "seq_first",
				       (json_int_t)t->seq_first, "seq_last", (json_int_t)t->seq_last,
				       "speed_truth_mm_s", num(t->speed_truth_mm_s),
				       "speed_pred_mm_s", num(t->speed_pred_mm_s), "faults",
				       (int)t->faults));
		sweep_fields(json_array_get(arr, json_array_size(arr) - 1), t);
	}
	*result = arr;
	return 0;
}

static int by_name(const void *x, const void *y)
{
	return strcmp(*(char *const *)x, *(char *const *)y);
}

/* The run folders' names (at most 1000, sorted) and the one being written,
 * under runs_dir as an absolute path. */
static int m_runs(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	struct sup_app *a = ctx;
	const char *dir = a->runs_dir;
	char *names[1000];
	size_t n = 0;
	struct sup_log_status ls;
	struct dirent *e;
	DIR *d;
	json_t *arr;

	(void)peer;
	if (no_params(params, err))
		return -EINVAL;
	d = opendir(dir);
	while (d && n < 1000 && (e = readdir(d)))
		if (e->d_name[0] != '.' && strcmp(e->d_name, "latest") != 0 &&
		    (names[n] = strdup(e->d_name)))
			n++;
	if (d)
		closedir(d);
	qsort(names, n, sizeof(names[0]), by_name);
	arr = json_array();
	for (size_t i = 0; i < n; i++) {
		if (arr)
			json_array_append_new(arr, json_string(names[i]));
		free(names[i]);
	}
	if (a->log)
		sup_log_status(a->log, &ls);
	*result = json_pack("{s:s, s:o, s:o}", "runs_dir", dir, "runs", arr ? arr : json_array(),
			    "current", a->log ? json_string(ls.dir) : json_null());
	return *result ? 0 : -ENOMEM;
}

static const struct sup_rpc_method methods[] = {
	{"status", m_status}, {"mode", m_mode},     {"row", m_row},
	{"stop", m_stop},     {"heat", m_heat},     {"run", m_run},
	{"abort", m_abort},   {"reset", m_reset},   {"estop", m_estop},
	{"trials", m_trials}, {"runs", m_runs},     {"medium", m_medium},
};

/* telemetry at most 50 Hz a client (the loop's tick sends the latest);
 * events unthrottled (RT's events and the supervisor's lines) */
static const struct sup_sock_topic topics[] = {{"telemetry", 50.0}, {"events", 0}};

int sup_app__rpc_open(struct sup_app *a, char *err, size_t errlen)
{
	const struct aalr_conf_supervisor *s = &a->cfg.conf.supervisor;
	const struct sup_sock_config sc = {
		.path = s->socket,
		.group = s->socket_group[0] ? s->socket_group : NULL,
		.gid = (gid_t)-1,
		.mode = 0660,
		.methods = methods,
		.n_methods = sizeof(methods) / sizeof(methods[0]),
		.topics = topics,
		.n_topics = sizeof(topics) / sizeof(topics[0]),
		.ctx = a,
	};
	char why[256];
	int rc;

	if (!s->socket[0])
		return 0;
	rc = sup_sock_open(&a->sock, &sc, why, sizeof(why));
	if (rc)
		return aalr_fail(err, errlen, rc, "control socket %s: %s", s->socket, why);
	return 0;
}

void sup_app__rpc_event(struct sup_app *a, const struct aalr_abi_event *ev)
{
	json_t *p;

	if (!a->sock)
		return;
	p = json_pack("{s:s, s:I, s:I, s:i, s:I}", "source", "rt", "seq", (json_int_t)ev->seq,
		      "t_mono_ns", (json_int_t)ev->t_mono_ns, "kind", (int)ev->kind, "ref_seq",
		      (json_int_t)ev->ref_seq);
	if (p)
		(void)sup_sock_notify(a->sock, "events", p, aalr_mono_ns());
	json_decref(p);
}

void sup_app__rpc_line(struct sup_app *a, const char *text)
{
	json_t *p;

	if (!a->sock)
		return;
	p = json_pack("{s:s, s:s}", "source", "sup", "text", text);
	if (p)
		(void)sup_sock_notify(a->sock, "events", p, aalr_mono_ns());
	json_decref(p);
}

/* Once a tick: the latest record to the telemetry topic's subscribers. */
void sup_app__rpc_tick(struct sup_app *a)
{
	json_t *p;

	if (!a->sock || !a->last_tel_seq)
		return;
	p = json_pack("{s:I, s:s, s:b, s:i}", "seq", (json_int_t)a->last_tel_seq, "mode",
		      sup_app__mode_name(a->m.state), "rowing", a->st.state == AALR_STATE_ROWING,
		      "fault", (int)a->st.fault);
	if (p)
		(void)sup_sock_notify(a->sock, "telemetry", p, aalr_mono_ns());
	json_decref(p);
}
