/* SPDX-License-Identifier: MIT */
/* The script API (child side): argument checks that raise
 * "SCRIPT:LINE: fn: message", then one request per robot call. */
#include "script_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <lauxlib.h>


/* The API's state, an upvalue of every function. */
struct api {
	int fd;
	double heat_max_c;
};

static struct api *api_of(lua_State *L)
{
	return lua_touserdata(L, lua_upvalueindex(1));
}

/* A number argument, no string coercion, finite. */
static double api_number(lua_State *L, int idx, const char *fn, const char *what)
{
	if (lua_type(L, idx) != LUA_TNUMBER)
		luaL_error(L, "%s: %s must be a number, got %s", fn, what, luaL_typename(L, idx));
	double v = lua_tonumber(L, idx);

	if (!isfinite(v))
		luaL_error(L, "%s: %s must be a finite number, got %s", fn, what,
			   isnan(v) ? "nan" : v > 0 ? "inf" : "-inf");
	return v;
}

/* lua_pushfstring knows no %g: numbers go through snprintf. */
static void api_range(lua_State *L, const char *fn, const char *what, double v, bool ok, const char *range)
{
	char got[32];

	if (ok)
		return;
	snprintf(got, sizeof(got), "%g", v);
	luaL_error(L, "%s: %s must be in %s, got %s", fn, what, range, got);
}

static int api_request(lua_State *L, struct sup_script__msg *m, const char *fn)
{
	int rc = sup_script__call(api_of(L)->fd, m);

	if (rc < 0)
		luaL_error(L, "%s: the robot refused: %s", fn, strerror(-rc));
	return rc;
}

static void api_simple(lua_State *L, uint32_t op, const char *fn)
{
	struct sup_script__msg m = {.op = op};

	api_request(L, &m, fn);
}

/* ---- tables with known keys --------------------------------------------- */

enum { F_NUM, F_STR, F_LIST };

struct field {
	const char *key;
	int kind;
	bool required;
	bool seen;
	double num;                   /* F_NUM: the value or its default */
	const char *str;              /* F_STR */
	double list[SUP_SCRIPT_MAX_LIST];
	size_t n;                     /* F_LIST */
};

static struct field *field_find(struct field *f, size_t nf, const char *key)
{
	for (size_t i = 0; i < nf; i++)
		if (strcmp(f[i].key, key) == 0)
			return &f[i];
	return NULL;
}

static void field_list(lua_State *L, const char *fn, struct field *f)
{
	int t = lua_gettop(L);
	lua_Integer len = (lua_Integer)lua_rawlen(L, t);
	size_t keys = 0;

	if (lua_type(L, t) != LUA_TTABLE)
		luaL_error(L, "%s: %s must be a list of numbers, got %s", fn, f->key, luaL_typename(L, t));
	if (!(len >= 1 && len <= (lua_Integer)SUP_SCRIPT_MAX_LIST))
		luaL_error(L, "%s: %s must list 1 to %d numbers, got %d", fn, f->key, (int)SUP_SCRIPT_MAX_LIST,
			   (int)len);
	lua_pushnil(L);
	while (lua_next(L, t)) {
		keys++;
		lua_pop(L, 1);
	}
	if (keys != (size_t)len)
		luaL_error(L, "%s: %s must be a plain list {a, b, ...}", fn, f->key);
	for (lua_Integer i = 1; i <= len; i++) {
		char what[48];

		snprintf(what, sizeof(what), "%s[%d]", f->key, (int)i);
		lua_rawgeti(L, t, i);
		f->list[i - 1] = api_number(L, -1, fn, what);
		lua_pop(L, 1);
	}
	f->n = (size_t)len;
}

/* Read table argument 1 into @f: unknown keys and missing required ones
 * are errors, so a typo never runs with a default. */
static void fields_read(lua_State *L, const char *fn, struct field *f, size_t nf)
{
	if (lua_gettop(L) != 1 || lua_type(L, 1) != LUA_TTABLE)
		luaL_error(L, "%s: want one table argument, %s{...}", fn, fn);
	lua_pushnil(L);
	while (lua_next(L, 1)) {
		if (lua_type(L, -2) != LUA_TSTRING)
			luaL_error(L, "%s: keys must be names, got a %s key", fn, luaL_typename(L, -2));
		const char *key = lua_tostring(L, -2);
		struct field *x = field_find(f, nf, key);

		if (!x)
			luaL_error(L, "%s: unknown key '%s'", fn, key);
		x->seen = true;
		if (x->kind == F_NUM)
			x->num = api_number(L, -1, fn, key);
		else if (x->kind == F_LIST)
			field_list(L, fn, x);
		else if (lua_type(L, -1) == LUA_TSTRING)
			x->str = lua_tostring(L, -1); /* anchored by the table */
		else
			luaL_error(L, "%s: %s must be a string, got %s", fn, key, luaL_typename(L, -1));
		lua_pop(L, 1);
	}
	for (size_t i = 0; i < nf; i++)
		if (f[i].required && !f[i].seen)
			luaL_error(L, "%s: %s is required", fn, f[i].key);
}

/* ---- the stroke's and the trial's arguments ----------------------------- */

static void row_ranges(lua_State *L, const char *fn, const struct sup_script_row *r)
{
	api_range(L, fn, "amplitude", r->amplitude_deg,
		  r->amplitude_deg > 0 && r->amplitude_deg <= SUP_SCRIPT_MAX_AMPLITUDE_DEG, "(0, 180] deg");
	api_range(L, fn, "freq", r->freq_hz, r->freq_hz > 0 && r->freq_hz <= SUP_SCRIPT_MAX_FREQ_HZ,
		  "(0, 5] Hz");
	api_range(L, fn, "accel", r->accel_dps2, r->accel_dps2 >= 0, "[0, inf) deg/s^2 (0: constant speed)");
	api_range(L, fn, "offset", r->offset_deg, r->offset_deg > -180 && r->offset_deg < 180,
		  "(-180, 180) deg");
}

static void seconds_range(lua_State *L, const char *fn, const char *what, double s, bool positive)
{
	if (positive)
		api_range(L, fn, what, s, s > 0 && s <= SUP_SCRIPT_MAX_WAIT_S, "(0, 86400] s");
	else
		api_range(L, fn, what, s, s >= 0 && s <= SUP_SCRIPT_MAX_WAIT_S, "[0, 86400] s");
}

static void label_copy(lua_State *L, const char *fn, char *dst, const char *src)
{
	size_t n = strlen(src);

	if (!(n < SUP_SCRIPT_LABEL_LEN))
		luaL_error(L, "%s: label must be shorter than %d bytes, got %d", fn,
			   (int)SUP_SCRIPT_LABEL_LEN, (int)n);
	memcpy(dst, src, n + 1);
}

/* ---- robot calls --------------------------------------------------------- */

static void call_wait(lua_State *L, uint32_t op, double s, const char *fn)
{
	struct sup_script__msg m = {.op = op, .u.wait_s = s};

	api_request(L, &m, fn);
}

static void call_row(lua_State *L, const struct sup_script_row *r, const char *fn)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__ROW, .u.row = *r};

	api_request(L, &m, fn);
}

static void call_sample(lua_State *L, struct sup_script_sample *out, const char *fn)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__SAMPLE};

	api_request(L, &m, fn);
	*out = m.u.sample;
	out->mode[sizeof(out->mode) - 1] = '\0';
	if (out->n_zones > SUP_SCRIPT_MAX_ZONES)
		out->n_zones = SUP_SCRIPT_MAX_ZONES;
}

static void push_num_or_nil(lua_State *L, const char *key, double v)
{
	if (isfinite(v)) {
		lua_pushnumber(L, v);
		lua_setfield(L, -2, key);
	}
}

static void push_temps(lua_State *L, uint32_t n, const double *temp_c)
{
	lua_createtable(L, (int)n, 0);
	for (uint32_t i = 0; i < n; i++) {
		lua_pushnumber(L, temp_c[i]);
		lua_rawseti(L, -2, (lua_Integer)i + 1);
	}
	lua_setfield(L, -2, "temps");
}

/* One trial: row, settle, measure between two samples, record. */
static void trial_run(lua_State *L, const char *fn, struct sup_script_trial *t)
{
	struct sup_script_sample s0, s1;

	call_row(L, &t->p, fn);
	if (t->settle_s > 0)
		call_wait(L, SUP_SCRIPT__WAIT, t->settle_s, fn);
	call_sample(L, &s0, fn);
	call_wait(L, SUP_SCRIPT__WAIT, t->measure_s, fn);
	call_sample(L, &s1, fn);
	t->start_ns = s0.t_ns;
	t->end_ns = s1.t_ns;
	t->seq_first = s0.seq;
	t->seq_last = s1.seq;

	struct sup_script__msg m = {.op = SUP_SCRIPT__TRIAL, .u.trial = *t};

	api_request(L, &m, fn);
	*t = m.u.trial;
	t->label[sizeof(t->label) - 1] = '\0';
	if (t->n_zones > SUP_SCRIPT_MAX_ZONES)
		t->n_zones = SUP_SCRIPT_MAX_ZONES;
}

static void push_trial(lua_State *L, const struct sup_script_trial *t)
{
	lua_createtable(L, 0, 16);
	lua_pushinteger(L, (lua_Integer)t->index);
	lua_setfield(L, -2, "index");
	lua_pushstring(L, t->label);
	lua_setfield(L, -2, "label");
	lua_pushnumber(L, t->p.amplitude_deg);
	lua_setfield(L, -2, "amplitude");
	lua_pushnumber(L, t->p.freq_hz);
	lua_setfield(L, -2, "freq");
	lua_pushnumber(L, t->p.accel_dps2);
	lua_setfield(L, -2, "accel");
	lua_pushnumber(L, t->p.offset_deg);
	lua_setfield(L, -2, "offset");
	lua_pushnumber(L, (double)t->start_ns / 1e9);
	lua_setfield(L, -2, "start");
	lua_pushnumber(L, (double)t->end_ns / 1e9);
	lua_setfield(L, -2, "finish");
	lua_pushinteger(L, (lua_Integer)t->seq_first);
	lua_setfield(L, -2, "seq_first");
	lua_pushinteger(L, (lua_Integer)t->seq_last);
	lua_setfield(L, -2, "seq_last");
	push_num_or_nil(L, "speed", t->speed_truth_mm_s);
	push_num_or_nil(L, "predicted", t->speed_pred_mm_s);
	push_temps(L, t->n_zones, t->temp_c);
	lua_pushinteger(L, (lua_Integer)t->faults);
	lua_setfield(L, -2, "faults");
}

/* ---- the Lua functions --------------------------------------------------- */

static int l_mode(lua_State *L)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__MODE};

	if (lua_type(L, 1) != LUA_TSTRING)
		return luaL_error(L, "mode: want \"aquatic\" or \"aerial\", got %s", luaL_typename(L, 1));
	const char *want = lua_tostring(L, 1);
	if (strcmp(want, "aquatic") == 0)
		m.u.mode = SUP_SCRIPT_AQUATIC;
	else if (strcmp(want, "aerial") == 0)
		m.u.mode = SUP_SCRIPT_AERIAL;
	else
		return luaL_error(L, "mode: want \"aquatic\" or \"aerial\", got \"%s\"", want);
	if (sup_script__call(api_of(L)->fd, &m) < 0)
		return luaL_error(L, "mode: the transition to %s failed: %s", want, strerror(-m.rc));
	return 0;
}

static int l_row(lua_State *L)
{
	struct field f[] = {
		{.key = "amplitude", .kind = F_NUM, .required = true},
		{.key = "freq", .kind = F_NUM, .required = true},
		{.key = "accel", .kind = F_NUM},
		{.key = "offset", .kind = F_NUM},
	};
	fields_read(L, "row", f, 4);

	struct sup_script_row r = {f[0].num, f[1].num, f[2].num, f[3].num};

	row_ranges(L, "row", &r);
	call_row(L, &r, "row");
	return 0;
}

static int l_stop(lua_State *L)
{
	api_simple(L, SUP_SCRIPT__STOP, "stop");
	return 0;
}

static int l_wait_op(lua_State *L, uint32_t op, const char *fn)
{
	double s = api_number(L, 1, fn, "seconds");

	seconds_range(L, fn, "seconds", s, false);
	call_wait(L, op, s, fn);
	return 0;
}

static int l_wait(lua_State *L)
{
	return l_wait_op(L, SUP_SCRIPT__WAIT, "wait");
}

static int l_rest(lua_State *L)
{
	return l_wait_op(L, SUP_SCRIPT__REST, "rest");
}

static int l_mark(lua_State *L)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__MARK};

	if (lua_type(L, 1) != LUA_TSTRING)
		return luaL_error(L, "mark: label must be a string, got %s", luaL_typename(L, 1));
	label_copy(L, "mark", m.text, lua_tostring(L, 1));
	api_request(L, &m, "mark");
	return 0;
}

static int l_sample(lua_State *L)
{
	struct sup_script_sample s;

	call_sample(L, &s, "sample");
	lua_createtable(L, 0, 8);
	lua_pushnumber(L, (double)s.t_ns / 1e9);
	lua_setfield(L, -2, "t");
	lua_pushinteger(L, (lua_Integer)s.seq);
	lua_setfield(L, -2, "seq");
	lua_pushstring(L, s.mode);
	lua_setfield(L, -2, "mode");
	lua_pushboolean(L, s.rowing);
	lua_setfield(L, -2, "rowing");
	lua_pushinteger(L, (lua_Integer)s.fault);
	lua_setfield(L, -2, "fault");
	push_num_or_nil(L, "angle", s.angle_deg);
	push_num_or_nil(L, "speed", s.speed_mm_s);
	push_temps(L, s.n_zones, s.temp_c);
	return 1;
}

static int l_heat(lua_State *L)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__HEAT};
	const char *why;

	if (lua_type(L, 1) == LUA_TSTRING && strcmp(lua_tostring(L, 1), "all") == 0) {
		m.u.heat.zone_mask = (1u << SUP_SCRIPT_MAX_ZONES) - 1;
	} else if (lua_type(L, 1) == LUA_TNUMBER && lua_tointegerx(L, 1, NULL) == lua_tonumber(L, 1)) {
		/* 2 and 2.0 alike; NaN, Inf and 2.5 fall through to the error */
		lua_Integer z = lua_tointeger(L, 1);

		if (!(z >= 1 && z <= (lua_Integer)SUP_SCRIPT_MAX_ZONES))
			return luaL_error(L, "heat: zone must be \"all\" or a zone number in [1, %d], got %d",
					  (int)SUP_SCRIPT_MAX_ZONES, (int)z);
		m.u.heat.zone_mask = 1u << (z - 1);
	} else {
		return luaL_error(L, "heat: zone must be \"all\" or a zone number in [1, %d], got %s",
				  (int)SUP_SCRIPT_MAX_ZONES, luaL_typename(L, 1));
	}
	m.u.heat.target_c = api_number(L, 2, "heat", "target_c");
	if (sup_script__heat_check(m.u.heat.zone_mask, m.u.heat.target_c, api_of(L)->heat_max_c, &why)) {
		char range[48];

		snprintf(range, sizeof(range), "[0, %g] degC (0: off)", api_of(L)->heat_max_c);
		api_range(L, "heat", "target_c", m.u.heat.target_c, false, range);
	}
	api_request(L, &m, "heat");
	return 0;
}

static int l_probe(lua_State *L)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__PROBE};

	api_request(L, &m, "probe_stiffness");
	lua_pushnumber(L, m.u.probe.k_nm_rad);
	lua_pushboolean(L, m.u.probe.rigid != 0);
	return 2;
}

static int l_trial(lua_State *L)
{
	struct field f[] = {
		{.key = "amplitude", .kind = F_NUM, .required = true},
		{.key = "freq", .kind = F_NUM, .required = true},
		{.key = "accel", .kind = F_NUM},
		{.key = "offset", .kind = F_NUM},
		{.key = "settle", .kind = F_NUM},
		{.key = "measure", .kind = F_NUM, .required = true},
		{.key = "label", .kind = F_STR, .str = ""},
	};
	struct sup_script_trial t;

	fields_read(L, "trial", f, 7);
	memset(&t, 0, sizeof(t));
	t.p = (struct sup_script_row){f[0].num, f[1].num, f[2].num, f[3].num};
	row_ranges(L, "trial", &t.p);
	t.settle_s = f[4].num;
	t.measure_s = f[5].num;
	seconds_range(L, "trial", "settle", t.settle_s, false);
	seconds_range(L, "trial", "measure", t.measure_s, true);
	label_copy(L, "trial", t.label, f[6].str);
	trial_run(L, "trial", &t);
	push_trial(L, &t);
	return 1;
}

/* "a110 f1 x2145.77 o20 r3": %g of four numbers can outgrow the label, so
 * format wide and keep what fits. */
static void sweep_label(struct sup_script_trial *t, unsigned rep)
{
	char wide[160];

	snprintf(wide, sizeof(wide), "a%g f%g x%g o%g r%u", t->p.amplitude_deg, t->p.freq_hz,
		 t->p.accel_dps2, t->p.offset_deg, rep);
	size_t n = strnlen(wide, sizeof(t->label) - 1);

	memcpy(t->label, wide, n);
	t->label[n] = '\0';
}

/* The script's own seconds left once @done of @n trials are over: a rest
 * before every trial but the first, then settle and measure. */
static double sweep_left_s(unsigned done, unsigned n, double rest, double settle, double measure)
{
	unsigned left = n - done, rests = done > 0 ? left : left - 1;

	return left * (settle + measure) + rests * rest;
}

static void sweep_progress(lua_State *L, unsigned done, unsigned n, const char *label, double left_s)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__PROGRESS};

	m.u.progress.done = done;
	m.u.progress.total = n;
	m.u.progress.left_s = left_s;
	snprintf(m.u.progress.label, sizeof(m.u.progress.label), "%s", label);
	api_request(L, &m, "sweep");
}

/* sweep{}: every combination checked before the first trial, so a bad
 * value anywhere changes nothing. Order: accel, offset, amplitude, freq,
 * then the repetitions back to back (innermost); rest between trials. */
static int l_sweep(lua_State *L)
{
	struct field f[] = {
		{.key = "amplitude", .kind = F_LIST, .required = true},
		{.key = "freq", .kind = F_LIST, .required = true},
		{.key = "accel", .kind = F_LIST, .list = {0}, .n = 1},
		{.key = "offset", .kind = F_LIST, .list = {0}, .n = 1},
		{.key = "reps", .kind = F_NUM, .num = 1},
		{.key = "rest", .kind = F_NUM},
		{.key = "settle", .kind = F_NUM},
		{.key = "measure", .kind = F_NUM, .required = true},
	};
	struct field *amp = &f[0], *fr = &f[1], *ac = &f[2], *of = &f[3];

	fields_read(L, "sweep", f, 8);
	double reps = f[4].num, rest = f[5].num, settle = f[6].num, measure = f[7].num;

	api_range(L, "sweep", "reps", reps, reps >= 1 && reps <= SUP_SCRIPT_MAX_REPS && reps == floor(reps),
		  "whole numbers [1, 1000]");
	seconds_range(L, "sweep", "rest", rest, false);
	seconds_range(L, "sweep", "settle", settle, false);
	seconds_range(L, "sweep", "measure", measure, true);
	double total = (double)amp->n * (double)fr->n * (double)ac->n * (double)of->n * reps;

	api_range(L, "sweep", "the number of trials", total, total <= SUP_SCRIPT_MAX_TRIALS, "[1, 100000]");
	for (size_t a = 0; a < ac->n; a++)
		for (size_t o = 0; o < of->n; o++)
			for (size_t i = 0; i < amp->n; i++)
				for (size_t j = 0; j < fr->n; j++) {
					struct sup_script_row r = {amp->list[i], fr->list[j], ac->list[a],
								   of->list[o]};

					row_ranges(L, "sweep", &r);
				}
	unsigned done = 0, n = (unsigned)total;

	for (size_t a = 0; a < ac->n; a++)
		for (size_t o = 0; o < of->n; o++)
			for (size_t i = 0; i < amp->n; i++)
				for (size_t j = 0; j < fr->n; j++)
					for (unsigned k = 0; k < (unsigned)reps; k++) {
						struct sup_script_trial t;

						memset(&t, 0, sizeof(t));
						t.p = (struct sup_script_row){amp->list[i], fr->list[j],
									      ac->list[a], of->list[o]};
						t.settle_s = settle;
						t.measure_s = measure;
						t.sweep_k = done + 1;
						t.sweep_n = n;
						t.sweep_left_s = sweep_left_s(done + 1, n, rest, settle,
									      measure);
						sweep_label(&t, k + 1);
						sweep_progress(L, done, n, t.label,
							       sweep_left_s(done, n, rest, settle, measure));
						if (done > 0 && rest > 0)
							call_wait(L, SUP_SCRIPT__REST, rest, "sweep");
						trial_run(L, "sweep", &t);
						done++;
					}
	sweep_progress(L, done, n, "", 0);
	api_simple(L, SUP_SCRIPT__STOP, "sweep");
	lua_pushinteger(L, (lua_Integer)done);
	return 1;
}

static int l_log(lua_State *L)
{
	struct sup_script__msg m = {.op = SUP_SCRIPT__LOG};
	int n = lua_gettop(L);
	size_t at = 0;

	for (int i = 1; i <= n && at + 1 < sizeof(m.text); i++) {
		size_t len;
		const char *s = luaL_tolstring(L, i, &len);
		size_t room = sizeof(m.text) - 1 - at;

		if (i > 1 && room > 0) {
			m.text[at++] = ' ';
			room--;
		}
		if (len > room)
			len = room;
		memcpy(m.text + at, s, len);
		at += len;
		lua_pop(L, 1);
	}
	m.text[at] = '\0';
	api_request(L, &m, "log");
	return 0;
}

void sup_script__api_open(lua_State *L, int fd, const struct sup_script_config *cfg)
{
	static const luaL_Reg fns[] = {
		{"mode", l_mode},   {"row", l_row},     {"stop", l_stop},
		{"wait", l_wait},   {"rest", l_rest},   {"mark", l_mark},
		{"sample", l_sample}, {"heat", l_heat}, {"probe_stiffness", l_probe},
		{"trial", l_trial}, {"sweep", l_sweep}, {"log", l_log},
		{NULL, NULL},
	};
	struct api *a = lua_newuserdatauv(L, sizeof(*a), 0);

	a->fd = fd;
	a->heat_max_c = cfg->heat_max_c;
	lua_pushglobaltable(L);
	lua_insert(L, -2);
	luaL_setfuncs(L, fns, 1);
	lua_pop(L, 1);
}
