#!/usr/bin/env bash
# i2a synth + i2a inspect end to end: a synthesised policy inspects cleanly;
# corrupt, truncated and missing files exit 1 with the reader's message.
# usage: inspect_cli_test.sh I2A_BINARY
set -u
i2a=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

check synth_small 0 "wrote $dir/small.i2a: small config, imagine2act, seed 3" "$i2a" synth --config small --seed 3 -o "$dir/small.i2a"
check synth_deterministic 0 "" cmp "$dir/small.i2a" <("$i2a" synth --config small --seed 3 -o "$dir/again.i2a" >/dev/null && cat "$dir/again.i2a")
check synth_diffuser_actor 0 "diffuser_actor" "$i2a" synth --config small --arch diffuser_actor --seed 3 -o "$dir/dda.i2a"
check inspect_ok 0 "general.architecture                 string imagine2act" "$i2a" inspect "$dir/small.i2a"
check inspect_lists_tensors 0 "prediction_head.openess_predictor.2.weight" "$i2a" inspect "$dir/small.i2a"
check inspect_dda_has_no_token 0 "model.transformation_token           bool   false" "$i2a" inspect "$dir/dda.i2a" --summary

head -c 1000000 "$dir/small.i2a" >"$dir/truncated.i2a"
check inspect_truncated 1 "(truncated)" "$i2a" inspect "$dir/truncated.i2a"
cp "$dir/small.i2a" "$dir/flipped.i2a"
printf '\x7f' | dd of="$dir/flipped.i2a" bs=1 seek=5000000 conv=notrunc status=none
check inspect_data_corrupt 1 "data checksum mismatch" "$i2a" inspect "$dir/flipped.i2a"
check inspect_missing 1 "cannot open" "$i2a" inspect "$dir/none.i2a"
echo "not a policy" >"$dir/text.i2a"
check inspect_not_policy 1 "shorter than the 128-byte header" "$i2a" inspect "$dir/text.i2a"
check inspect_usage 2 "usage: i2a inspect" "$i2a" inspect
check synth_bad_config 2 "unknown --config 'huge'" "$i2a" synth --config huge -o "$dir/x.i2a"
check unknown_command 2 "unknown command 'frobnicate'" "$i2a" frobnicate

finish
