/* SPDX-License-Identifier: MIT */
/*
 * aalr_cpu: the spin-wait hint, per architecture. [any]
 */
#ifndef AALR_CPU_H
#define AALR_CPU_H

#include <stdatomic.h>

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

#endif /* AALR_CPU_H */
