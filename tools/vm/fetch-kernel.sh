#!/usr/bin/env bash
# Puts Debian's current linux-image-amd64 kernel (vmlinuz + the can, can-raw,
# can-dev and vcan modules) into a cache folder for the CAN test VM, without
# installing it on this machine: `apt-get download` of the package that
# linux-image-amd64 depends on, then `dpkg-deb -x`. Idempotent.
#   tools/vm/fetch-kernel.sh [CACHE_DIR]   (default /var/cache/i2a-rt/vm-kernel)
# Prints the kernel release directory on success.
set -euo pipefail
cache=${1:-${I2A_VM_KERNEL_CACHE:-/var/cache/i2a-rt/vm-kernel}}
mkdir -p "$cache"
cd "$cache"
if [ -f current ] && [ -f "$(cat current)/vmlinuz" ]; then
  cat current
  exit 0
fi
find_package() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}'; }
package=$(find_package)
if [ -z "$package" ]; then
  apt-get update -q >&2 || true
  package=$(find_package)
fi
if [ -z "$package" ]; then
  echo "fetch-kernel: apt-cache knows no linux-image-amd64 (run apt-get update)" >&2
  exit 1
fi
download() {
  # apt's sandbox user cannot write root-owned folders; download as root there.
  apt-get download -q "$1" -o APT::Sandbox::User=root >&2
}
if ! ls "$package"_*.deb >/dev/null 2>&1 && ! download "$package"; then
  # A stale package index names a kernel the mirror no longer has: refresh once.
  apt-get update -q >&2 || true
  package=$(find_package)
  [ -n "$package" ] && download "$package" || { echo "fetch-kernel: cannot download the kernel package" >&2; exit 1; }
fi
release=${package#linux-image-}
rm -rf extract && mkdir extract
dpkg-deb -x "$package"_*.deb extract
mkdir -p "$release"
cp extract/boot/vmlinuz-"$release" "$release"/vmlinuz
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  src=extract/lib/modules/"$release"/kernel/$m
  [ -f "$src" ] || src=$(ls "$src".* 2>/dev/null | head -1)
  [ -f "$src" ] || { echo "fetch-kernel: $package has no $m" >&2; exit 1; }
  cp "$src" "$release"/
done
rm -rf extract "$package"_*.deb
echo "$cache/$release" > current
cat current
