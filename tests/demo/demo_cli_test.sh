#!/usr/bin/env bash
# i2a demo end to end in its short form, and i2a replay on its log:
#   - the scripted expert's first four keyposes (--oracle --keyposes 4: up
#     to pre-place, the object carried) on one held-out generated scene, in
#     lockstep simulated time: exit 0, `success: 0/1` as the last line (not
#     placed), report.json, the plots, the images and the flight log written;
#   - i2a replay LOG: exit 0, every record matches;
#   - a flipped byte in the log: exit 1 naming the record (checksum);
#   - bad usage: exit 2; --scene rlbench: exit 1 with the reason;
#   - with the committed demo policy (when present): one episode through
#     the C++ runtime, and its replay (the engine re-run bit for bit); the
#     two held-out scenes it is reported to succeed on succeed, on 1 and 2
#     threads.
# usage: demo_cli_test.sh I2A_BINARY SOURCE_DIR
set -u
i2a=$1
src=$2
source "$(dirname "${BASH_SOURCE[0]}")/../cli/lib.sh"
# i2a demo ARGS... with its stdout (the summary, last line `success: K/N`)
# in OUT and its stderr after it in OUT.err; both printed, the exit kept.
demo_to() {
  local out=$1; shift
  "$i2a" demo "$@" >"$out" 2>"$out.err"; local rc=$?
  cat "$out" "$out.err"
  return $rc
}

check oracle_demo 0 "" demo_to "$dir/out.txt" --oracle --keyposes 4 --episodes 1 --seed 1000 --lockstep --rt off --out "$dir/oracle"
cat "$dir/out.txt"
# Four keyposes (up to pre-place): the object is carried, not placed, so 0/1.
expect oracle_last_line test "$(tail -1 "$dir/out.txt")" = "success: 0/1"
check oracle_object_held 0 "object still held" cat "$dir/out.txt"
for f in report.json tick_latency.png stage_latency.png episodes/000000.i2alog episodes/000000_initial.png \
         episodes/000000_goal.png episodes/000000_final.png episodes/000000_joints.png; do
  expect "oracle_wrote $f" test -s "$dir/oracle/$f"
done
check oracle_report_json 0 '"successes":0' cat "$dir/oracle/report.json"

check replay_oracle 0 "every record matches" "$i2a" replay "$dir/oracle/episodes/000000.i2alog"

cp "$dir/oracle/episodes/000000.i2alog" "$dir/bad.i2alog"
size=$(stat -c %s "$dir/bad.i2alog")
printf '\x5a' | dd of="$dir/bad.i2alog" bs=1 seek=$((size / 2)) conv=notrunc status=none
check replay_corrupt_log 1 "checksum mismatch" "$i2a" replay "$dir/bad.i2alog"

check usage_episodes_0 2 "" "$i2a" demo --episodes 0
check usage_unknown_argument 2 "" "$i2a" demo --bogus
check usage_replay_without_log 2 "" "$i2a" replay
check rlbench_not_implemented 1 "" "$i2a" demo --scene rlbench --oracle --out "$dir/rl"
check missing_policy_named 1 "none.i2a" "$i2a" demo --policy "$dir/none.i2a" --out "$dir/none"

policy="$src/fixtures/demo_policy/policy.i2a"
if [ -f "$policy" ]; then
  check policy_demo 0 "" demo_to "$dir/p.txt" --policy "$policy" --keyposes 2 --episodes 1 --seed 1000 --lockstep --rt off --out "$dir/policy"
  cat "$dir/p.txt"
  expect policy_last_line grep -Eq '^success: [01]/1$' <(tail -1 "$dir/p.txt")
  check replay_policy 0 "" "$i2a" replay "$dir/policy/episodes/000000.i2alog"
  # The policy's reported success (fixtures/demo_policy/training_report.json,
  # cpp_demo: scenes 0, 7 and 20 of the 50 held-out ones succeed): the whole
  # task, grasp to retreat, through the runtime, on 2 threads and on 1.
  for scene in 0 7; do
    for threads in 2 1; do
      check "policy_succeeds_scene_${scene}_threads_$threads" 0 "success: 1/1" demo_to "$dir/s$scene-$threads.txt" \
        --policy "$policy" --episodes 1 --first-index "$scene" --seed 1000 --threads "$threads" --lockstep --rt off \
        --out "$dir/s$scene-$threads"
    done
  done
  check replay_policy_success 0 "every record matches" "$i2a" replay "$dir/s7-2/episodes/000007.i2alog"
else
  echo "skip: no $policy (the demo policy is committed by the training part)"
fi
finish
