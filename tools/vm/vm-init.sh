#!/bin/busybox sh
# /init of the CAN test VM: kernel CAN modules, vcan0 (CAN FD MTU) and vcan1
# (classic MTU), then the test binary and the bench against the simulated
# motor process.
# The last line on the serial console is the verdict the host script reads.
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mkdir -p /tmp && mount -t tmpfs tmp /tmp
verdict() {
  echo "I2A-VM-RESULT: $1"
  poweroff -f
  sleep 60  # never run past a verdict
}
for m in can can-raw can-dev vcan; do
  insmod /lib/modules/$m.ko* || verdict "FAIL (insmod $m)"
done
/bin/i2a-vm-vcan-setup vcan0 72 || verdict "FAIL (vcan0)"
/bin/i2a-vm-vcan-setup vcan1 16 || verdict "FAIL (vcan1)"
ip link set lo up
. /etc/i2a-vm.env
echo "i2a-vm: kernel $(uname -r), $(grep -c ^processor /proc/cpuinfo) cpu"
/bin/can_vcan_test --gtest_color=no $I2A_GTEST_ARGS || verdict "FAIL (can_vcan_test exit $?)"
/bin/can_vm_bench --ticks "$I2A_BENCH_TICKS" || verdict "FAIL (can_vm_bench exit $?)"
verdict PASS
