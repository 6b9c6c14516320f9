/* SPDX-License-Identifier: MIT */
/*
 * aalr_cpu: spin-wait and prefetch hints, per architecture. [any]
 */
#ifndef AALR_CPU_H
#define AALR_CPU_H

#include <stdatomic.h>
#include <stdbool.h>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

/* Tell the core we are spinning (x86 PAUSE, Arm YIELD); a compiler barrier
 * elsewhere. */
static inline void aalr_cpu_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
	__builtin_ia32_pause();
#elif defined(__aarch64__) || defined(__arm__)
	__asm__ __volatile__("yield" ::: "memory");
#else
	atomic_signal_fence(memory_order_seq_cst);
#endif
}

/*
 * Whether aalr_cpu_prefetch_write() does anything here. x86 has PREFETCHW
 * only where CPUID says PRFCHW (older Intel cores fault on it), so ask once
 * at setup; Arm always has PRFM PSTL1KEEP. [init]
 */
static inline bool aalr_cpu_has_prefetch_write(void)
{
#if defined(__x86_64__) || defined(__i386__)
	unsigned a, b, c, d;

	return __get_cpuid(0x80000001u, &a, &b, &c, &d) && (c & bit_PRFCHW);
#elif defined(__aarch64__)
	return true;
#else
	return false;
#endif
}

/*
 * Ask for the cache line at @p in a writable state ahead of a store, so that
 * taking it from another core does not hold up the store buffer. Only call
 * where aalr_cpu_has_prefetch_write() said yes. [any]
 */
static inline void aalr_cpu_prefetch_write(const void *p)
{
#if defined(__x86_64__) || defined(__i386__)
	__asm__ __volatile__("prefetchw %0" : : "m"(*(const char *)p));
#elif defined(__aarch64__)
	__builtin_prefetch(p, 1, 3);
#else
	(void)p;
#endif
}

#endif /* AALR_CPU_H */
