#!/usr/bin/env bash
# The main job. Installs what it needs, builds i2a, then makes a policy file
# and shows what it holds:
#   - with the shared official checkpoint at ../shared (a developer checkout),
#     it is exported with exporter/i2a-export;
#   - otherwise (a user's fresh clone) a paper-size policy with seeded random
#     weights is synthesised by `i2a synth`.
# Later issues grow this into the full demo on the simulated Franka.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
I2A_TARGETS="i2a" bash tools/build.sh Release >/dev/null
i2a=build/release/bin/i2a
mkdir -p out

official=../shared/fixtures/official/small
if [ -f "$official/checkpoint.pth" ]; then
  policy=out/official-small.i2a
  echo "== exporting the official checkpoint $official/checkpoint.pth"
  # gripper_loc_bounds.npy already holds the official union of all tasks
  # widened by 0.04, so no further buffer is added.
  /usr/bin/python3 exporter/i2a-export "$official/checkpoint.pth" -o "$policy" \
    --bounds "$official/gripper_loc_bounds.npy" --bounds-buffer 0
else
  policy=out/paper-synth.i2a
  echo "== no ../shared checkpoint here: synthesising a paper-size policy"
  "$i2a" synth --config paper --seed 1 -o "$policy"
fi
echo "== i2a inspect $policy"
"$i2a" inspect "$policy"
