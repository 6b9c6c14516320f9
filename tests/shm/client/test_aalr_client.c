/* SPDX-License-Identifier: MIT */
/* shm/client against a segment this test creates as aalr-rt does: roles,
 * seq numbers, the lease, the status block, a full ring. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_client.h"

static char name[48];
static struct aalr_shm *creator;
static struct aalr_ring rt_setpoints, rt_events, rt_telemetry;
static struct aalr_status rt_status;

static int setup(void **state)
{
	static int serial;
	struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS];
	struct aalr_shm_config cfg;
	struct aalr_client_where w;
	char err[256];
	size_t size;
	void *mem;

	(void)state;
	snprintf(name, sizeof(name), "/aalr-client-test-%d-%d", (int)getpid(), serial++);
	w = (struct aalr_client_where){.name = name};
	aalr_client_shm_config(&cfg, &w, specs);
	if (aalr_shm_create(&creator, &cfg, err, sizeof(err)) != 0 ||
	    aalr_client_format(creator, err, sizeof(err)) != 0)
		return -1;
	mem = aalr_shm_region(creator, AALR_ABI_SETPOINTS, &size);
	if (aalr_ring_attach(&rt_setpoints, mem, size, AALR_RING_CONSUMER, 0, 0) != 0)
		return -1;
	mem = aalr_shm_region(creator, AALR_ABI_EVENTS, &size);
	if (aalr_ring_attach(&rt_events, mem, size, AALR_RING_PRODUCER, 0, 0) != 0)
		return -1;
	mem = aalr_shm_region(creator, AALR_ABI_TELEMETRY, &size);
	if (aalr_ring_attach(&rt_telemetry, mem, size, AALR_RING_PRODUCER, 0, 0) != 0)
		return -1;
	mem = aalr_shm_region(creator, AALR_ABI_STATUS, &size);
	if (aalr_status_attach(&rt_status, mem, size, sizeof(struct aalr_abi_status)) != 0)
		return -1;
	return aalr_shm_publish(creator);
}

static int teardown(void **state)
{
	(void)state;
	aalr_shm_close(creator);
	creator = NULL;
	return 0;
}

static void attach(struct aalr_client *c, unsigned roles)
{
	struct aalr_client_where w = {.name = name};
	char err[256];

	assert_int_equal(aalr_client_attach(c, &w, roles, err, sizeof(err)), 0);
	assert_string_equal(err, "");
}

static void setpoints_get_seq_numbers_from_1_and_the_clock(void **state)
{
	struct aalr_client c;
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HOLD, .seq = 99}, got;

	(void)state;
	attach(&c, AALR_CLIENT_SETPOINTS);
	assert_int_equal(aalr_client_push(&c, &sp), 1);
	assert_int_equal(aalr_client_push(&c, &sp), 2);
	assert_int_equal(aalr_ring_pop(&rt_setpoints, &got, sizeof(got)), 0);
	assert_int_equal(got.seq, 1);
	assert_int_equal(got.kind, AALR_SP_HOLD);
	assert_true(got.sent_mono_ns > 0);
	assert_int_equal(aalr_ring_pop(&rt_setpoints, &got, sizeof(got)), 0);
	assert_int_equal(got.seq, 2);
	aalr_client_close(&c);
}

static void a_full_setpoint_ring_refuses_without_using_a_seq(void **state)
{
	struct aalr_client c;
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HOLD}, got;

	(void)state;
	attach(&c, AALR_CLIENT_SETPOINTS);
	for (uint32_t k = 1; k <= AALR_ABI_SETPOINT_CAPACITY; k++)
		assert_int_equal(aalr_client_push(&c, &sp), k);
	assert_int_equal(aalr_client_push(&c, &sp), -EAGAIN);
	assert_int_equal(aalr_ring_pop(&rt_setpoints, &got, sizeof(got)), 0);
	assert_int_equal(aalr_client_push(&c, &sp), AALR_ABI_SETPOINT_CAPACITY + 1);
	aalr_client_close(&c);
}

static void a_viewer_has_no_roles_but_reads_the_status(void **state)
{
	struct aalr_client c;
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HOLD};
	struct aalr_abi_status st, got;
	struct aalr_abi_event ev;
	struct aalr_abi_telemetry t;

	(void)state;
	attach(&c, 0);
	assert_int_equal(aalr_client_push(&c, &sp), -EPERM);
	assert_int_equal(aalr_client_renew_lease(&c), -EPERM);
	assert_int_equal(aalr_client_pop_event(&c, &ev), -EPERM);
	assert_int_equal(aalr_client_pop_telemetry(&c, &t), -EPERM);
	assert_int_equal(aalr_client_status(&c, &got), -ENODATA);
	memset(&st, 0, sizeof(st));
	st.abi_version = AALR_ABI_VERSION;
	st.cycles = 1234;
	snprintf(st.fault_reason, sizeof(st.fault_reason), "why");
	aalr_status_write(&rt_status, &st);
	assert_int_equal(aalr_client_status(&c, &got), 0);
	assert_memory_equal(&got, &st, sizeof(st));
	aalr_client_close(&c);
}

static void the_lease_counts_up_with_our_pid(void **state)
{
	struct aalr_client c;
	size_t size;
	const struct aalr_abi_lease *l = aalr_shm_region(creator, AALR_ABI_LEASE, &size);

	(void)state;
	attach(&c, AALR_CLIENT_SETPOINTS);
	assert_int_equal(atomic_load(&l->counter), 0);
	assert_int_equal(aalr_client_renew_lease(&c), 0);
	assert_int_equal(aalr_client_renew_lease(&c), 0);
	assert_int_equal(atomic_load(&l->counter), 2);
	assert_int_equal(atomic_load(&l->holder_pid), getpid());
	assert_true(atomic_load(&l->renewed_mono_ns) > 0);
	aalr_client_close(&c);
}

static void events_and_telemetry_come_in_order_and_drops_are_counted(void **state)
{
	struct aalr_client c;
	struct aalr_abi_event ev = {.kind = AALR_EV_INFO}, got;
	struct aalr_abi_telemetry t = {0}, tg;

	(void)state;
	attach(&c, AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY);
	assert_int_equal(aalr_client_pop_event(&c, &got), -EAGAIN);
	ev.seq = 7;
	assert_int_equal(aalr_ring_push(&rt_events, &ev, sizeof(ev)), 0);
	assert_int_equal(aalr_client_pop_event(&c, &got), 0);
	assert_int_equal(got.seq, 7);
	for (uint32_t k = 1; k <= AALR_ABI_TELEMETRY_CAPACITY + 5; k++) {
		t.seq = k;
		(void)aalr_ring_push(&rt_telemetry, &t, sizeof(t));
	}
	assert_int_equal(aalr_client_telemetry_drops(&c), 5);
	assert_int_equal(aalr_client_pop_telemetry(&c, &tg), 0);
	assert_int_equal(tg.seq, 1);
	aalr_client_close(&c);
}

static void attaching_with_nobody_running_is_enoent(void **state)
{
	struct aalr_client c;
	struct aalr_client_where w = {.name = "/aalr-client-test-nobody"};
	char err[256];

	(void)state;
	assert_int_equal(aalr_client_attach(&c, &w, 0, err, sizeof(err)), -ENOENT);
	aalr_client_close(&c); /* a failed attach needs none, but takes one */
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(setpoints_get_seq_numbers_from_1_and_the_clock, setup,
						teardown),
		cmocka_unit_test_setup_teardown(a_full_setpoint_ring_refuses_without_using_a_seq,
						setup, teardown),
		cmocka_unit_test_setup_teardown(a_viewer_has_no_roles_but_reads_the_status, setup,
						teardown),
		cmocka_unit_test_setup_teardown(the_lease_counts_up_with_our_pid, setup, teardown),
		cmocka_unit_test_setup_teardown(
			events_and_telemetry_come_in_order_and_drops_are_counted, setup, teardown),
		cmocka_unit_test_setup_teardown(attaching_with_nobody_running_is_enoent, setup,
						teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
