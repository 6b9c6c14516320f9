/* SPDX-License-Identifier: MIT */
/* The sandboxed Lua state: the capped allocator, the libraries a script
 * gets, a text-only load. */
#include "script_internal.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include <lauxlib.h>
#include <lualib.h>

/* The current line of the innermost Lua function. lua_getstack/lua_getinfo
 * with "l" only read the call chain, which is whole whenever the allocator
 * runs (a new CallInfo is linked after its allocation). */
static int sandbox_line(lua_State *L)
{
	lua_Debug ar;

	for (int level = 0; lua_getstack(L, level, &ar); level++) {
		if (lua_getinfo(L, "l", &ar) && ar.currentline > 0)
			return ar.currentline;
	}
	return -1;
}

static void *sandbox_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
	struct sup_script__sandbox *sb = ud;
	/* With ptr NULL, osize is the type of the object, not a size (lua_Alloc). */
	size_t old = ptr ? osize : 0;

	if (nsize == 0) {
		free(ptr);
		sb->used -= old;
		return NULL;
	}
	if (nsize > old && !(nsize - old <= sb->max - sb->used)) {
		if (!sb->mem_tripped && sb->hooked)
			sb->trip_line = sandbox_line(sb->L);
		sb->mem_tripped = true;
		/* The error that follows may be caught by pcall: the hook, on
		 * the next instruction, ends the run anyway (lua_sethook is
		 * safe from anywhere, lua.h says so of signal handlers). */
		if (sb->L && sb->hooked)
			lua_sethook(sb->L, sup_script__hook, LUA_MASKCOUNT, 1);
		return NULL;
	}
	void *p = realloc(ptr, nsize);

	if (p)
		sb->used = sb->used - old + nsize;
	return p;
}

/* load() with text chunks only: a binary chunk can crash the VM (Lua
 * does not verify bytecode). Same arguments as the base library's for a
 * string chunk; a reader function is refused. */
static int sandbox_load(lua_State *L)
{
	size_t n;
	const char *s = lua_tolstring(L, 1, &n);

	if (!s)
		return luaL_error(L, "load: the chunk must be a string (text only in scripts)");
	const char *chunkname = luaL_optstring(L, 2, "=(load)");

	if (luaL_loadbufferx(L, s, n, chunkname, "t") != LUA_OK) {
		luaL_pushfail(L);
		lua_insert(L, -2);
		return 2;
	}
	if (!lua_isnone(L, 4)) {
		lua_pushvalue(L, 4);
		if (!lua_setupvalue(L, -2, 1))
			lua_pop(L, 1);
	}
	return 1;
}

static void sandbox_remove(lua_State *L, const char *table, const char *field)
{
	if (table) {
		lua_getglobal(L, table);
		lua_pushnil(L);
		lua_setfield(L, -2, field);
		lua_pop(L, 1);
	} else {
		lua_pushnil(L);
		lua_setglobal(L, field);
	}
}

static int sandbox_open(lua_State *L)
{
	static const luaL_Reg libs[] = {
		{LUA_GNAME, luaopen_base},
		{LUA_STRLIBNAME, luaopen_string},
		{LUA_TABLIBNAME, luaopen_table},
		{LUA_MATHLIBNAME, luaopen_math},
	};

	for (size_t i = 0; i < sizeof(libs) / sizeof(libs[0]); i++) {
		luaL_requiref(L, libs[i].name, libs[i].func, 1);
		lua_pop(L, 1);
	}
	/* Files (dofile, loadfile), the process's stdout (print; log()
	 * replaces it), the collector's switches (collectgarbage("stop")
	 * would hide garbage from the cap until it trips on live data),
	 * bytecode (string.dump is only useful with a binary load). */
	sandbox_remove(L, NULL, "dofile");
	sandbox_remove(L, NULL, "loadfile");
	sandbox_remove(L, NULL, "print");
	sandbox_remove(L, NULL, "collectgarbage");
	sandbox_remove(L, LUA_STRLIBNAME, "dump");
	lua_pushcfunction(L, sandbox_load);
	lua_setglobal(L, "load");
	return 0;
}

lua_State *sup_script__state_new(const struct sup_script_config *cfg)
{
	struct sup_script__sandbox *sb = calloc(1, sizeof(*sb));

	if (!sb)
		return NULL;
	sb->max = cfg->mem_max_bytes;
	sb->max_instructions = cfg->max_instructions;
	sb->fd = -1;
	sb->trip_line = -1;
	lua_State *L = lua_newstate(sandbox_alloc, sb);

	if (!L) {
		free(sb);
		return NULL;
	}
	sb->L = L;
	/* Protected: a cap too small for the libraries is an error, not a panic. */
	lua_pushcfunction(L, sandbox_open);
	if (lua_pcall(L, 0, 0, 0) != LUA_OK) {
		lua_close(L);
		free(sb);
		return NULL;
	}
	return L;
}

struct sup_script__sandbox *sup_script__sandbox_of(lua_State *L)
{
	void *ud;

	lua_getallocf(L, &ud);
	return ud;
}

void sup_script__state_close(lua_State *L)
{
	if (!L)
		return;
	struct sup_script__sandbox *sb = sup_script__sandbox_of(L);

	lua_close(L);
	free(sb);
}
