/* SPDX-License-Identifier: MIT */
/*
 * The no-allocation proof of [rt] functions (STYLE: setup allocates, the step
 * computes). A test executable linked through aalr_add_test(... NOMALLOC)
 * gets -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free: every
 * call of those in the test and in the libraries it links comes here first.
 * Between aalr_nomalloc_begin() and aalr_nomalloc_end() each one made by
 * the calling thread is counted (the counters are thread-local, so a
 * helper thread of the module under test, such as tsens's reader, or the
 * test's own main thread, do not count); the test asserts the count is 0
 * over its N steps. Call begin and end on the thread that runs the steps.
 *
 * Include in exactly one .c file of a test executable (it defines the
 * wrappers). Calls made inside shared libraries (libc, libgpiod,
 * libserialport) to their own allocator are not seen: --wrap rewrites the
 * references of the objects linked into the executable only.
 */
#ifndef AALR_NOMALLOC_H
#define AALR_NOMALLOC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdlib.h>

/* The linker dictates these names (ld --wrap=SYMBOL): the one place where a
 * reserved identifier cannot be avoided. */
#if defined(__clang__)
#pragma clang diagnostic push
#pragma clang diagnostic ignored "-Wreserved-identifier"
#endif
void *__real_malloc(size_t size);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t size);
void __real_free(void *p);
void *__wrap_malloc(size_t size);
void *__wrap_calloc(size_t n, size_t size);
void *__wrap_realloc(void *p, size_t size);
void __wrap_free(void *p);

/* volatile: the compiler takes malloc for a builtin that reads no global of
 * ours, and would otherwise move the stores of these across the calls (the
 * self-test saw the span's start sunk below the malloc it should count). */
static _Thread_local volatile bool aalr_nomalloc__counting;
static _Thread_local volatile unsigned aalr_nomalloc__calls;

void *__wrap_malloc(size_t size)
{
	aalr_nomalloc__calls += aalr_nomalloc__counting;
	return __real_malloc(size);
}

void *__wrap_calloc(size_t n, size_t size)
{
	aalr_nomalloc__calls += aalr_nomalloc__counting;
	return __real_calloc(n, size);
}

void *__wrap_realloc(void *p, size_t size)
{
	aalr_nomalloc__calls += aalr_nomalloc__counting;
	return __real_realloc(p, size);
}

void __wrap_free(void *p)
{
	aalr_nomalloc__calls += aalr_nomalloc__counting && p;
	__real_free(p);
}
#if defined(__clang__)
#pragma clang diagnostic pop
#endif

/* Start counting allocator calls (from zero). */
static inline void aalr_nomalloc_begin(void)
{
	aalr_nomalloc__calls = 0;
	aalr_nomalloc__counting = true;
}

/* Stop counting; returns the calls made since aalr_nomalloc_begin(). */
static inline unsigned aalr_nomalloc_end(void)
{
	aalr_nomalloc__counting = false;
	return aalr_nomalloc__calls;
}

/* The proof's own check: a real malloc and free inside a counted span are
 * seen (2), so a count of 0 means something. The volatile keeps the compiler
 * from removing the pair. */
static inline unsigned aalr_nomalloc_selftest(void)
{
	void *volatile p;

	aalr_nomalloc_begin();
	p = malloc(16);
	free(p);
	return aalr_nomalloc_end();
}

#endif /* AALR_NOMALLOC_H */
