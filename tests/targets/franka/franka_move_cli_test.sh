#!/bin/bash
# i2a move --target franka against the simulated FCI (fci_robot_server):
# a keypose reaches the goal (exit 0; the server checks every command it
# received against the model's libfranka limits and the end at the goal);
# a reflex mid-motion is exit 1 naming the libfranka error, with the last ticks.
# usage: franka_move_cli_test.sh I2A FCI_ROBOT_SERVER panda|fr3
set -u
i2a=$1
server=$2
model=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; for f in "$work"/*; do echo "--- $f"; cat "$f"; done; exit 1; }

start_server() {  # args: extra server options; waits until it listens
  "$server" --model "$model" --seconds 60 "$@" > "$work/server.out" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 100); do
    grep -q listening "$work/server.out" 2>/dev/null && return 0
    sleep 0.05
  done
  fail "the server did not start"
}

ready=0,-0.785398163397448,0,-2.35619449019234,0,1.5707963267949,0.785398163397448
goal=0.4,-0.9,0,-2.1,0,1.5707963267949,0.785398163397448

start_server --goal "$goal"
"$i2a" move --target franka --robot-ip 127.0.0.1 --model "$model" --rt off --to "$goal" \
  > "$work/move.out" 2> "$work/move.err"
rc=$?
wait "$server_pid"
server_rc=$?
[ "$rc" = 0 ] || fail "i2a move exit $rc, expected 0"
grep -q "^moved franka ($model)" "$work/move.out" || fail "no 'moved franka' line"
[ "$server_rc" = 0 ] || fail "the server found a violation or no motion (exit $server_rc)"
grep -q "the last at the goal at rest" "$work/server.out" || fail "the server did not confirm the end"

start_server --reflex-at 300
"$i2a" move --target franka --robot-ip 127.0.0.1 --model "$model" --rt off --to "$goal" \
  > "$work/move.out" 2> "$work/move.err"
rc=$?
wait "$server_pid"
server_rc=$?
[ "$rc" = 1 ] || fail "i2a move exit $rc after a reflex, expected 1"
grep -q "joint_motion_generator_velocity_limits_violation" "$work/move.err" || fail "the reflex is not named"
grep -q "last 5 of" "$work/move.err" || fail "no last ticks"
[ "$server_rc" = 0 ] || fail "the server found a violation before the reflex (exit $server_rc)"
echo "ok"
