/* SPDX-License-Identifier: MIT */
/* The plant: the emulated servos, the arms' water, the body and the joints' heat; see sim.h. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "dxl_proto.h"
#include "sim.h"
#include "swim.h"
#include "tmodel.h"

#define DEG (M_PI / 180.0)
/* Air's density: the arms and the body move through it with no water. */
#define AIR_RHO_KG_M3 1.2

struct sim_plant {
	struct sim_config cfg;
	struct dxl_emu *emu;
	struct swim swim;
	struct tmodel zone[SIM_MAX_ZONES];
	uint32_t faults[SIM_MAX_ZONES];
	bool heating[SIM_MAX_ZONES], writer_alive[SIM_MAX_ZONES];
	double written_c[SIM_MAX_ZONES], on_s[SIM_MAX_ZONES];
	uint64_t writes[SIM_MAX_ZONES];
	uint64_t silent[4]; /* one bit per servo ID 0..252 */
	bool clamped;
	double clamp_deg[SIM_MAX_ARMS]; /* each shaft's angle when the clamp closed */
	double clamp_nm[SIM_MAX_ARMS];
	uint64_t rx, tx, replies, silenced, late, skipped, step_ns_max;
	uint32_t medium_changes;
};

void sim_config_default(struct sim_config *c)
{
	memset(c, 0, sizeof(*c));
	c->n_arms = 4;
	for (unsigned i = 0; i < SIM_MAX_ARMS; i++)
		c->arm[i] = (struct sim_arm_config){
			.servo_id = (uint8_t)(i + 1), .direction = i % 2 ? -1 : 1, .zero_offset_deg = 180};
	c->baud = 1000000;
	c->initial_c = 20;
	c->ambient_c = 20;
	c->wire_pacing = true;
	c->latency_timer_ms = 1;
	c->sensor_period_ms = 750;
	strcpy(c->state_dir, "/tmp/aalr-sim");
	strcpy(c->link, "/tmp/aalr-sim/dxl");
	strcpy(c->truth_shm, SIM_TRUTH_DEFAULT_SHM);
}

static int check_arms(const struct sim_config *c, const char **why)
{
	if (!(c->n_arms >= 1 && c->n_arms <= SIM_MAX_ARMS)) {
		*why = "arms: want 1..4";
		return -EINVAL;
	}
	for (unsigned i = 0; i < c->n_arms; i++) {
		const struct sim_arm_config *a = &c->arm[i];

		if (!(a->servo_id <= DXL_MAX_ID) || !(a->direction == 1 || a->direction == -1) ||
		    !(a->zero_offset_deg >= 0 && a->zero_offset_deg < 360) ||
		    !(a->zone <= c->n_zones)) {
			*why = "arm: servo ID 0..252, direction 1 or -1, zero offset in [0, 360) deg, "
			       "zone 0..zones";
			return -EINVAL;
		}
		for (unsigned j = 0; j < i; j++)
			if (c->arm[j].servo_id == a->servo_id) {
				*why = "arm: two arms with one servo ID";
				return -EINVAL;
			}
	}
	return 0;
}

int sim_config_check(const struct sim_config *c, const char **why)
{
	const char *w = NULL;

	if (!(c->n_zones <= SIM_MAX_ZONES)) {
		w = "zones: want 0..4";
	} else if (check_arms(c, &w) != 0) {
		/* w says why */
	} else if (dxl_baud_code(c->baud) < 0) {
		w = "baud: want 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000 or 4500000";
	} else if (!(c->initial_c >= -20 && c->initial_c <= 60)) {
		w = "initial temperature: want [-20, 60] degC";
	} else if (!(c->ambient_c >= SIM_AMBIENT_MIN_C && c->ambient_c <= SIM_AMBIENT_MAX_C)) {
		w = "ambient: want [-20, 50] degC";
	} else if (!(c->medium <= SIM_MEDIUM_ROWING) || !(c->body <= SIM_BODY_PLANAR)) {
		w = "medium air|water|rowing, body rail|held|planar";
	} else if (!(c->latency_timer_ms <= 255)) {
		w = "latency timer: want [0, 255] ms";
	} else if (!(c->sensor_period_ms >= 100 && c->sensor_period_ms <= 10000)) {
		w = "sensor period: want [100, 10000] ms";
	} else {
		return 0;
	}
	if (why)
		*why = w;
	return -EINVAL;
}

static double medium_h(enum sim_medium m)
{
	return m == SIM_MEDIUM_AIR ? TMODEL_H_AIR : m == SIM_MEDIUM_WATER ? TMODEL_H_WATER
									   : TMODEL_H_ROWING;
}

static double medium_rho(enum sim_medium m)
{
	struct hydro_params hp;

	if (m == SIM_MEDIUM_AIR)
		return AIR_RHO_KG_M3;
	hydro_params_default(&hp);
	return hp.rho_kg_m3;
}

static void swim_setup(struct swim_config *sc, const struct sim_config *c)
{
	swim_config_default(sc);
	sc->dt_s = SIM_STEP_S;
	sc->four_arms = true;
	sc->body = c->body == SIM_BODY_PLANAR ? SWIM_PLANAR
		   : c->body == SIM_BODY_HELD ? SWIM_HELD : SWIM_RAIL;
	if (c->medium == SIM_MEDIUM_AIR) {
		sc->hydro.rho_kg_m3 = AIR_RHO_KG_M3;
		sc->bodyp.surge.rho_kg_m3 = AIR_RHO_KG_M3;
	}
}

/* The robot moved into medium @m at @ambient_c: the joints keep their heat
 * and phase, the arms and the body their motion; what surrounds them takes
 * the values sim_plant_new() would have given them. swim copied its
 * config's fluid into the body models at init, so each copy is set. */
static void medium_set(struct sim_plant *p, enum sim_medium m, double ambient_c)
{
	double rho = medium_rho(m);

	p->cfg.medium = m;
	p->cfg.ambient_c = ambient_c;
	for (unsigned z = 0; z < p->cfg.n_zones; z++) {
		p->zone[z].cfg.h_w_m2k = medium_h(m);
		p->zone[z].cfg.ambient_c = ambient_c;
	}
	p->swim.cfg.hydro.rho_kg_m3 = rho;
	p->swim.cfg.bodyp.surge.rho_kg_m3 = rho;
	p->swim.rail.p.rho_kg_m3 = rho;
	p->swim.planar.p.surge.rho_kg_m3 = rho;
	p->medium_changes++;
}

static void zone_setup(struct tmodel *m, const struct sim_config *c)
{
	struct tmodel_config tc;

	tmodel_config_default(&tc);
	tc.ambient_c = c->ambient_c;
	tc.h_w_m2k = medium_h(c->medium);
	tc.start_c = c->initial_c;
	tc.start_liquid = c->initial_c > TMODEL_MELT_C ? 1.0 : 0.0;
	tmodel_init(m, &tc);
}

/* The fixture closes on the shafts where they are. */
static void clamp_close(struct sim_plant *p)
{
	for (unsigned i = 0; i < p->cfg.n_arms; i++) {
		double pos_rad = 0, vel_rad_s = 0;

		dxl_emu_motion(p->emu, p->cfg.arm[i].servo_id, &pos_rad, &vel_rad_s);
		p->clamp_deg[i] = pos_rad / DEG;
		p->clamp_nm[i] = 0;
	}
	p->clamped = true;
}

/* Arm @i's joints' liquid fraction: its zone's model, else initial_c's
 * phase (tmodel's start rule). */
static double arm_liquid(const struct sim_plant *p, unsigned i)
{
	unsigned z = p->cfg.arm[i].zone;

	if (z >= 1 && z <= p->cfg.n_zones)
		return p->zone[z - 1].phi;
	return p->cfg.initial_c > TMODEL_MELT_C ? 1.0 : 0.0;
}

int sim_clamp_torque(double liquid, double deflection_deg, double *torque_nm)
{
	struct tmodel_stiffness k;

	if (!(liquid >= 0 && liquid <= 1) || !(deflection_deg >= -90 && deflection_deg <= 90))
		return -EINVAL;
	tmodel_joint_stiffness(liquid, &k);
	*torque_nm = -k.k_rowing_nm_rad * deflection_deg * DEG;
	return 0;
}

/* The clamped joint on arm @i's shaft; a shaft driven beyond the
 * fixture's +-90 deg is held at its bound (the torque there). */
static double clamp_load(struct sim_plant *p, unsigned i, double shaft_deg)
{
	double d = shaft_deg - p->clamp_deg[i], nm = 0;

	d = d > 90 ? 90 : d < -90 ? -90 : d;
	if (sim_clamp_torque(arm_liquid(p, i), d, &nm) != 0)
		nm = 0; /* a NaN shaft: the emulator's own state is broken, no load to add */
	p->clamp_nm[i] = nm;
	return nm;
}

int sim_plant_new(struct sim_plant **out, const struct sim_config *c, char *err, size_t errlen)
{
	uint8_t ids[SIM_MAX_ARMS];
	struct swim_config sc;
	struct sim_plant *p;
	const char *why = NULL;
	int ret;

	if (!out || !c)
		return aalr_fail(err, errlen, -EINVAL, "sim: NULL argument");
	if (sim_config_check(c, &why) != 0)
		return aalr_fail(err, errlen, -EINVAL, "sim: %s", why);
	p = calloc(1, sizeof(*p));
	if (!p)
		return aalr_fail(err, errlen, -ENOMEM, "sim: out of memory");
	p->cfg = *c;
	for (unsigned i = 0; i < c->n_arms; i++)
		ids[i] = c->arm[i].servo_id;
	ret = dxl_emu_new(&p->emu, ids, c->n_arms);
	if (ret != 0) {
		free(p);
		return aalr_fail(err, errlen, ret, "sim: the emulator: %s", strerror(-ret));
	}
	for (unsigned i = 0; i < c->n_arms; i++) {
		dxl_emu_poke(p->emu, ids[i], DXL_ADDR_BAUD_RATE, DXL_SIZE_BAUD_RATE,
			     dxl_baud_code(c->baud));
		dxl_emu_place(p->emu, ids[i], c->arm[i].zero_offset_deg);
	}
	dxl_emu_set_faults(p->emu, &c->emu_faults);
	swim_setup(&sc, c);
	if (swim_init(&p->swim, &sc, &why) != 0) {
		dxl_emu_free(p->emu);
		free(p);
		return aalr_fail(err, errlen, -EINVAL, "sim: the arms: %s", why);
	}
	for (unsigned z = 0; z < c->n_zones; z++)
		zone_setup(&p->zone[z], c);
	if (c->clamp)
		clamp_close(p);
	*out = p;
	return 0;
}

void sim_plant_free(struct sim_plant *p)
{
	if (!p)
		return;
	dxl_emu_free(p->emu);
	free(p);
}

struct dxl_emu *sim_plant_emu(struct sim_plant *p)
{
	return p->emu;
}

/* Arm @i's shaft as swim's arm: the stroke angle and its rate. */
static struct swim_servo_motion arm_motion(const struct sim_plant *p, unsigned i)
{
	const struct sim_arm_config *a = &p->cfg.arm[i];
	double pos_rad = 0, vel_rad_s = 0;

	dxl_emu_motion(p->emu, a->servo_id, &pos_rad, &vel_rad_s);
	return (struct swim_servo_motion){
		.pos_deg = a->direction * (pos_rad / DEG - a->zero_offset_deg),
		.vel_dps = a->direction * vel_rad_s / DEG,
	};
}

void sim_plant_step(struct sim_plant *p, const bool *heater_on, const bool *writer_alive)
{
	struct swim_servo_motion m[SWIM_MAX_ARMS] = {{0, 0}};

	/* The water at the shafts' state now gives the load they carry
	 * through this step (swim_step's order: forces, then the servo). */
	for (unsigned i = 0; i < p->cfg.n_arms; i++)
		m[i] = arm_motion(p, i);
	if (p->clamped) {
		/* The fixture holds the links still where it closed: the water
		 * sees arms at rest, the servos only the bent joints. */
		for (unsigned i = 0; i < p->cfg.n_arms; i++) {
			double pos_rad = 0, vel_rad_s = 0;

			dxl_emu_motion(p->emu, p->cfg.arm[i].servo_id, &pos_rad, &vel_rad_s);
			dxl_emu_set_load(p->emu, p->cfg.arm[i].servo_id,
					 clamp_load(p, i, pos_rad / DEG));
			m[i] = (struct swim_servo_motion){
				.pos_deg = p->cfg.arm[i].direction *
					   (p->clamp_deg[i] - p->cfg.arm[i].zero_offset_deg),
				.vel_dps = 0,
			};
		}
		swim_couple_step(&p->swim, m);
	} else {
		swim_couple_step(&p->swim, m);
		for (unsigned i = 0; i < p->cfg.n_arms; i++)
			dxl_emu_set_load(p->emu, p->cfg.arm[i].servo_id,
					 p->cfg.arm[i].direction * p->swim.arm[i].load_nm);
	}
	dxl_emu_step(p->emu, SIM_STEP_S);
	for (unsigned z = 0; z < p->cfg.n_zones; z++) {
		bool on = heater_on && heater_on[z] &&
			  !(p->faults[z] & SIM_FAULT_HEATER_DISCONNECTED);

		p->heating[z] = on;
		p->writer_alive[z] = writer_alive && writer_alive[z];
		tmodel_step(&p->zone[z], on ? 1.0 : 0.0, SIM_STEP_S);
		if (on)
			p->on_s[z] += SIM_STEP_S;
	}
}

double sim_plant_sensor_c(const struct sim_plant *p, unsigned z)
{
	if (!(z < p->cfg.n_zones))
		return NAN;
	if (p->faults[z] & SIM_FAULT_SENSOR_DETACHED)
		return p->cfg.ambient_c;
	return p->zone[z].sensor_c;
}

uint32_t sim_plant_zone_faults(const struct sim_plant *p, unsigned z)
{
	return z < p->cfg.n_zones ? p->faults[z] : 0;
}

void sim_plant_note_written(struct sim_plant *p, unsigned z, double temp_c)
{
	if (z < p->cfg.n_zones) {
		p->written_c[z] = temp_c;
		p->writes[z]++;
	}
}

void sim_plant_note_bus(struct sim_plant *p, uint64_t rx_bytes, uint64_t tx_bytes,
			uint64_t replies, uint64_t silenced)
{
	p->rx += rx_bytes;
	p->tx += tx_bytes;
	p->replies += replies;
	p->silenced += silenced;
}

void sim_plant_note_timing(struct sim_plant *p, uint64_t late, uint64_t skipped, uint64_t step_ns)
{
	p->late += late;
	p->skipped += skipped;
	if (step_ns > p->step_ns_max)
		p->step_ns_max = step_ns;
}

static bool is_silent(const struct sim_plant *p, unsigned id)
{
	return id <= DXL_MAX_ID && (p->silent[id / 64] >> (id % 64) & 1u);
}

bool sim_plant_reply_silenced(const struct sim_plant *p, const uint8_t *data, size_t len)
{
	/* A status packet: FF FF FD 00, then the ID of the servo that sent it. */
	if (len < 5 || data[0] != 0xFF || data[1] != 0xFF || data[2] != 0xFD || data[3] != 0x00)
		return false;
	return is_silent(p, data[4]);
}

static bool has_servo(const struct sim_plant *p, uint32_t id)
{
	for (unsigned i = 0; i < p->cfg.n_arms; i++)
		if (p->cfg.arm[i].servo_id == id)
			return true;
	return false;
}

static uint32_t zone_flag(enum sim_cmd_kind k)
{
	switch (k) {
	case SIM_CMD_SENSOR_FROZEN: return SIM_FAULT_SENSOR_FROZEN;
	case SIM_CMD_SENSOR_DETACHED: return SIM_FAULT_SENSOR_DETACHED;
	case SIM_CMD_SENSOR_CRC: return SIM_FAULT_SENSOR_CRC;
	case SIM_CMD_HEATER_DISCONNECTED: return SIM_FAULT_HEATER_DISCONNECTED;
	default: return 0;
	}
}

int sim_plant_command(struct sim_plant *p, const struct sim_cmd *c, const char **why)
{
	uint32_t flag = zone_flag(c->kind);

	if (c->kind == SIM_CMD_MEDIUM) {
		if (!(c->medium <= SIM_MEDIUM_ROWING) ||
		    !(c->ambient_c >= SIM_AMBIENT_MIN_C && c->ambient_c <= SIM_AMBIENT_MAX_C)) {
			*why = "medium air|water|rowing, ambient -20..50 degC";
			return -EINVAL;
		}
		medium_set(p, c->medium, c->ambient_c);
		return 0;
	}
	if (c->kind == SIM_CMD_CLAMP) {
		/* Closing a closed clamp keeps the angles it closed at. */
		if (c->on && !p->clamped)
			clamp_close(p);
		if (!c->on) {
			p->clamped = false;
			memset(p->clamp_nm, 0, sizeof(p->clamp_nm));
		}
		return 0;
	}
	if (c->kind == SIM_CMD_SERVO_SILENT || c->kind == SIM_CMD_HW_ERROR) {
		if (!has_servo(p, c->target)) {
			*why = "no such servo ID in this plant";
			return -ENOENT;
		}
		if (c->kind == SIM_CMD_HW_ERROR)
			return dxl_emu_raise_hw_error(p->emu, (uint8_t)c->target, c->bits);
		if (c->on)
			p->silent[c->target / 64] |= UINT64_C(1) << (c->target % 64);
		else
			p->silent[c->target / 64] &= ~(UINT64_C(1) << (c->target % 64));
		return 0;
	}
	if (!flag || !(c->target >= 1 && c->target <= p->cfg.n_zones)) {
		*why = flag ? "no such zone in this plant" : "no such command";
		return flag ? -ENOENT : -EINVAL;
	}
	if (c->on)
		p->faults[c->target - 1] |= flag;
	else
		p->faults[c->target - 1] &= ~flag;
	return 0;
}

static void arm_truth(const struct sim_plant *p, unsigned i, struct sim_truth_arm *t)
{
	const struct sim_arm_config *a = &p->cfg.arm[i];
	struct tmodel_stiffness k;
	double pos_rad = 0, vel_rad_s = 0;
	int32_t hw = 0;

	dxl_emu_motion(p->emu, a->servo_id, &pos_rad, &vel_rad_s);
	dxl_emu_peek(p->emu, a->servo_id, DXL_ADDR_HARDWARE_ERROR_STATUS, 1, &hw);
	t->servo_id = a->servo_id;
	t->direction = a->direction;
	t->hw_error = (uint32_t)hw;
	t->silent = is_silent(p, a->servo_id);
	t->servo_deg = pos_rad / DEG;
	t->stroke_deg = a->direction * (t->servo_deg - a->zero_offset_deg);
	t->vel_dps = vel_rad_s / DEG;
	t->kappa = p->swim.arm[i].paddle.kappa;
	t->clamped = p->clamped;
	t->zone = a->zone;
	t->clamp_deg = p->clamped ? p->clamp_deg[i] : 0;
	t->joint_liquid = arm_liquid(p, i);
	tmodel_joint_stiffness(t->joint_liquid, &k);
	t->joint_k_nm_rad = k.k_rowing_nm_rad;
	t->clamp_nm = p->clamped ? p->clamp_nm[i] : 0;
	t->load_nm = p->clamped ? t->clamp_nm : a->direction * p->swim.arm[i].load_nm;
}

static void zone_truth(const struct sim_plant *p, unsigned z, struct sim_truth_zone *t)
{
	const struct tmodel *m = &p->zone[z];

	t->heater_on = p->heating[z];
	t->writer_alive = p->writer_alive[z];
	t->faults = p->faults[z];
	t->base_c = m->t_base;
	t->heater_c = m->t_heater;
	t->gallium_c = m->t_ga;
	t->cover_c = m->t_cover;
	t->liquid = m->phi;
	t->sensor_c = sim_plant_sensor_c(p, z);
	t->written_c = p->written_c[z];
	t->on_s = p->on_s[z];
	t->sensor_writes = p->writes[z];
}

void sim_plant_truth(const struct sim_plant *p, struct sim_truth *out)
{
	const struct swim *s = &p->swim;

	memset(out, 0, sizeof(*out));
	out->version = SIM_TRUTH_VERSION;
	out->n_arms = p->cfg.n_arms;
	out->n_zones = p->cfg.n_zones;
	out->steps = s->steps;
	out->late_steps = p->late;
	out->skipped_steps = p->skipped;
	out->step_ns_max = p->step_ns_max;
	out->t_s = s->t_s;
	out->body_x_m = swim_x_m(s);
	if (s->cfg.body == SWIM_PLANAR) {
		out->body_y_m = s->planar.y_m;
		out->body_psi_rad = s->planar.psi_rad;
	}
	out->body_speed_mps = swim_speed_mps(s);
	out->body_fx_n = s->fx_n;
	out->medium = p->cfg.medium;
	out->medium_changes = p->medium_changes;
	out->ambient_c = p->cfg.ambient_c;
	out->bus_rx_bytes = p->rx;
	out->bus_tx_bytes = p->tx;
	out->bus_replies = p->replies;
	out->bus_replies_silenced = p->silenced;
	for (unsigned i = 0; i < p->cfg.n_arms; i++)
		arm_truth(p, i, &out->arm[i]);
	for (unsigned z = 0; z < p->cfg.n_zones; z++)
		zone_truth(p, z, &out->zone[z]);
}
