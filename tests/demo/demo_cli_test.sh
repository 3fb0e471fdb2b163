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
#     the C++ runtime, and its replay (the engine re-run bit for bit).
# usage: demo_cli_test.sh I2A_BINARY SOURCE_DIR
set -euo pipefail
i2a=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$i2a" demo --oracle --keyposes 4 --episodes 1 --seed 1000 --lockstep --rt off --out "$tmp/oracle" >"$tmp/out.txt" 2>"$tmp/err.txt" ||
  { cat "$tmp/out.txt" "$tmp/err.txt"; fail "i2a demo --oracle exited $?"; }
cat "$tmp/out.txt"
# Four keyposes (up to pre-place): the object is carried, not placed, so 0/1.
[ "$(tail -1 "$tmp/out.txt")" = "success: 0/1" ] || fail "last line is '$(tail -1 "$tmp/out.txt")', expected 'success: 0/1'"
grep -q "object still held" "$tmp/out.txt" || fail "the episode should end holding the object"
for f in report.json tick_latency.png stage_latency.png episodes/000000.i2alog episodes/000000_initial.png \
         episodes/000000_goal.png episodes/000000_final.png episodes/000000_joints.png; do
  [ -s "$tmp/oracle/$f" ] || fail "missing $f"
done
grep -q '"successes":0' "$tmp/oracle/report.json" || fail "report.json does not say 0 successes"

"$i2a" replay "$tmp/oracle/episodes/000000.i2alog" >"$tmp/replay.txt" || { cat "$tmp/replay.txt"; fail "replay of the oracle episode"; }
grep -q "every record matches" "$tmp/replay.txt" || fail "replay output: $(cat "$tmp/replay.txt")"

cp "$tmp/oracle/episodes/000000.i2alog" "$tmp/bad.i2alog"
size=$(stat -c %s "$tmp/bad.i2alog")
printf '\x5a' | dd of="$tmp/bad.i2alog" bs=1 seek=$((size / 2)) conv=notrunc status=none
set +e
"$i2a" replay "$tmp/bad.i2alog" >"$tmp/bad.txt" 2>&1
code=$?
set -e
[ $code -eq 1 ] || fail "a corrupt log: exit $code, expected 1"
grep -q "checksum mismatch" "$tmp/bad.txt" || fail "a corrupt log: $(cat "$tmp/bad.txt")"

set +e
"$i2a" demo --episodes 0 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--episodes 0 should be a usage error"
"$i2a" demo --bogus >/dev/null 2>&1; [ $? -eq 2 ] || fail "an unknown argument should be a usage error"
"$i2a" replay >/dev/null 2>&1; [ $? -eq 2 ] || fail "replay without a log should be a usage error"
"$i2a" demo --scene rlbench --oracle --out "$tmp/rl" >/dev/null 2>"$tmp/rl.txt"; [ $? -eq 1 ] || fail "--scene rlbench should exit 1"
"$i2a" demo --policy "$tmp/none.i2a" --out "$tmp/none" >/dev/null 2>"$tmp/none.txt"; [ $? -eq 1 ] || fail "a missing policy should exit 1"
set -e
grep -q "none.i2a" "$tmp/none.txt" || fail "the missing policy is not named: $(cat "$tmp/none.txt")"

policy="$src/fixtures/demo_policy/policy.i2a"
if [ -f "$policy" ]; then
  "$i2a" demo --policy "$policy" --keyposes 2 --episodes 1 --seed 1000 --lockstep --rt off --out "$tmp/policy" >"$tmp/p.txt" 2>&1 ||
    { cat "$tmp/p.txt"; fail "i2a demo with the demo policy"; }
  tail -1 "$tmp/p.txt" | grep -Eq '^success: [01]/1$' || fail "last line: $(tail -1 "$tmp/p.txt")"
  "$i2a" replay "$tmp/policy/episodes/000000.i2alog" >"$tmp/pr.txt" || { cat "$tmp/pr.txt"; fail "replay of the policy episode"; }
else
  echo "skip: no $policy (the demo policy is committed by the training part)"
fi
echo "demo CLI: all checks passed"
