/* SPDX-License-Identifier: MIT */
/*
 * In the VM: the DYNAMIXEL driver's libserialport path against a real
 * ftdi_sio tty. qemu's usb-serial (an FT232, 0403:6001, serial AALRVM1)
 * carries the bytes to aalr-dxl-sim on the host, which emulates servos 1
 * and 2 at 1 Mbaud. The host unplugs and replugs the adapter when asked.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <asm/termbits.h> /* termios2: the rate as the tty holds it (no <termios.h> here) */
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "dxl.h"
#include "vm_test.h"

#define VID 0x0403
#define PID 0x6001
#define SERIAL "AALRVM1"
/* Under TCG the USB path is slow: a wide deadline margin, for function only. */
#define MARGIN_US 300000

static struct dxl_link_config cfg(bool set_latency)
{
	return (struct dxl_link_config){.vid = VID, .pid = PID, .serial = SERIAL, .baud = 1000000,
					.set_latency_timer = set_latency};
}

static void write_latency(const char *tty, int ms)
{
	char p[128];
	FILE *f;

	snprintf(p, sizeof(p), "/sys/bus/usb-serial/devices/%s/latency_timer", tty);
	f = fopen(p, "w");
	if (f) {
		fprintf(f, "%d\n", ms);
		fclose(f);
	}
}

static int read_latency(const char *tty)
{
	char p[128];
	FILE *f;
	int v = -1;

	snprintf(p, sizeof(p), "/sys/bus/usb-serial/devices/%s/latency_timer", tty);
	f = fopen(p, "r");
	if (f) {
		if (fscanf(f, "%d", &v) != 1)
			v = -1;
		fclose(f);
	}
	return v;
}

static void the_adapter_is_listed_with_its_usb_description(void **state)
{
	struct dxl_port_desc ports[16];
	int n = dxl_link_list(ports, 16), found = -1;

	(void)state;
	assert_true(n >= 1);
	for (int i = 0; i < n; i++) {
		printf("# port %s %04x:%04x \"%s\" serial \"%s\"\n", ports[i].name, ports[i].vid, ports[i].pid,
		       ports[i].description, ports[i].serial);
		if (ports[i].vid == VID && ports[i].pid == PID)
			found = i;
	}
	assert_true(found >= 0);
	assert_string_equal(ports[found].name, "/dev/ttyUSB0");
	assert_string_equal(ports[found].serial, SERIAL);
	assert_true(strlen(ports[found].description) > 0);
}

static void found_by_usb_id_and_the_latency_timer_set(void **state)
{
	struct dxl_link_config c = cfg(false);
	struct dxl_link_info info;
	struct dxl_link *l;
	char err[256];

	(void)state;
	/* another serial number is not this adapter */
	c.serial = "NOPE";
	assert_int_equal(dxl_link_open(&l, &c, &info, err, sizeof(err)), -ENODEV);
	assert_non_null(strstr(err, "0403:6001"));
	/* a real FT232's default 16 ms (qemu's starts at 0): reported and
	 * warned about, left alone */
	write_latency("ttyUSB0", 16);
	assert_int_equal(read_latency("ttyUSB0"), 16);
	c = cfg(false);
	assert_int_equal(dxl_link_open(&l, &c, &info, err, sizeof(err)), 0);
	assert_string_equal(info.path, "/dev/ttyUSB0");
	assert_false(info.pty);
	assert_int_equal(info.latency_timer_ms, 16);
	assert_non_null(strstr(info.warning, "latency_timer is 16 ms"));
	assert_int_equal(read_latency("ttyUSB0"), 16);
	assert_int_equal(dxl_link_baud(l), 1000000);
	/* libserialport set 1 Mbaud 8N1 on the tty itself (root may open it twice) */
	int fd = open("/dev/ttyUSB0", O_RDONLY | O_NONBLOCK | O_NOCTTY);
	struct termios2 t;

	assert_true(fd >= 0);
	assert_int_equal(ioctl(fd, TCGETS2, &t), 0);
	close(fd);
	assert_int_equal(t.c_ospeed, 1000000);
	assert_int_equal(t.c_cflag & CSIZE, CS8);
	assert_int_equal(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0);
	dxl_link_close(l);
	/* allowed to set it: 1 ms, no warning */
	c = cfg(true);
	assert_int_equal(dxl_link_open(&l, &c, &info, err, sizeof(err)), 0);
	assert_int_equal(info.latency_timer_ms, 1);
	assert_string_equal(info.warning, "");
	assert_int_equal(read_latency("ttyUSB0"), 1);
	dxl_link_close(l);
}

static struct dxl_bus *open_bus(void)
{
	struct dxl_link_config c = cfg(true);
	struct dxl_bus *b = NULL;
	char err[256];

	if (dxl_bus_open(&b, &c, NULL, err, sizeof(err)) != 0) {
		fprintf(stderr, "# %s\n", err);
		return NULL;
	}
	dxl_bus_set_timing(b, 500, MARGIN_US);
	return b;
}

static void ping_read_write_sync_read_through_the_adapter(void **state)
{
	struct dxl_bus *b = open_bus();
	uint16_t model;
	uint8_t fw, buf[8], out[8], id8;
	static const uint8_t ids[2] = {1, 2};
	int results[2];

	(void)state;
	assert_non_null(b);
	assert_int_equal(dxl_bus_ping(b, 1, &model, &fw), 0);
	assert_int_equal(model, DXL_XW540_T140_MODEL);
	assert_int_equal(dxl_bus_ping(b, 2, &model, &fw), 0);
	assert_int_equal(dxl_bus_read(b, 1, DXL_ADDR_ID, DXL_SIZE_ID, &id8), 0);
	assert_int_equal(id8, 1);
	/* Goal Position of servo 2 with torque off: written, read back */
	buf[0] = 0x34; buf[1] = 0x02; buf[2] = 0; buf[3] = 0; /* 564 */
	assert_int_equal(dxl_bus_write(b, 2, DXL_ADDR_GOAL_POSITION, buf, DXL_SIZE_GOAL_POSITION),
			 0);
	assert_int_equal(dxl_bus_read(b, 2, DXL_ADDR_GOAL_POSITION, DXL_SIZE_GOAL_POSITION, out),
			 0);
	assert_memory_equal(out, buf, 4);
	/* both IDs in one Sync Read of the ID item */
	assert_int_equal(dxl_bus_sync_read(b, DXL_ADDR_ID, DXL_SIZE_ID, ids, 2, out, results), 2);
	assert_int_equal(results[0], 0);
	assert_int_equal(results[1], 0);
	assert_int_equal(out[0], 1);
	assert_int_equal(out[1], 2);
	dxl_bus_close(b);
}

static void unplugged_is_lost_and_replugged_reopens(void **state)
{
	struct dxl_bus *b = open_bus();
	struct dxl_link_info info;
	struct stat st;
	uint16_t model;
	uint8_t fw;
	char err[256];
	int r = 0;
	double t0;

	(void)state;
	assert_non_null(b);
	assert_int_equal(dxl_bus_ping(b, 1, &model, &fw), 0);
	vm_request("unplug");
	for (t0 = vm_now_s(); vm_now_s() - t0 < 60; vm_sleep_ms(100)) {
		r = dxl_bus_ping(b, 1, &model, &fw);
		if (r == -ENODEV)
			break;
	}
	printf("# lost after %.1f s: %d\n", vm_now_s() - t0, r);
	assert_int_equal(r, -ENODEV);
	assert_true(dxl_bus_lost(b));
	for (t0 = vm_now_s(); stat("/dev/ttyUSB0", &st) == 0 && vm_now_s() - t0 < 30;)
		vm_sleep_ms(100);
	assert_int_equal(dxl_bus_reopen(b, &info, err, sizeof(err)), -ENODEV);
	assert_non_null(strstr(err, "no USB serial adapter 0403:6001 with serial AALRVM1"));
	vm_request("replug");
	for (t0 = vm_now_s(); vm_now_s() - t0 < 60; vm_sleep_ms(200)) {
		r = dxl_bus_reopen(b, &info, err, sizeof(err));
		if (r == 0)
			break;
	}
	printf("# reopened after %.1f s: %d %s\n", vm_now_s() - t0, r, r ? err : info.path);
	assert_int_equal(r, 0);
	assert_false(dxl_bus_lost(b));
	assert_int_equal(dxl_bus_ping(b, 1, &model, &fw), 0);
	assert_int_equal(model, DXL_XW540_T140_MODEL);
	dxl_bus_close(b);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_adapter_is_listed_with_its_usb_description),
		cmocka_unit_test(found_by_usb_id_and_the_latency_timer_set),
		cmocka_unit_test(ping_read_write_sync_read_through_the_adapter),
		cmocka_unit_test(unplugged_is_lost_and_replugged_reopens),
	};

	setvbuf(stdout, NULL, _IOLBF, 0);
	return cmocka_run_group_tests(tests, NULL, NULL);
}
