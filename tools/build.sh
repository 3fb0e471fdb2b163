#!/usr/bin/env bash
# Configures and builds one build type into build/<type> (default Release).
#   tools/build.sh [Release|Debug|Sanitize|Tsan|Fuzz] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
type=${1:-Release}; shift || true
dir=build/$(echo "$type" | tr '[:upper:]' '[:lower:]')
args=(-DI2A_WERROR=ON)
case $type in
  Release|Debug|Sanitize) args+=(-DCMAKE_BUILD_TYPE=$type) ;;
  Tsan) args+=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DI2A_TSAN=ON) ;;
  Fuzz) args+=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DI2A_FUZZ=ON -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DI2A_BUILD_BENCH=OFF) ;;
  *) echo "build.sh: unknown build type '$type'" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" "${args[@]}" "$@" >/dev/null
# I2A_TARGETS (space-separated) limits the build to those targets.
if [ -n "${I2A_TARGETS:-}" ]; then
  # shellcheck disable=SC2086
  cmake --build "$dir" -j"$(nproc)" --target ${I2A_TARGETS}
else
  cmake --build "$dir" -j"$(nproc)"
fi
echo "$dir"
