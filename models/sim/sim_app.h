/* SPDX-License-Identifier: MIT */
/* aalr-sim's process: what sim_main.c sets up and sim_loop.c runs. For the
 * program's own files only. */
#ifndef SIM_APP_H
#define SIM_APP_H

#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "aalr_shm.h"
#include "aalr_status.h"
#include "sim.h"

/* The step-time histogram: 1 us buckets up to 2 ms, the rest in the last. */
#define SIM_APP_HIST_US 2000

struct sim_app {
	struct sim_config cfg;
	double duration_s;            /* 0: until SIGTERM/SIGINT */
	int priority;                 /* SCHED_FIFO of the plant's threads, 0 none */
	struct sim_cmd hw_error;      /* --hw-error at start; kind 0: none */
	struct sim_plant *plant;
	pthread_mutex_t lock;         /* the plant: step thread, bus thread, commands */
	int pty;                      /* the master side */
	int keep_slave;               /* held open so the master never reads EIO */
	char slave[64];
	int fifo;
	char fifo_path[SIM_PATH_SIZE + 8];
	int dir_lock, link_lock;      /* flock'd while we live */
	char dir_lock_path[SIM_PATH_SIZE + 16], link_lock_path[SIM_PATH_SIZE + 8];
	bool link_made;
	bool sensor_made[SIM_MAX_ZONES];
	bool sensor_hung[SIM_MAX_ZONES]; /* its file is sim_w1_hang()'s FIFO */
	struct aalr_shm *shm;
	struct aalr_status truth;
	struct sim_heater_in heat[SIM_MAX_ZONES];
	struct sim_wire wire;
	atomic_bool stop;
	atomic_uint_fast64_t steps_run; /* the step thread's: readiness waits for one */
	uint64_t hist[SIM_APP_HIST_US + 1]; /* step thread's only */
	uint64_t late, skipped;
};

/* The stop request of SIGTERM/SIGINT (set by the handler). */
extern volatile sig_atomic_t sim_app__signalled;

/* sim_loop.c: the threads and the main loop. */
void *sim_app__step_thread(void *arg);
void *sim_app__bus_thread(void *arg);
/* Write every zone's sensor file now (unless frozen); 0 or the first -errno. */
int sim_app__write_sensors(struct sim_app *a);
/* Serve the FIFO and the sensor period until a signal or the duration. */
void sim_app__main_loop(struct sim_app *a);
/* The summary of the step times: p50, p99 and max, us. */
void sim_app__step_stats(const struct sim_app *a, double *p50_us, double *p99_us,
			 double *max_us);

#endif /* SIM_APP_H */
