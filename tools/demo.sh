#!/usr/bin/env bash
# The main job. Installs what it needs (Debian 12 packages), builds i2a,
# then runs the demo: `i2a demo` with no arguments, i.e. a few held-out
# generated scenes (seed 1000), each with its imagined goal and T_obj from
# the goal stage, the committed trained policy (fixtures/demo_policy/
# policy.i2a) in the C++ runtime, every chunk collision-checked, the
# simulated Franka at 1 kHz. The summary ends with `success: K/N`; the
# report (report.json, plots, images, flight logs) is in ./demo-report.
# Replay an episode bit for bit with
#   build/release/bin/i2a replay demo-report/episodes/000000.i2alog
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
I2A_TARGETS="i2a" bash tools/build.sh Release >/dev/null
i2a=build/release/bin/i2a
echo "== i2a demo"
"$i2a" demo "$@"
