/* SPDX-License-Identifier: MIT */
/*
 * Starting a program of this build from a test, also in the arm64 cross tree,
 * where ctest sets AALR_EMU to the emulator's command line ("qemu-aarch64-static
 * -cpu cortex-a76 -L ..."): the kernel of an amd64 CI machine cannot exec an
 * arm64 binary unless binfmt_misc is registered, so the test puts the emulator
 * in front. Without AALR_EMU (every native build) these are plain execv().
 * Header-only, for tests.
 */
#ifndef AALR_EMU_H
#define AALR_EMU_H

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Why a case that attaches a segment from a second process cannot run emulated:
 * shm/region records its creator's start time from /proc/PID/stat and an attacher
 * compares it with the kernel's, but qemu-user answers a process's reads of its
 * own stat file with a start time of its own making. */
#define AALR_EMU_WHY_PROC_STAT                                                   \
	"qemu-user fakes a process's own /proc/PID/stat start time, so another "  \
	"process's attach takes the segment's creator for gone (stale)"

/* In a case that cannot run emulated: print why and skip it (cmocka's skip()
 * returns from the case). */
#define AALR_EMU_SKIP(why)                                                       \
	do {                                                                      \
		if (aalr_emu()[0]) {                                              \
			print_message("SKIP under qemu-user: %s\n", why);         \
			skip();                                                   \
		}                                                                 \
	} while (0)

#define AALR_EMU_MAX_WORDS 16
#define AALR_EMU_MAX_ARGS 64

/* The emulator's command line, or "" (native). */
static inline const char *aalr_emu(void)
{
	const char *e = getenv("AALR_EMU");

	return e ? e : "";
}

/* execv(@path, @argv), through the emulator when there is one. Returns only
 * on failure, -1 with errno. Uses the stack only (safe after fork). */
static inline int aalr_emu_execv(const char *path, char *const argv[])
{
	char words[512];
	char *args[AALR_EMU_MAX_WORDS + AALR_EMU_MAX_ARGS + 2];
	size_t n = 0, len = strlen(aalr_emu());

	if (len == 0)
		return execv(path, argv);
	if (len >= sizeof(words)) {
		errno = E2BIG;
		return -1;
	}
	memcpy(words, aalr_emu(), len + 1);
	for (char *w = words; *w && n < AALR_EMU_MAX_WORDS;) {
		while (*w == ' ')
			*w++ = '\0';
		if (!*w)
			break;
		args[n++] = w;
		while (*w && *w != ' ')
			w++;
	}
	args[n++] = (char *)path;
	for (size_t i = 1; argv[0] && argv[i] && i < AALR_EMU_MAX_ARGS; i++)
		args[n++] = argv[i];
	args[n] = NULL;
	return execvp(args[0], args);
}

/* Re-exec this test binary with @argv: "/proc/self/exe" natively; under
 * qemu-user /proc/self/exe names qemu, whose readlink answers the guest's path. */
static inline int aalr_emu_exec_self(char *const argv[])
{
	char self[PATH_MAX];
	ssize_t n;

	if (!aalr_emu()[0])
		return execv("/proc/self/exe", argv);
	n = readlink("/proc/self/exe", self, sizeof(self) - 1);
	if (n <= 0)
		return -1;
	self[n] = '\0';
	return aalr_emu_execv(self, argv);
}

#endif /* AALR_EMU_H */
