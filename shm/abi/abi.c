/* SPDX-License-Identifier: MIT */
#include "aalr_abi.h"

#include "aalr_ring.h"
#include "aalr_status.h"

uint32_t aalr_abi_layout(struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS])
{
	specs[0] = (struct aalr_shm_region_spec){
		AALR_ABI_SETPOINTS, AALR_SHM_KIND_RING,
		aalr_ring_footprint(AALR_ABI_SETPOINT_CAPACITY, sizeof(struct aalr_abi_setpoint))};
	specs[1] = (struct aalr_shm_region_spec){
		AALR_ABI_TELEMETRY, AALR_SHM_KIND_RING,
		aalr_ring_footprint(AALR_ABI_TELEMETRY_CAPACITY,
				    sizeof(struct aalr_abi_telemetry))};
	specs[2] = (struct aalr_shm_region_spec){
		AALR_ABI_EVENTS, AALR_SHM_KIND_RING,
		aalr_ring_footprint(AALR_ABI_EVENT_CAPACITY, sizeof(struct aalr_abi_event))};
	specs[3] = (struct aalr_shm_region_spec){
		AALR_ABI_STATUS, AALR_SHM_KIND_STATUS,
		aalr_status_footprint(sizeof(struct aalr_abi_status))};
	specs[4] = (struct aalr_shm_region_spec){AALR_ABI_LEASE, AALR_SHM_KIND_RAW,
						 sizeof(struct aalr_abi_lease)};
	return AALR_ABI_N_REGIONS;
}

static const char *const fault_names[AALR_FAULT_COUNT] = {
	[AALR_FAULT_NONE] = "none",
	[AALR_FAULT_SERVO_COMM] = "servo-comm",
	[AALR_FAULT_SERVO_HW_ERROR] = "servo-hw-error",
	[AALR_FAULT_PORT_LOST] = "port-lost",
	[AALR_FAULT_SENSOR] = "sensor",
	[AALR_FAULT_SENSOR_STALE] = "sensor-stale",
	[AALR_FAULT_MIN_TEMP] = "min-temp",
	[AALR_FAULT_MAX_TEMP] = "max-temp",
	[AALR_FAULT_HEATING_FAILED] = "heating-failed",
	[AALR_FAULT_RUNAWAY] = "runaway",
	[AALR_FAULT_DISAGREE] = "disagree",
	[AALR_FAULT_HEATER_LEASE] = "heater-lease",
	[AALR_FAULT_INVALID] = "invalid",
	[AALR_FAULT_LEASE] = "lease",
	[AALR_FAULT_OVERRUN] = "overrun",
	[AALR_FAULT_HEATER_IO] = "heater-io",
};

const char *aalr_abi_fault_name(uint32_t code)
{
	return code < AALR_FAULT_COUNT && fault_names[code] ? fault_names[code] : "?";
}

const char *aalr_abi_state_name(uint32_t state)
{
	static const char *const names[] = {"idle", "hold", "rowing", "stopping", "homing",
					    "fault"};

	return state < sizeof(names) / sizeof(names[0]) ? names[state] : "?";
}
