#!/usr/bin/env bash
# i2a register end to end: exit 0 for a unique, tight fit (and the right
# motion in T.txt), 4 for an ambiguous one (a cylinder turned about its
# axis; T.txt and the JSON still written, one stderr line says why), 1 when
# nothing fits or an input is bad (nothing written), 2 for usage errors.
# usage: register_cli_test.sh I2A_BINARY
set -u
i2a=$1
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# ASCII PLY from "x y z" lines on stdin.
ply() {
  local pts; pts=$(cat)
  printf 'ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nend_header\n%s\n' \
    "$(wc -l <<<"$pts")" "$pts"
}
# An asymmetric object, 20 cm long: three boxes in an L with a post, faces
# sampled on a grid; PART=0/1 keeps every other point (disjoint resamples),
# MOVE=1 applies the known motion (30 deg about z, then (0.05, -0.02, 0.1)).
lshape() {
  awk -v part="$1" -v move="$2" 'BEGIN {
    n = 30; k = 0; c = cos(0.5235987756); s = sin(0.5235987756)
    split("0 0 0 0.2 0.08 0.04|0.08 0.07 0 0.04 0.06 0.04|-0.07 0 0.06 0.03 0.03 0.08", boxes, "|")
    for (b = 1; b <= 3; ++b) {
      split(boxes[b], v, " ")
      for (ax = 0; ax < 3; ++ax) for (side = 0; side < 2; ++side) for (i = 0; i < n; ++i) for (j = 0; j < n; ++j) {
        a = (ax + 1) % 3; bb = (ax + 2) % 3
        p[ax] = (side ? 0.5 : -0.5) * v[ax + 4]; p[a] = (i / (n - 1) - 0.5) * v[a + 4]; p[bb] = (j / (n - 1) - 0.5) * v[bb + 4]
        x = v[1] + p[0]; y = v[2] + p[1]; z = v[3] + p[2]
        if ((k++ % 2) != part) continue
        if (move) { xx = c * x - s * y + 0.05; yy = s * x + c * y - 0.02; x = xx; y = yy; z = z + 0.1 }
        printf "%.6f %.6f %.6f\n", x, y, z
      }
    }
  }'
}
# A closed cylinder (radius 4 cm, 12 cm tall): any turn about its axis fits.
cylinder() {
  awk -v part="$1" -v turn="$2" 'BEGIN {
    k = 0; pi = 3.14159265358979
    for (i = 0; i < 120; ++i) for (j = 0; j < 60; ++j) {
      t = 2 * pi * i / 120 + turn; x = 0.04 * cos(t); y = 0.04 * sin(t); z = 0.12 * j / 59
      if ((k++ % 2) == part) printf "%.6f %.6f %.6f\n", x, y, z
    }
    for (r = 1; r <= 8; ++r) for (i = 0; i < 15 * r; ++i) for (e = 0; e < 2; ++e) {
      t = 2 * pi * i / (15 * r) + turn
      if ((k++ % 2) == part) printf "%.6f %.6f %.6f\n", 0.005 * r * cos(t), 0.005 * r * sin(t), 0.12 * e
    }
  }'
}

lshape 0 0 | ply >"$dir/l_src.ply"
lshape 1 1 | ply >"$dir/l_tgt.ply"
check confident 0 "confident:" "$i2a" register --source "$dir/l_src.ply" --target "$dir/l_tgt.ply" --out "$dir/T.txt" --json "$dir/R.json" --inlier-distance 0.006
# The written motion is the known one: R(0,0) = cos 30 deg, t = (0.05, -0.02, 0.1), within 1 mm / 0.005.
expect confident_motion awk 'NR == 1 { ok = ($1 - 0.8660254 < 0.005 && 0.8660254 - $1 < 0.005) && ($4 - 0.05 < 0.001 && 0.05 - $4 < 0.001) }
  NR == 2 { ok = ok && ($4 + 0.02 < 0.001 && -0.02 - $4 < 0.001) } NR == 3 { ok = ok && ($4 - 0.1 < 0.001 && 0.1 - $4 < 0.001) } END { exit !ok }' "$dir/T.txt"
expect confident_json grep -q '"verdict":"confident"' "$dir/R.json"
# Swapped: the inverse motion, also confident.
check confident_swapped 0 "confident:" "$i2a" register --source "$dir/l_tgt.ply" --target "$dir/l_src.ply" --out "$dir/Tb.txt" --inlier-distance 0.006

cylinder 0 0 | ply >"$dir/c_src.ply"
cylinder 1 0.7 | ply >"$dir/c_tgt.ply"
check ambiguous 4 "ambiguous" "$i2a" register --source "$dir/c_src.ply" --target "$dir/c_tgt.ply" --out "$dir/C.txt" --json "$dir/C.json" --inlier-distance 0.006
expect ambiguous_still_written test -s "$dir/C.txt"
expect ambiguous_json_lists_alternatives grep -q '"verdict":"ambiguous".*"alternatives":\[{' "$dir/C.json"

# Nothing fits: a cylinder against the L-shape scaled to a 2 m plank.
awk '{ if (NR > 7) printf "%.6f %.6f %.6f\n", 10 * $1, 10 * $2, 0.0; }' "$dir/l_tgt.ply" | ply >"$dir/plank.ply"
check nothing_fits 1 "no hypothesis fits" "$i2a" register --source "$dir/c_src.ply" --target "$dir/plank.ply" --out "$dir/N.txt" --inlier-distance 0.006
expect nothing_fits_writes_nothing test ! -e "$dir/N.txt"
check missing_input 1 "cannot open" "$i2a" register --source "$dir/none.ply" --target "$dir/l_tgt.ply" --out "$dir/M.txt"
head -c 200 "$dir/l_src.ply" >"$dir/truncated.ply"
check truncated_input 1 "truncated.ply" "$i2a" register --source "$dir/truncated.ply" --target "$dir/l_tgt.ply" --out "$dir/M.txt"
expect bad_input_writes_nothing test ! -e "$dir/M.txt"
check usage_missing 2 "usage: i2a register" "$i2a" register --source "$dir/l_src.ply"
check usage_unknown 2 "unknown argument '--frob'" "$i2a" register --frob 1
check usage_bad_number 2 "--inlier-distance: expected a positive number" "$i2a" register --source a --target b --out c --inlier-distance -1

finish
