#!/usr/bin/env bash
# i2a move end to end on the simulator (real-time paced, --rt off): a joint
# goal is reached; usage and range errors; the collision check refuses a
# path into a box (exit 3, nothing moves) and lets a free one through; a
# missing scene file names it; --report writes the tick log; the libfranka
# target without libfranka says how to build it; the CAN target's usage and
# config errors.
# usage: move_cli_test.sh I2A_BINARY MAKE_CHECK_INPUTS
set -u
i2a=$1
make_inputs=$2
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
"$make_inputs" "$dir" || { echo "FAIL: make_check_inputs"; exit 1; }
near="0.2,-0.685,0,-2.356,0,1.571,0.785"
# The motions run paced at 1 kHz without real-time scheduling, beside the
# other tests: the simulator rides out a host stall instead of stopping
# after 20 missed ticks as the FCI would (that stop has its own tests).
lax="--sim-missed-ticks 1000"
check move_sim 0 "moved sim (panda) from 0.0000,-0.7854,0.0000,-2.3562,0.0000,1.5708,0.7854 to 0.2000,-0.6850" \
  "$i2a" move --to "$near" --rt off $lax
check move_sim_fr3 0 "moved sim (fr3)" "$i2a" move --model fr3 --to "$near" --rt off $lax
check move_from 0 "from 0.1000," "$i2a" move --from "0.1,-0.785,0,-2.356,0,1.571,0.785" --to "$near" --rt off $lax
check move_report 0 "moved sim" "$i2a" move --to "$near" --rt off $lax --report "$dir/ticks.csv"
check move_report_csv 0 "tick,elapsed,chunk,mode,limited" cat "$dir/ticks.csv"
check move_six_values 2 "--to: expected 7 comma-separated" "$i2a" move --to "0,0,0,0,0,0" --rt off
check move_nan 2 "--to: expected 7" "$i2a" move --to "0,-0.785,nan,-2.356,0,1.571,0.785" --rt off
check move_no_goal 2 "--to is required" "$i2a" move --rt off
check move_bad_target 2 "--target: expected sim, franka or can" "$i2a" move --target kuka --to "$near"
# The CAN arm: its config is required and read first; then its bus (an
# interface that cannot exist here, so a machine with a real arm on can0
# never moves in a test).
check move_can_needs_config 2 "--target can needs --arm-config" "$i2a" move --target can --to "$near"
check move_can_missing_config 1 "arm config '$dir/none.conf': cannot open the file" \
  "$i2a" move --target can --arm-config "$dir/none.conf" --to "$near"
check move_can_no_interface 1 "CAN interface 'i2a-none0': no such interface" \
  "$i2a" move --target can --arm-config "$(dirname "${BASH_SOURCE[0]}")/../../fixtures/can/openarm_v10.conf" \
  --interface i2a-none0 --to "$near" --rt off
check move_sim_missed_ticks_bad 2 "--sim-missed-ticks: expected a count" "$i2a" move --to "$near" --sim-missed-ticks 0
check move_can_options_alone 2 "--arm-config and --interface are for --target can" \
  "$i2a" move --interface can0 --to "$near"
check move_out_of_range 1 "joint 4 = 0.5" "$i2a" move --to "0,-0.785,0,0.5,0,1.571,0.785" --rt off
check move_into_box 3 "collision check: rejected: collision of" \
  "$i2a" move --to "$(cat "$dir/q_into_box.txt")" --scene "$dir/scene.npy" --rt off
check move_free_with_scene 0 "moved sim" "$i2a" move --to "$(cat "$dir/q_free.txt")" --scene "$dir/scene.ply" --rt off $lax
check move_missing_scene 1 "$dir/none.npy" "$i2a" move --to "$near" --scene "$dir/none.npy" --rt off
check move_franka_needs_ip 2 "--target franka needs --robot-ip" "$i2a" move --target franka --to "$near"
# Without libfranka: how to build it; with it, no robot answers at this address.
check move_franka_unreachable 1 "i2a move:" "$i2a" move --target franka --robot-ip 127.0.0.1 --to "$near" --rt off
finish
