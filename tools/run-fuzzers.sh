#!/usr/bin/env bash
# Builds the fuzz targets with clang's libFuzzer (+ASan/UBSan) and runs each
# for SECONDS (default 30) from its seed corpus in tests/fuzz/corpus/.
# New inputs go to a scratch corpus, not into the repository; a crash leaves
# its reproducer in build/fuzz/artifacts/ and fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
cmake -S . -B build/fuzz -DI2A_WERROR=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DI2A_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DI2A_BUILD_BENCH=OFF >/dev/null
targets=$(cmake --build build/fuzz --target help | grep -Eo 'fuzz_[a-z0-9_]+' | sort -u | tr '\n' ' ')
I2A_TARGETS="$targets" bash tools/build.sh Fuzz >/dev/null
mkdir -p build/fuzz/artifacts
status=0
for bin in build/fuzz/tests/fuzz/fuzz_*; do
  [ -x "$bin" ] || continue
  name=$(basename "$bin")
  scratch=build/fuzz/corpus/$name
  mkdir -p "$scratch"
  if "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=0 \
       -artifact_prefix=build/fuzz/artifacts/"$name"- "$scratch" tests/fuzz/corpus/"$name" \
       >build/fuzz/"$name".log 2>&1; then
    echo "fuzz $name: $(grep -Eo 'Done [0-9]+ runs' build/fuzz/"$name".log | tail -1) in ${seconds}s, no crash"
  else
    echo "fuzz $name: FAILED, see build/fuzz/$name.log"; tail -30 build/fuzz/"$name".log; status=1
  fi
done
exit $status
