/* SPDX-License-Identifier: MIT */
/* aalr_abi: the layout is one a segment can be created with and attached
 * read-only, every region formats, and the names scripts read are fixed. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_abi.h"
#include "aalr_ring.h"
#include "aalr_shm.h"
#include "aalr_status.h"

static void the_layout_has_five_distinct_sized_regions(void **state)
{
	struct aalr_shm_region_spec s[AALR_ABI_N_REGIONS];

	(void)state;
	assert_int_equal(aalr_abi_layout(s), 5);
	for (unsigned i = 0; i < AALR_ABI_N_REGIONS; i++) {
		assert_true(s[i].size > 0);
		for (unsigned j = 0; j < i; j++)
			assert_int_not_equal(s[i].id, s[j].id);
	}
	/* The telemetry ring is the big one: 2^15 records of 208 bytes. */
	assert_true(s[1].size >= 32768u * 208u);
}

static void a_segment_of_the_layout_formats_and_attaches_read_only(void **state)
{
	struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS];
	char name[64], err[160];
	struct aalr_shm *rw = NULL, *ro = NULL;
	struct aalr_shm_config cfg = {0};
	struct aalr_ring prod, cons;
	struct aalr_status st, rd;
	struct aalr_abi_status out;
	struct aalr_abi_telemetry t = {.seq = 1, .t_mono_ns = 5};
	struct aalr_abi_status sb = {.abi_version = AALR_ABI_VERSION, .cycles = 3};
	size_t size;
	void *mem;

	(void)state;
	snprintf(name, sizeof(name), "/aalr-abi-test-%d", (int)getpid());
	cfg.name = name;
	cfg.regions = specs;
	cfg.n_regions = aalr_abi_layout(specs);
	assert_int_equal(aalr_shm_create(&rw, &cfg, err, sizeof(err)), 0);

	mem = aalr_shm_region(rw, AALR_ABI_TELEMETRY, &size);
	assert_non_null(mem);
	assert_int_equal(aalr_ring_init(mem, size,
					&(struct aalr_ring_config){
						.capacity = AALR_ABI_TELEMETRY_CAPACITY,
						.record_size = sizeof(struct aalr_abi_telemetry)}),
			 0);
	mem = aalr_shm_region(rw, AALR_ABI_STATUS, &size);
	assert_int_equal(aalr_status_init(mem, size, sizeof(struct aalr_abi_status)), 0);
	assert_int_equal(aalr_status_attach(&st, mem, size, sizeof(struct aalr_abi_status)), 0);
	assert_non_null(aalr_shm_region(rw, AALR_ABI_LEASE, &size));
	assert_int_equal(size, sizeof(struct aalr_abi_lease));
	assert_int_equal(aalr_shm_publish(rw), 0);

	mem = aalr_shm_region(rw, AALR_ABI_TELEMETRY, &size);
	assert_int_equal(aalr_ring_attach(&prod, mem, size, AALR_RING_PRODUCER,
					 sizeof(struct aalr_abi_telemetry), AALR_ABI_TELEMETRY_CAPACITY), 0);
	assert_int_equal(aalr_ring_push(&prod, &t, sizeof(t)), 0);
	aalr_status_write(&st, &sb);

	assert_int_equal(aalr_shm_attach(&ro, &cfg, AALR_SHM_READ_ONLY, err, sizeof(err)), 0);
	mem = aalr_shm_region(ro, AALR_ABI_STATUS, &size);
	assert_int_equal(aalr_status_attach(&rd, mem, size, sizeof(struct aalr_abi_status)), 0);
	assert_int_equal(aalr_status_read(&rd, &out, 0, NULL), 0);
	assert_int_equal(out.abi_version, AALR_ABI_VERSION);
	assert_int_equal(out.cycles, 3);
	/* The consumer of telemetry attaches read-write (it publishes its head). */
	mem = aalr_shm_region(rw, AALR_ABI_TELEMETRY, &size);
	assert_int_equal(aalr_ring_attach(&cons, mem, size, AALR_RING_CONSUMER,
					 sizeof(struct aalr_abi_telemetry), AALR_ABI_TELEMETRY_CAPACITY), 0);
	memset(&t, 0, sizeof(t));
	assert_int_equal(aalr_ring_pop(&cons, &t, sizeof(t)), 0);
	assert_int_equal(t.seq, 1);
	assert_int_equal(t.t_mono_ns, 5);

	aalr_shm_close(ro);
	aalr_shm_close(rw);
}

static void fault_and_state_names_are_the_contract(void **state)
{
	(void)state;
	assert_string_equal(aalr_abi_fault_name(AALR_FAULT_NONE), "none");
	assert_string_equal(aalr_abi_fault_name(AALR_FAULT_SERVO_COMM), "servo-comm");
	assert_string_equal(aalr_abi_fault_name(AALR_FAULT_SERVO_HW_ERROR), "servo-hw-error");
	assert_string_equal(aalr_abi_fault_name(AALR_FAULT_LEASE), "lease");
	assert_string_equal(aalr_abi_fault_name(AALR_FAULT_COUNT), "?");
	assert_string_equal(aalr_abi_fault_name(UINT32_MAX), "?");
	for (uint32_t c = 0; c < AALR_FAULT_COUNT; c++) {
		assert_string_not_equal(aalr_abi_fault_name(c), "?");
		for (uint32_t d = 0; d < c; d++)
			assert_string_not_equal(aalr_abi_fault_name(c), aalr_abi_fault_name(d));
	}
	assert_string_equal(aalr_abi_state_name(AALR_STATE_IDLE), "idle");
	assert_string_equal(aalr_abi_state_name(AALR_STATE_FAULT), "fault");
	assert_string_equal(aalr_abi_state_name(6), "?");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_layout_has_five_distinct_sized_regions),
		cmocka_unit_test(a_segment_of_the_layout_formats_and_attaches_read_only),
		cmocka_unit_test(fault_and_state_names_are_the_contract),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
