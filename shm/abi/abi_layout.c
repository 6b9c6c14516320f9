/* SPDX-License-Identifier: MIT */
/*
 * The format of the /aalr segment, pinned: the size, the alignment and the
 * offset of every field of every record and region header that crosses the
 * shm boundary (and so the telemetry log), asserted at compile time. Every
 * build compiles this file, amd64 and the arm64 cross build (make
 * cross-arm64) alike, so a Pi and a laptop cannot disagree on a segment or a
 * log without one of them failing to build. A change here is a format
 * change: it goes with a new AALR_ABI_VERSION (records), layout_version
 * (the segment header), RING_VERSION or STATUS_VERSION.
 *
 * The numbers were taken from the amd64 build and hold on arm64 unchanged:
 * both are LP64, little-endian, with 8-byte aligned uint64_t and double.
 */
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"
#include "aalr_shm.h"
#include "ring_layout.h"
#include "shm_layout.h"
#include "status_layout.h"

#define LAYOUT_SIZE(type, size, align)                                      \
	_Static_assert(sizeof(struct type) == (size), #type ": size");       \
	_Static_assert(_Alignof(struct type) == (align), #type ": alignment")
#define LAYOUT_AT(type, field, off)                                         \
	_Static_assert(offsetof(struct type, field) == (off), #type "." #field)

/* What the architecture must give for the numbers below to mean one format. */
_Static_assert(sizeof(void *) == 8 && sizeof(long) == 8, "LP64");
_Static_assert(sizeof(double) == 8 && _Alignof(double) == 8, "8-byte aligned double");
_Static_assert(_Alignof(uint64_t) == 8 && _Alignof(int64_t) == 8, "8-byte aligned 64-bit words");
_Static_assert(sizeof(_Atomic uint64_t) == 8 && sizeof(_Atomic uint32_t) == 4,
	       "atomics are plain words (lock-free, no hidden lock)");
_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "little-endian (the magics' byte order)");


LAYOUT_SIZE(aalr_abi_setpoint, 104, 8);
LAYOUT_AT(aalr_abi_setpoint, seq, 0);
LAYOUT_AT(aalr_abi_setpoint, sent_mono_ns, 8);
LAYOUT_AT(aalr_abi_setpoint, kind, 16);
LAYOUT_AT(aalr_abi_setpoint, arm_mask, 20);
LAYOUT_AT(aalr_abi_setpoint, zone_mask, 24);
LAYOUT_AT(aalr_abi_setpoint, on, 28);
LAYOUT_AT(aalr_abi_setpoint, amplitude_deg, 32);
LAYOUT_AT(aalr_abi_setpoint, freq_hz, 40);
LAYOUT_AT(aalr_abi_setpoint, offset_deg, 48);
LAYOUT_AT(aalr_abi_setpoint, centre_deg, 56);
LAYOUT_AT(aalr_abi_setpoint, accel_reg, 64);
LAYOUT_AT(aalr_abi_setpoint, medium, 68);
LAYOUT_AT(aalr_abi_setpoint, target_c, 72);

LAYOUT_SIZE(aalr_abi_event, 160, 8);
LAYOUT_AT(aalr_abi_event, seq, 0);
LAYOUT_AT(aalr_abi_event, t_mono_ns, 8);
LAYOUT_AT(aalr_abi_event, kind, 16);
LAYOUT_AT(aalr_abi_event, code, 20);
LAYOUT_AT(aalr_abi_event, ref_seq, 24);
LAYOUT_AT(aalr_abi_event, index, 32);
LAYOUT_AT(aalr_abi_event, value, 36);
LAYOUT_AT(aalr_abi_event, field, 40);
LAYOUT_AT(aalr_abi_event, reason, 64);

LAYOUT_SIZE(aalr_abi_arm_sample, 24, 4);
LAYOUT_AT(aalr_abi_arm_sample, goal_mdeg, 0);
LAYOUT_AT(aalr_abi_arm_sample, present_mdeg, 4);
LAYOUT_AT(aalr_abi_arm_sample, velocity_mdeg_s, 8);
LAYOUT_AT(aalr_abi_arm_sample, current_ma, 12);
LAYOUT_AT(aalr_abi_arm_sample, hw_error, 16);
LAYOUT_AT(aalr_abi_arm_sample, alert, 17);
LAYOUT_AT(aalr_abi_arm_sample, torque_on, 18);
LAYOUT_AT(aalr_abi_arm_sample, reply_ok, 19);
LAYOUT_AT(aalr_abi_arm_sample, reserved, 20);

LAYOUT_SIZE(aalr_abi_zone_sample, 16, 4);
LAYOUT_AT(aalr_abi_zone_sample, temp_mc, 0);
LAYOUT_AT(aalr_abi_zone_sample, target_mc, 4);
LAYOUT_AT(aalr_abi_zone_sample, duty_permille, 8);
LAYOUT_AT(aalr_abi_zone_sample, heater_on, 10);
LAYOUT_AT(aalr_abi_zone_sample, fault, 11);
LAYOUT_AT(aalr_abi_zone_sample, sample_age_ms, 12);

LAYOUT_SIZE(aalr_abi_telemetry, 208, 8);
LAYOUT_AT(aalr_abi_telemetry, seq, 0);
LAYOUT_AT(aalr_abi_telemetry, t_mono_ns, 8);
LAYOUT_AT(aalr_abi_telemetry, wake_latency_ns, 16);
LAYOUT_AT(aalr_abi_telemetry, step_ns, 20);
LAYOUT_AT(aalr_abi_telemetry, state, 24);
LAYOUT_AT(aalr_abi_telemetry, fault, 28);
LAYOUT_AT(aalr_abi_telemetry, phase_urad, 32);
LAYOUT_AT(aalr_abi_telemetry, strokes, 36);
LAYOUT_AT(aalr_abi_telemetry, overruns, 40);
LAYOUT_AT(aalr_abi_telemetry, arms, 48);
LAYOUT_AT(aalr_abi_telemetry, zones, 144);

LAYOUT_SIZE(aalr_abi_arm_status, 40, 4);
LAYOUT_AT(aalr_abi_arm_status, now, 0);
LAYOUT_AT(aalr_abi_arm_status, servo_id, 24);
LAYOUT_AT(aalr_abi_arm_status, comm_errors, 28);
LAYOUT_AT(aalr_abi_arm_status, goal_clamps, 32);
LAYOUT_AT(aalr_abi_arm_status, reserved, 36);

LAYOUT_SIZE(aalr_abi_zone_status, 24, 4);
LAYOUT_AT(aalr_abi_zone_status, now, 0);
LAYOUT_AT(aalr_abi_zone_status, unreachable, 16);
LAYOUT_AT(aalr_abi_zone_status, reserved, 20);

LAYOUT_SIZE(aalr_abi_status, 520, 8);
LAYOUT_AT(aalr_abi_status, abi_version, 0);
LAYOUT_AT(aalr_abi_status, state, 4);
LAYOUT_AT(aalr_abi_status, fault, 8);
LAYOUT_AT(aalr_abi_status, medium, 12);
LAYOUT_AT(aalr_abi_status, fault_reason, 16);
LAYOUT_AT(aalr_abi_status, now_mono_ns, 112);
LAYOUT_AT(aalr_abi_status, started_mono_ns, 120);
LAYOUT_AT(aalr_abi_status, cycles, 128);
LAYOUT_AT(aalr_abi_status, overruns, 136);
LAYOUT_AT(aalr_abi_status, period_ns, 144);
LAYOUT_AT(aalr_abi_status, wake_p99_ns, 148);
LAYOUT_AT(aalr_abi_status, wake_max_ns, 152);
LAYOUT_AT(aalr_abi_status, step_p99_ns, 156);
LAYOUT_AT(aalr_abi_status, step_max_ns, 160);
LAYOUT_AT(aalr_abi_status, n_arms, 164);
LAYOUT_AT(aalr_abi_status, n_zones, 168);
LAYOUT_AT(aalr_abi_status, degraded, 172);
LAYOUT_AT(aalr_abi_status, amplitude_deg, 176);
LAYOUT_AT(aalr_abi_status, freq_hz, 184);
LAYOUT_AT(aalr_abi_status, offset_deg, 192);
LAYOUT_AT(aalr_abi_status, centre_deg, 200);
LAYOUT_AT(aalr_abi_status, accel_reg, 208);
LAYOUT_AT(aalr_abi_status, strokes, 212);
LAYOUT_AT(aalr_abi_status, lease_age_ms, 216);
LAYOUT_AT(aalr_abi_status, lease_expired, 220);
LAYOUT_AT(aalr_abi_status, telemetry_drops, 224);
LAYOUT_AT(aalr_abi_status, event_drops, 232);
LAYOUT_AT(aalr_abi_status, setpoints_applied, 240);
LAYOUT_AT(aalr_abi_status, setpoints_rejected, 248);
LAYOUT_AT(aalr_abi_status, last_setpoint_seq, 256);
LAYOUT_AT(aalr_abi_status, arms, 264);
LAYOUT_AT(aalr_abi_status, zones, 424);

LAYOUT_SIZE(aalr_abi_lease, 128, 8);
LAYOUT_AT(aalr_abi_lease, counter, 0);
LAYOUT_AT(aalr_abi_lease, renewed_mono_ns, 8);
LAYOUT_AT(aalr_abi_lease, holder_pid, 16);
LAYOUT_AT(aalr_abi_lease, reserved, 20);
LAYOUT_AT(aalr_abi_lease, pad, 24);

LAYOUT_SIZE(aalr_shm_region_spec, 16, 8);
LAYOUT_AT(aalr_shm_region_spec, id, 0);
LAYOUT_AT(aalr_shm_region_spec, kind, 4);
LAYOUT_AT(aalr_shm_region_spec, size, 8);

LAYOUT_SIZE(shm_region_entry, 24, 8);
LAYOUT_AT(shm_region_entry, id, 0);
LAYOUT_AT(shm_region_entry, kind, 4);
LAYOUT_AT(shm_region_entry, offset, 8);
LAYOUT_AT(shm_region_entry, size, 16);

LAYOUT_SIZE(shm_header, 480, 8);
LAYOUT_AT(shm_header, magic, 0);
LAYOUT_AT(shm_header, layout_version, 8);
LAYOUT_AT(shm_header, header_size, 12);
LAYOUT_AT(shm_header, total_size, 16);
LAYOUT_AT(shm_header, creator_pid, 24);
LAYOUT_AT(shm_header, creator_uid, 28);
LAYOUT_AT(shm_header, creator_start_ticks, 32);
LAYOUT_AT(shm_header, boot_id, 40);
LAYOUT_AT(shm_header, created_realtime_ns, 80);
LAYOUT_AT(shm_header, state, 88);
LAYOUT_AT(shm_header, n_regions, 92);
LAYOUT_AT(shm_header, regions, 96);

LAYOUT_SIZE(aalr_ring__geometry, 8, 4);
LAYOUT_AT(aalr_ring__geometry, capacity, 0);
LAYOUT_AT(aalr_ring__geometry, record_size, 4);

LAYOUT_SIZE(ring_shared, 384, 128);
LAYOUT_AT(ring_shared, magic, 0);
LAYOUT_AT(ring_shared, version, 8);
LAYOUT_AT(ring_shared, reserved, 12);
LAYOUT_AT(ring_shared, geom, 16);
LAYOUT_AT(ring_shared, footprint, 24);
LAYOUT_AT(ring_shared, tail, 128);
LAYOUT_AT(ring_shared, drops, 136);
LAYOUT_AT(ring_shared, corrupt_prod, 144);
LAYOUT_AT(ring_shared, head, 256);
LAYOUT_AT(ring_shared, corrupt_cons, 264);
LAYOUT_AT(ring_shared, slots, 384);

LAYOUT_SIZE(status_shared, 128, 64);
LAYOUT_AT(status_shared, magic, 0);
LAYOUT_AT(status_shared, version, 8);
LAYOUT_AT(status_shared, payload_size, 12);
LAYOUT_AT(status_shared, footprint, 16);
LAYOUT_AT(status_shared, seq, 64);
LAYOUT_AT(status_shared, words, 128);

/* Enum values are the format too, but their definitions fix them; the counts
 * that size arrays in the records are pinned here. */
_Static_assert(AALR_ABI_MAX_ARMS == 4 && AALR_ABI_MAX_ZONES == 4 && AALR_ABI_REASON_LEN == 96,
	       "record array lengths");
_Static_assert(AALR_SHM_MAX_REGIONS == 16, "segment header: region table length");

