/* SPDX-License-Identifier: MIT */
/* The script's process: the sandbox, the limits that live inside it, the
 * requests to the parent. */
#include "script_internal.h"

#include <errno.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <lauxlib.h>

static void child_send(int fd, const struct sup_script__msg *m)
{
	ssize_t n;

	do
		n = send(fd, m, sizeof(*m), MSG_NOSIGNAL);
	while (n < 0 && errno == EINTR);
	if (n != (ssize_t)sizeof(*m))
		_exit(1); /* the parent is gone: nobody to tell */
}

void sup_script__fail_exit(int fd, const char *fmt, ...)
{
	struct sup_script__msg m;
	va_list ap;

	memset(&m, 0, sizeof(m));
	m.op = SUP_SCRIPT__FAIL;
	va_start(ap, fmt);
	vsnprintf(m.text, sizeof(m.text), fmt, ap);
	va_end(ap);
	if (fd >= 0)
		child_send(fd, &m);
	_exit(1);
}

int sup_script__call(int fd, struct sup_script__msg *m)
{
	uint32_t op = m->op;
	ssize_t n;

	child_send(fd, m);
	do
		n = recv(fd, m, sizeof(*m), 0);
	while (n < 0 && errno == EINTR);
	if (n != (ssize_t)sizeof(*m))
		_exit(1);
	if (m->op != op)
		sup_script__fail_exit(fd, "script: protocol: answer %u to request %u", m->op, op);
	m->text[sizeof(m->text) - 1] = '\0';
	return m->rc;
}

void sup_script__hook(lua_State *L, lua_Debug *ar)
{
	struct sup_script__sandbox *sb = sup_script__sandbox_of(L);

	lua_getinfo(L, "Sl", ar);
	if (sb->mem_tripped)
		sup_script__fail_exit(sb->fd, "%s:%d: memory limit of %zu bytes reached", ar->short_src,
				      sb->trip_line > 0 ? sb->trip_line : ar->currentline, sb->max);
	sb->instructions += SUP_SCRIPT__HOOK_EVERY;
	if (!(sb->instructions < sb->max_instructions))
		sup_script__fail_exit(sb->fd, "%s:%d: instruction limit of %llu reached", ar->short_src,
				      ar->currentline, (unsigned long long)sb->max_instructions);
}

void sup_script__child(int fd, pid_t parent, const char *name, const char *text, size_t len,
		       const struct sup_script_config *cfg)
{
	char chunkname[SUP_SCRIPT_LABEL_LEN + 2];

	/* A supervisor that dies takes its script with it: a restarted one
	 * must find none running (issue 15, "never resumes a script"). */
	prctl(PR_SET_PDEATHSIG, SIGKILL);
	if (getppid() != parent)
		_exit(1);
	lua_State *L = sup_script__state_new(cfg);

	if (!L)
		sup_script__fail_exit(fd, "%s: out of memory creating the interpreter", name);
	struct sup_script__sandbox *sb = sup_script__sandbox_of(L);

	sb->fd = fd;
	sup_script__api_open(L, fd, cfg);
	snprintf(chunkname, sizeof(chunkname), "=%s", name);
	int st = luaL_loadbufferx(L, text, len, chunkname, "t");

	if (st == LUA_OK) {
		sb->hooked = true;
		lua_sethook(L, sup_script__hook, LUA_MASKCOUNT, SUP_SCRIPT__HOOK_EVERY);
		st = lua_pcall(L, 0, 0, 0);
	}
	if (sb->mem_tripped || st == LUA_ERRMEM) {
		if (sb->trip_line > 0)
			sup_script__fail_exit(fd, "%s:%d: memory limit of %zu bytes reached", name,
					      sb->trip_line, sb->max);
		sup_script__fail_exit(fd, "%s: memory limit of %zu bytes reached", name, sb->max);
	}
	if (st != LUA_OK) {
		const char *msg = lua_tostring(L, -1);

		if (msg)
			sup_script__fail_exit(fd, "%s", msg);
		sup_script__fail_exit(fd, "%s: error object is a %s value", name, luaL_typename(L, -1));
	}
	struct sup_script__msg m;

	memset(&m, 0, sizeof(m));
	m.op = SUP_SCRIPT__DONE;
	child_send(fd, &m);
	_exit(0);
}
