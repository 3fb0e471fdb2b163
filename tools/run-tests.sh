#!/usr/bin/env bash
# The test command: installs what the tests need, then
#   1. Release build (warnings as errors) and the whole ctest suite; then,
#      alone so its timing is not disturbed, the CAN VM test (label vm);
#   2. the kernel tests and the engine's golden test on the tiny fixtures,
#      cross-built for aarch64 (NEON), under qemu-aarch64;
#      ASan + UBSan build and the whole suite again;
#   3. ThreadSanitizer build of the threaded code (worker pool handoff, the
#      demo's inference side beside its 1 kHz loop thread,
#      1 vs 2 thread determinism of the engine and of the goal stage);
#   4. libFuzzer (clang) on every parser for I2A_FUZZ_SECONDS each (default 30).
# Tests that need ../shared skip with a message when it is absent.
# Set I2A_QUICK=1 to run step 1 only.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
jobs=$(nproc)

echo "== Release build and tests"
bash tools/build.sh Release >/dev/null
(cd build/release && ctest -j"$jobs" --output-on-failure --timeout 900 -LE vm)

echo "== CAN target on a real kernel CAN stack (Debian's kernel under qemu, vcan0)"
(cd build/release && ctest -V --timeout 400 -L vm)
[ "${I2A_QUICK:-0}" = 1 ] && exit 0

echo "== aarch64 (NEON) kernel tests, cross-built, under qemu-aarch64"
cmake -S tests/kernels/cross -B build/aarch64 -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/aarch64-linux-gnu.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DI2A_WERROR=ON >/dev/null
cmake --build build/aarch64 -j"$jobs" >/dev/null
qemu-aarch64 -L /usr/aarch64-linux-gnu build/aarch64/kernels_test --gtest_brief=1
echo "== aarch64 (NEON) engine golden test (the tiny fixtures, 1 and 2 threads), under qemu-aarch64"
[ -x build/aarch64/engine_golden_test ] ||
  { echo "engine_golden_test was not built: tools/install-deps.sh installs libxxhash-dev:arm64 libssl-dev:arm64"; exit 1; }
I2A_ISA=neon qemu-aarch64 build/aarch64/engine_golden_test --gtest_filter='Fixtures/TinyFixture.*' --gtest_brief=1

echo "== ASan + UBSan build and tests"
bash tools/build.sh Sanitize -DI2A_BUILD_BENCH=OFF >/dev/null
(cd build/sanitize && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
   ctest -j"$jobs" --output-on-failure --timeout 1800 -LE no_sanitize)

echo "== ThreadSanitizer: the thread handoff and 1 vs 2 thread runs"
I2A_TARGETS="runtime_unit_test runtime_engine_test goal_registration_test goal_stage_test control_handoff_test can_arm_test can_robot_target_test demo_pipeline_test" bash tools/build.sh Tsan -DI2A_BUILD_BENCH=OFF >/dev/null
(cd build/tsan && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
   ctest -j"$jobs" --output-on-failure --timeout 1800 -R "WorkerPool|Determinism|OneAndTwoThreads|Handoff|CanArm|CanRobotTarget|Pipeline\.")

echo "== libFuzzer on every parser"
bash tools/run-fuzzers.sh "${I2A_FUZZ_SECONDS:-30}"
