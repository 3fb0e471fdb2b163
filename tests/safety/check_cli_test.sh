#!/usr/bin/env bash
# i2a check end to end: exit 0 accepted, 3 rejected (JSON + one stderr line),
# 1 bad input, 2 usage. Inputs come from make_check_inputs.
# usage: check_cli_test.sh I2A_BINARY MAKE_CHECK_INPUTS_BINARY
set -u
i2a=$1
make_inputs=$2
source "$(dirname "${BASH_SOURCE[0]}")/../cli/lib.sh"
"$make_inputs" "$dir" || { echo "FAIL: make_check_inputs"; exit 1; }

base=(--q0 "$dir/q0.txt")
check accepted_ply 0 "accepted (" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --json "$dir/free.json"
check accepted_json 0 '"accepted": true' cat "$dir/free.json"
check accepted_npy_wxyz 0 "accepted (" "$i2a" check --scene "$dir/scene.npy" "${base[@]}" --chunk "$dir/free_wxyz.npy" --quat wxyz
check accepted_fr3 0 "accepted (" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --robot fr3
check rejected_box 3 "rejected: collision of" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/box.npy" --json "$dir/box.json"
check rejected_box_json 0 '"obstacle_kind": "point"' cat "$dir/box.json"
check rejected_box_json_reason 0 '"reason": "collision"' cat "$dir/box.json"
lines rejected_one_line 1 "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/box.npy"
check rejected_nan_chunk 3 "rejected: non_finite_input" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/nan.npy"
check rejected_nan_q0 3 "rejected: non_finite_input" "$i2a" check --scene "$dir/scene.ply" --q0 "$dir/q0_nan.txt" --chunk "$dir/free.npy"
check rejected_workspace 3 "outside_workspace" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --workspace -0.1,-0.05,0.8,0.6,0.05,1.4
check rejected_wrong_base 3 "rejected:" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --base 0.5,0,0.752,0
check bad_shape 1 "expected shape (1, L, 8) or (L, 8), got (1, 2, 7)" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/bad_shape.npy"
check bad_q0 1 "expected 7 joint angles, got 3" "$i2a" check --scene "$dir/scene.ply" --q0 "$dir/q0_short.txt" --chunk "$dir/free.npy"
check missing_scene 1 "none.ply" "$i2a" check --scene "$dir/none.ply" "${base[@]}" --chunk "$dir/free.npy"
check bad_scene_type 1 "expected a .ply or .npy file" "$i2a" check --scene "$dir/q0.txt" "${base[@]}" --chunk "$dir/free.npy"
check usage_missing 2 "usage: i2a check" "$i2a" check --scene "$dir/scene.ply"
check usage_robot 2 "--robot: expected panda or fr3" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --robot ur5
check usage_base 2 "--base: expected x,y,z,yaw" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --base 1,2
check usage_margin 2 "margin must lie in" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --margin 0

# A CAN arm's config: its own chain, spheres and ranges (the Panda's q0 has
# joint 4 at -2.36, outside OpenArm's [0, 2.4]).
arm_config="$(dirname "${BASH_SOURCE[0]}")/../../fixtures/can/openarm_v10.conf"
check arm_config_own_ranges 3 "rejected: joint_limit" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --arm-config "$arm_config" --opening 0.085
check arm_config_bad_file 1 "q0.txt" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --arm-config "$dir/q0.txt"
check usage_two_arms 2 "--robot and --arm-config name two arms" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --arm-config "$arm_config" --robot fr3
check usage_opening 2 "--opening: expected metres in [0, 0.08]" "$i2a" check --scene "$dir/scene.ply" "${base[@]}" --chunk "$dir/free.npy" --opening 0.085

finish
