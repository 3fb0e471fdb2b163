#!/usr/bin/env bash
# The CAN target on a real kernel CAN stack: boots Debian's kernel under
# qemu (TCG, no KVM needed) with an initramfs built here from busybox-static,
# the kernel's can/can-raw/can-dev/vcan modules and the static test binaries,
# runs can_vcan_test on vcan0 against the simulated motor process and reads
# the verdict from the serial console.
#   tools/vm/run-can-vm-test.sh TEST_BIN BENCH_BIN SIM_BIN VCAN_SETUP_BIN ARM_CONFIG WORK_DIR
# The bench (can_vm_bench) runs after the test passed; its figures are the
# I2A-VM-BENCH lines.
# Exit 0 pass, 1 fail, 77 skip (no qemu, or it cannot run here).
# I2A_VM_SECONDS: length of the 1 kHz runs (default 3); I2A_GTEST_ARGS: extra
# gtest flags inside the VM; I2A_VM_SMP (1), I2A_VM_CPU (qemu's -cpu, max),
# I2A_VM_TIMEOUT_S (360), I2A_VM_LOOP_PERIOD_US (1000; 0 runs the loop
# unpaced), I2A_SIM_REPLY_EACH=1 (motors reply frame by frame), I2A_BENCH_TICKS.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -eq 6 ] || { echo "usage: $0 TEST_BIN BENCH_BIN SIM_BIN VCAN_SETUP_BIN ARM_CONFIG WORK_DIR" >&2; exit 2; }
test_bin=$(realpath "$1") bench_bin=$(realpath "$2") sim_bin=$(realpath "$3") setup_bin=$(realpath "$4")
config=$(realpath "$5") work=$(realpath -m "$6")

if ! command -v qemu-system-x86_64 >/dev/null; then
  echo "SKIP: qemu-system-x86_64 not installed (tools/install-deps.sh installs qemu-system-x86)"; exit 77
fi
busybox=/bin/busybox
if [ ! -x "$busybox" ] || ldd "$busybox" >/dev/null 2>&1; then
  echo "FAIL: $busybox is missing or not static (tools/install-deps.sh installs busybox-static)"; exit 1
fi
kernel_dir=$(bash "$here"/fetch-kernel.sh) || { echo "FAIL: could not fetch Debian's kernel (see above)"; exit 1; }

rm -rf "$work" && mkdir -p "$work"/root/{bin,etc,lib/modules,proc,sys,dev}
root=$work/root
cp "$busybox" "$root"/bin/busybox
cp "$kernel_dir"/*.ko* "$root"/lib/modules/
cp "$test_bin" "$root"/bin/can_vcan_test
cp "$bench_bin" "$root"/bin/can_vm_bench
cp "$sim_bin" "$root"/bin/i2a-can-sim-motors
cp "$setup_bin" "$root"/bin/i2a-vm-vcan-setup
cp "$config" "$root"/etc/arm.conf
cp "$here"/vm-init.sh "$root"/init
chmod +x "$root"/init
# I2A_VM_SMP=2: two vCPUs on multi-threaded TCG, the control loop pinned to
# vCPU 0 and the motor process to vCPU 1. Default 1: on a loaded host the
# two vCPU threads starve each other (docs/can.md, "Measured figures").
smp=${I2A_VM_SMP:-1}
accel=tcg pinning=
if [ "$smp" -gt 1 ]; then accel=tcg,thread=multi pinning="export I2A_LOOP_CPU=0 I2A_SIM_CPU=1"; fi
cat > "$root"/etc/i2a-vm.env <<ENV
export I2A_SIM_MOTORS=/bin/i2a-can-sim-motors
export I2A_ARM_CONFIG=/etc/arm.conf
export I2A_VM_SECONDS=${I2A_VM_SECONDS:-3}
${I2A_VM_REPLY_TIMEOUT_US:+export I2A_VM_REPLY_TIMEOUT_US=$I2A_VM_REPLY_TIMEOUT_US}
${I2A_VM_LOOP_PERIOD_US:+export I2A_VM_LOOP_PERIOD_US=$I2A_VM_LOOP_PERIOD_US}
${I2A_SIM_REPLY_EACH:+export I2A_SIM_REPLY_EACH=$I2A_SIM_REPLY_EACH}
I2A_BENCH_TICKS=${I2A_BENCH_TICKS:-3000}
$pinning
I2A_GTEST_ARGS="${I2A_GTEST_ARGS:-}"
ENV
(cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null | gzip -1 > "$work"/initramfs.gz)

log=$work/console.log
start=$(date +%s)
set +e
timeout "${I2A_VM_TIMEOUT_S:-360}" qemu-system-x86_64 -accel "$accel" -cpu "${I2A_VM_CPU:-max}" -m 512 -smp "$smp" -nographic -no-reboot -nodefaults -serial stdio \
  -kernel "$kernel_dir"/vmlinuz -initrd "$work"/initramfs.gz \
  -append "console=ttyS0 quiet panic=-1 oops=panic" </dev/null >"$log" 2>&1
status=$?
set -e
echo "can-vm: qemu exited $status after $(( $(date +%s) - start )) s; console log $log"
grep -vE '^\[ *[0-9]+\.[0-9]+\]' "$log" | tr -d '\r' | sed -n '/i2a-vm:/,$p' | grep -v '^$' || true
if grep -q "I2A-VM-RESULT: PASS" "$log"; then exit 0; fi
if [ $status -ne 0 ] && ! grep -q "I2A-VM-RESULT" "$log" && grep -qiE "could not initialize|failed to initialize|kvm|not supported" "$log"; then
  echo "SKIP: qemu cannot run here"; tail -5 "$log"; exit 77
fi
echo "FAIL: no PASS verdict from the VM"; tail -20 "$log"; exit 1
