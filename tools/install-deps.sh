#!/usr/bin/env bash
# Installs, from Debian 12's own packages only, everything i2a-rt builds,
# tests and runs with. Skips what is already present; needs root (or sudo).
set -euo pipefail

packages=(
  # toolchain
  g++ cmake make pkg-config git clang-14 libclang-rt-14-dev
  # libraries the C++ code links
  libeigen3-dev libopencv-dev libfcl-dev libccd-dev liboctomap-dev
  libxxhash-dev libssl-dev libnanoflann-dev librandom123-dev
  # test and benchmark frameworks
  libgtest-dev libgmock-dev libbenchmark-dev
  # exporter and Python reference (run by /usr/bin/python3)
  python3 python3-numpy python3-torch python3-xxhash
  # training loss curves (training/; a plain PNG without it)
  python3-matplotlib
  # optimised BLAS behind torch's libblas.so.3: the official golden data was
  # made with it (bit-exact replay) and it is ~8x faster than netlib's
  libopenblas0-openmp
  # CAN target: libsocketcan, and the VM its test boots (qemu, busybox-static;
  # the kernel itself is downloaded by tools/vm/fetch-kernel.sh, not installed)
  libsocketcan-dev qemu-system-x86 busybox-static
  # i2a rt-bench: cyclictest (rt-tests) next to the loop, stress-ng for --load
  rt-tests stress-ng
  # NEON kernels: aarch64 cross compiler, and qemu-user to run their tests
  g++-aarch64-linux-gnu qemu-user
)

# Debian's kernel for the CAN VM test, unpacked into a cache (not installed).
fetch_vm_kernel() {
  bash "$(dirname "$0")"/vm/fetch-kernel.sh >/dev/null ||
    echo "install-deps: could not fetch Debian's kernel for the CAN VM test" >&2
}

# The aarch64 engine golden test links the policy file's checksum libraries
# for arm64 (Debian multiarch; static, see tests/kernels/cross/CMakeLists.txt).
arm64_packages=(libxxhash-dev:arm64 libssl-dev:arm64)

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  $SUDO dpkg --add-architecture arm64
fi

missing=()
for p in "${packages[@]}" "${arm64_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all $(( ${#packages[@]} + ${#arm64_packages[@]} )) packages present"
  fetch_vm_kernel
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fetch_vm_kernel
