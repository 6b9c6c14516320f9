/* SPDX-License-Identifier: MIT */
/* For sup_script's own files only: the parent/child messages, the child's
 * entry point, the argument checks both sides apply. */
#ifndef SUP_SCRIPT_INTERNAL_H
#define SUP_SCRIPT_INTERNAL_H

#include "sup_script.h"

#include <sys/types.h>

#include <lua.h>

/* Requests (child -> parent). The parent answers each with the same op and
 * rc (0 or -errno), except the final ones (DONE, FAIL), which end the run. */
enum sup_script__op {
	SUP_SCRIPT__MODE = 1,
	SUP_SCRIPT__ROW,
	SUP_SCRIPT__STOP,
	SUP_SCRIPT__WAIT,
	SUP_SCRIPT__REST,
	SUP_SCRIPT__MARK,
	SUP_SCRIPT__SAMPLE,
	SUP_SCRIPT__HEAT,
	SUP_SCRIPT__PROBE,
	SUP_SCRIPT__TRIAL,
	SUP_SCRIPT__LOG,
	SUP_SCRIPT__PROGRESS,
	SUP_SCRIPT__DONE,
	SUP_SCRIPT__FAIL,  /* text: the reason */
	SUP_SCRIPT__OP_END,
};

/* One message. Parent and child are one program image (fork without
 * exec), so the layout is shared; the parent still checks every field. */
struct sup_script__msg {
	uint32_t op;
	int32_t rc;
	union {
		uint32_t mode;                   /* MODE */
		struct sup_script_row row;       /* ROW */
		double wait_s;                   /* WAIT, REST */
		struct {
			uint32_t zone_mask;
			double target_c;
		} heat;                          /* HEAT */
		struct {
			double k_nm_rad;
			uint32_t rigid;
		} probe;                         /* PROBE's answer */
		struct sup_script_sample sample; /* SAMPLE's answer */
		struct sup_script_trial trial;   /* TRIAL, both ways */
		struct sup_script_progress progress; /* PROGRESS */
	} u;
	char text[SUP_SCRIPT_TEXT_LEN];          /* MARK, LOG, FAIL */
};

/* The child: build the sandbox, run @text, report, exit. Never returns. */
void sup_script__child(int fd, pid_t parent, const char *name, const char *text, size_t len,
		       const struct sup_script_config *cfg) __attribute__((noreturn));

/* The limits' bookkeeping, the allocator's ud. */
struct sup_script__sandbox {
	lua_State *L;
	size_t used;
	size_t max;
	bool mem_tripped;
	bool hooked;               /* the count hook is set (the child's run) */
	uint64_t instructions;     /* counted by the hook, in steps of its period */
	uint64_t max_instructions;
	int fd;                    /* the child's socket; -1 in sup_script_check() */
	int trip_line;             /* the script's line when the cap tripped; -1 unknown */
};

/* Instructions between two calls of the count hook. */
#define SUP_SCRIPT__HOOK_EVERY 1000

/* A sandboxed state with the caps of @cfg (no hook yet); free with
 * sup_script__state_close(). NULL when out of memory. */
lua_State *sup_script__state_new(const struct sup_script_config *cfg);
void sup_script__state_close(lua_State *L);
struct sup_script__sandbox *sup_script__sandbox_of(lua_State *L);

/* The count hook: reports a limit to the parent and exits the child. */
void sup_script__hook(lua_State *L, lua_Debug *ar);

/* Child side: send FAIL with the formatted reason, exit. */
void sup_script__fail_exit(int fd, const char *fmt, ...)
	__attribute__((noreturn, format(printf, 2, 3)));

/* The in-range tests both sides apply; 0 or -EINVAL with a static *why. */
int sup_script__row_check(const struct sup_script_row *r, const char **why);
int sup_script__wait_check(double s, const char **why);
int sup_script__heat_check(uint32_t zone_mask, double target_c, double max_c, const char **why);
/* done <= total, total in [1, SUP_SCRIPT_MAX_TRIALS], left_s finite >= 0. */
int sup_script__progress_check(const struct sup_script_progress *p, const char **why);

/* Child side: send @m, wait for its answer in @m; its rc. A parent that
 * is gone ends the child. */
int sup_script__call(int fd, struct sup_script__msg *m);

/* The script API in @L (the child's), talking over @fd. */
void sup_script__api_open(lua_State *L, int fd, const struct sup_script_config *cfg);

#endif /* SUP_SCRIPT_INTERNAL_H */
