/* SPDX-License-Identifier: MIT */
/* aalr-rt's start and end: everything opened in an order that leaves
 * nothing behind when a step refuses, and closed in the reverse order. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"
#include "rtapp.h"

/* The Return Delay Time the servos may still have from before (the
 * factory's 500 us, at most 508): bring-up's deadlines allow for it. */
#define RTAPP_RDT_UNKNOWN_US 508u
/* A servo that is there answers one of a few tries; on a loaded machine
 * (or a settling adapter) the tries go on for up to a second. */
#define RTAPP_PING_TRIES 3
#define RTAPP_TRY_NS 1000000000LL

static int64_t mono_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int open_segment(struct rtapp *a, const struct rtapp_config *cfg, char *err,
			size_t errlen)
{
	struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS];
	struct aalr_shm_config sc;
	char why[200];
	size_t size;
	void *mem;
	int ret;

	aalr_client_shm_config(&sc, &cfg->where, specs);
	if (cfg->use_group) {
		struct group *g = getgrnam(cfg->group);

		if (!g)
			return aalr_fail(err, errlen, -EINVAL, "shm.group %s: no such group",
					 cfg->group);
		sc.use_group = true;
		sc.group = g->gr_gid;
	}
	ret = aalr_shm_create(&a->shm, &sc, why, sizeof(why));
	if (ret == -EEXIST)
		return aalr_fail(err, errlen, ret, "another aalr-rt holds %s (%s)", sc.name, why);
	if (ret != 0)
		return aalr_fail(err, errlen, ret, "%s: %s", sc.name, why);
	ret = aalr_client_format(a->shm, why, sizeof(why));
	if (ret != 0)
		return aalr_fail(err, errlen, ret, "%s: %s", sc.name, why);
	mem = aalr_shm_region(a->shm, AALR_ABI_SETPOINTS, &size);
	ret = aalr_ring_attach(&a->setpoints, mem, size, AALR_RING_CONSUMER,
			       sizeof(struct aalr_abi_setpoint), AALR_ABI_SETPOINT_CAPACITY);
	mem = aalr_shm_region(a->shm, AALR_ABI_TELEMETRY, &size);
	if (!ret)
		ret = aalr_ring_attach(&a->telemetry, mem, size, AALR_RING_PRODUCER,
				       sizeof(struct aalr_abi_telemetry),
				       AALR_ABI_TELEMETRY_CAPACITY);
	mem = aalr_shm_region(a->shm, AALR_ABI_EVENTS, &size);
	if (!ret)
		ret = aalr_ring_attach(&a->events, mem, size, AALR_RING_PRODUCER,
				       sizeof(struct aalr_abi_event), AALR_ABI_EVENT_CAPACITY);
	mem = aalr_shm_region(a->shm, AALR_ABI_STATUS, &size);
	if (!ret)
		ret = aalr_status_attach(&a->status, mem, size, sizeof(struct aalr_abi_status));
	a->lease = aalr_shm_region(a->shm, AALR_ABI_LEASE, &size);
	if (ret || !a->lease)
		return aalr_fail(err, errlen, ret ? ret : -EMSGSIZE,
				 "%s: the regions just formatted do not attach", sc.name);
	return 0;
}

/*
 * Another aalr-rt on the same port (with another segment name) would
 * take every other reply: one flock on the device, for as long as this
 * process runs (the kernel drops it however the process ends).
 */
static int lock_port(struct rtapp *a, const char *path, char real[PATH_MAX], char *err,
		     size_t errlen)
{
	if (!realpath(path, real))
		return aalr_fail(err, errlen, -errno, "bus.port %s: %s", path, strerror(errno));
	a->port_lock = open(real, O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
	if (a->port_lock < 0)
		return aalr_fail(err, errlen, -errno, "bus.port %s: %s", path, strerror(errno));
	if (flock(a->port_lock, LOCK_EX | LOCK_NB) != 0)
		return aalr_fail(err, errlen, -EBUSY,
				 "bus.port %s: held by another aalr-rt (its lock on %s)", path, real);
	return 0;
}

static int write_u(struct rtapp *a, uint8_t id, uint16_t addr, uint16_t size, uint32_t v)
{
	uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};

	return dxl_bus_write(a->bus, id, addr, b, size);
}

static bool again(int tries, int64_t t0_ns)
{
	return tries < RTAPP_PING_TRIES || mono_ns() - t0_ns < RTAPP_TRY_NS;
}

/* Ping every servo (naming every one missing, or of another model), then
 * torque off and the settings, servo by servo. */

static int bring_up_servos(struct rtapp *a, const struct rtapp_config *cfg, const char *port,
			   char *err, size_t errlen)
{
	char missing[160] = "";
	size_t n_missing = 0, off = 0;

	dxl_bus_set_timing(a->bus, RTAPP_RDT_UNKNOWN_US, cfg->margin_us);
	for (uint32_t i = 0; i < cfg->n_arms; i++) {
		uint16_t model = 0;
		uint8_t fw = 0;
		int ret = -ETIMEDOUT;

		/* A few tries: the first packet after the port opened (or after
		 * the line's rate changed) may be lost to an adapter or servo
		 * still settling; a servo that is there answers one of them. */
		int64_t t0 = mono_ns();

		for (int tries = 0; again(tries, t0) && ret < 0 && ret != -ENODEV; tries++)
			ret = dxl_bus_ping(a->bus, cfg->servo_id[i], &model, &fw);

		if (ret == -ENODEV)
			return aalr_fail(err, errlen, ret, "bus %s: the port went away", port);
		if (ret < 0) {
			if (off < sizeof(missing))
				off += (size_t)snprintf(missing + off, sizeof(missing) - off, "%s%u",
							n_missing ? ", " : "", cfg->servo_id[i]);
			n_missing++;
			continue;
		}
		if (model != DXL_XW540_T140_MODEL)
			return aalr_fail(err, errlen, -ENODEV,
					 "bus %s: servo ID %u is model %u, want %u (XW540-T140)",
					 port, cfg->servo_id[i], model, DXL_XW540_T140_MODEL);
	}
	if (n_missing)
		return aalr_fail(err, errlen, -ENODEV,
				 "bus %s at %u baud: servo ID%s %s did not answer", port,
				 cfg->link.baud, n_missing > 1 ? "s" : "", missing);
	for (uint32_t i = 0; i < cfg->n_arms; i++) {
		/* In this order: torque off first (the EEPROM items refuse writes
		 * with torque on); the watchdog cleared (a controller before us
		 * may have died and tripped it: the servo then refuses the rest),
		 * profiles off (the goals are the trajectory, sample by sample),
		 * the watchdog armed last. */
		const struct {
			const char *what;
			uint16_t addr, size;
			uint32_t value;
		} set[] = {
			{"Torque Enable", DXL_ADDR_TORQUE_ENABLE, DXL_SIZE_TORQUE_ENABLE, 0},
			{"Bus Watchdog", DXL_ADDR_BUS_WATCHDOG, DXL_SIZE_BUS_WATCHDOG, 0},
			{"Operating Mode", DXL_ADDR_OPERATING_MODE, DXL_SIZE_OPERATING_MODE, 3},
			{"Return Delay Time", DXL_ADDR_RETURN_DELAY_TIME, DXL_SIZE_RETURN_DELAY_TIME,
			 cfg->return_delay_us / 2},
			{"Min Position Limit", DXL_ADDR_MIN_POSITION_LIMIT,
			 DXL_SIZE_MIN_POSITION_LIMIT, (uint32_t)cfg->lo_raw[i]},
			{"Max Position Limit", DXL_ADDR_MAX_POSITION_LIMIT,
			 DXL_SIZE_MAX_POSITION_LIMIT, (uint32_t)cfg->hi_raw[i]},
			{"Profile Acceleration", DXL_ADDR_PROFILE_ACCELERATION,
			 DXL_SIZE_PROFILE_ACCELERATION, 0},
			{"Profile Velocity", DXL_ADDR_PROFILE_VELOCITY, DXL_SIZE_PROFILE_VELOCITY, 0},
			{"Bus Watchdog", DXL_ADDR_BUS_WATCHDOG, DXL_SIZE_BUS_WATCHDOG,
			 cfg->watchdog_units},
		};

		for (size_t k = 0; k < sizeof(set) / sizeof(set[0]); k++) {
			int ret = -ETIMEDOUT;
			int64_t t0 = mono_ns();

			/* Writes are idempotent: a reply lost (a loaded machine, a
			 * settling adapter) is retried, as the pings are. */
			for (int tries = 0; again(tries, t0) && (ret == -ETIMEDOUT || ret == -EIO);
			     tries++)
				ret = write_u(a, cfg->servo_id[i], set[k].addr, set[k].size,
					      set[k].value);

			if (ret < 0)
				return aalr_fail(err, errlen, ret, "bus %s: servo ID %u: %s := %u: %s",
						 port, cfg->servo_id[i], set[k].what, set[k].value,
						 strerror(-ret));
		}
	}
	dxl_bus_set_timing(a->bus, cfg->return_delay_us, cfg->margin_us);
	return 0;
}

int rtapp_open(struct rtapp *a, const struct rtapp_config *cfg, char *err, size_t errlen)
{
	char port[PATH_MAX], locked[PATH_MAX];
	struct dxl_link_info info;
	char why[320];
	int ret;

	memset(a, 0, sizeof(*a));
	a->cfg = cfg;
	a->port_lock = -1;
	a->pid = (int32_t)getpid();
	ret = open_segment(a, cfg, err, errlen);
	if (ret)
		goto fail;
	/* The port is locked before the bus opens it: an open flushes the
	 * line, which would take the pending replies of an aalr-rt already
	 * on it (found by USB id, the adapter is looked up first). */
	ret = dxl_link_find(&cfg->link, port, sizeof(port), why, sizeof(why));
	if (ret) {
		aalr_fail(err, errlen, ret, "bus: %s", why);
		goto fail;
	}
	ret = lock_port(a, port, locked, err, errlen);
	if (ret)
		goto fail;
	ret = dxl_bus_open(&a->bus, &cfg->link, &info, why, sizeof(why));
	if (ret) {
		a->bus = NULL;
		aalr_fail(err, errlen, ret, "bus: %s", why);
		goto fail;
	}
	if (strcmp(info.path, locked) != 0) {
		/* the adapter was unplugged and came back between the two */
		ret = aalr_fail(err, errlen, -EAGAIN, "bus: the adapter moved from %s to %s while "
				"opening it; start again", locked, info.path);
		goto fail;
	}
	memcpy(a->link_warning, info.warning, sizeof(a->link_warning));
	ret = bring_up_servos(a, cfg, info.path, err, errlen);
	if (ret)
		goto fail;
	for (uint32_t z = 0; z < cfg->n_zones; z++) {
		ret = heater_open(&a->heater[z], &cfg->heater[z], why, sizeof(why));
		if (ret) {
			a->heater[z] = NULL;
			aalr_fail(err, errlen, ret, "zone %u heater: %s", z + 1, why);
			goto fail;
		}
	}
	for (uint32_t z = 0; z < cfg->n_zones; z++) {
		for (uint32_t s = 0; s < cfg->n_sensors[z]; s++) {
			ret = tsens_reader_start(&a->reader[z][s], &cfg->sensor[z][s],
						 cfg->sensor_period_ms[z], why, sizeof(why));
			if (ret) {
				a->reader[z][s] = NULL;
				aalr_fail(err, errlen, ret, "zone %u sensor %u: %s", z + 1, s + 1, why);
				goto fail;
			}
		}
	}
	return aalr_fail(err, errlen, 0, "%s", "");
fail:
	rtapp_close(a);
	return ret;
}

int rtapp_publish(struct rtapp *a, char *err, size_t errlen)
{
	int ret = ctrl_init(&a->ctrl, &a->cfg->ctrl, mono_ns(), err, errlen);

	if (ret)
		return ret;
	/* The first status before anyone can attach: a reader never sees
	 * "never written" from a running aalr-rt. */
	ctrl_status(&a->ctrl, &a->st_buf);
	a->st_buf.degraded = atomic_load(&a->degraded);
	aalr_status_write(&a->status, &a->st_buf);
	ret = aalr_shm_publish(a->shm);
	if (ret)
		return aalr_fail(err, errlen, ret, "the segment: publish: %s", strerror(-ret));
	return 0;
}

void rtapp_close(struct rtapp *a)
{
	for (uint32_t z = 0; z < CTRL_MAX_ZONES; z++) {
		heater_close(a->heater[z]); /* drives it low first */
		a->heater[z] = NULL;
	}
	for (uint32_t z = 0; z < CTRL_MAX_ZONES; z++)
		for (uint32_t s = 0; s < CTRL_MAX_SENSORS; s++) {
			tsens_reader_stop(a->reader[z][s]);
			a->reader[z][s] = NULL;
		}
	if (a->bus && dxl_bus_sync_read_pending(a->bus)) {
		uint8_t rx[sizeof(a->rx)];
		int res[CTRL_MAX_ARMS];

		(void)dxl_bus_sync_read_finish(a->bus, 1, rx, res);
	}
	dxl_bus_close(a->bus);
	a->bus = NULL;
	if (a->port_lock >= 0)
		close(a->port_lock);
	a->port_lock = -1;
	aalr_shm_close(a->shm); /* unlinks the name */
	a->shm = NULL;
}
