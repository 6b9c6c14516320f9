#!/bin/sh
# Inside the test VM (started by /sbin/aalr-vm-init from the payload disk):
# bring up the FTDI adapter and a gpio-sim chip labelled like the Pi 5's
# header, then run the hardware-path tests. Exit status: 0 when all passed.
set -u
say() { echo "aalr-vm: $*"; }
fail=0

say "kernel $(uname -r), realtime $(cat /sys/kernel/realtime 2>/dev/null || echo 0)"
modprobe xhci_pci && modprobe ftdi_sio || { say "cannot load xhci_pci/ftdi_sio"; fail=1; }
i=0
while [ ! -e /dev/ttyUSB0 ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
[ -e /dev/ttyUSB0 ] && say "ttyUSB0 after ${i}00 ms: $(cat /sys/bus/usb-serial/devices/ttyUSB0/../uevent 2>/dev/null | grep -m1 PRODUCT=)" ||
	{ say "no /dev/ttyUSB0"; fail=1; }

modprobe configfs 2>/dev/null
mount -t configfs none /sys/kernel/config 2>/dev/null
insmod /opt/aalr-vm/aalr-gpio-sim.ko || { say "insmod aalr-gpio-sim.ko failed"; fail=1; }
g=/sys/kernel/config/gpio-sim/heater
if mkdir "$g" "$g/bank0" && echo 8 >"$g/bank0/num_lines" && echo pinctrl-rp1 >"$g/bank0/label" &&
	echo 1 >"$g/live"; then
	export AALR_VM_GPIO_SYSFS="/sys/devices/platform/$(cat "$g/dev_name")/$(cat "$g/bank0/chip_name")"
	say "gpio-sim: $(gpiodetect 2>&1 | tr '\n' ' ')"
else
	say "gpio-sim chip not created"
	fail=1
fi

for t in rt heater dxl rtapp; do
	say "running test_vm_$t"
	/aalr/bin/test_vm_$t
	rc=$?
	say "test_vm_$t exit $rc"
	[ $rc -eq 0 ] || fail=1
done
exit $fail
