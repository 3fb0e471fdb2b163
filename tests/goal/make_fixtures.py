#!/usr/bin/env python3
"""Writes fixtures/goal/: small files that pin the goal stage to the release's
numpy formulas. Run with the Python that has numpy and Pillow
(/usr/bin/python3 on the project machine) from the repository root:

    /usr/bin/python3 tests/goal/make_fixtures.py [SHARED_DIR]

* depth_rlbench_24x16.png      - RGB-encoded depth (random 24-bit codes and
                                 the extreme codes), made here, not copied.
* depth_rlbench_24x16_m.npy    - its decoding by the release's formula
                                 (utils/depth_to_uint16.py rgb_image_to_depth;
                                 numpy promotes it to float64).
* points_rlbench_24x16.npy     - back-projection by the release's formula
                                 (utils/align_with_fp.py, float64), with the
                                 release's 256x256 intrinsics.
* release_depth_hashes.json    - only when SHARED_DIR (default ../shared) is
                                 present: xxh64 of the float64 depth and of the
                                 float64 camera points the release's formulas
                                 give for each shared RLBench depth image, so a
                                 test can check bit equality without copying
                                 the data into the repository.
"""
import json
import math
import os
import sys

import numpy as np
from PIL import Image

DEPTH_SCALE = 2**24 - 1
NEAR, FAR = 0.01, 4.50


def release_depth(rgb):
    # utils/depth_to_uint16.py / align_with_fp.py, operation for operation.
    rgb = rgb.astype(np.uint32)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    int_val = (r * 256 + g) * 256 + b
    depth_nm = int_val.astype(np.float32) / DEPTH_SCALE
    return depth_nm * (FAR - NEAR) + NEAR


def release_points(depth, fx, fy, cx, cy):
    h, w = depth.shape
    i, j = np.meshgrid(np.arange(w), np.arange(h))
    z = depth
    x = (i - cx) * z / fx
    y = (j - cy) * z / fy
    return np.stack((x, y, z), axis=-1)


def main():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = os.path.join(root, "fixtures", "goal")
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(20240604)
    h, w = 16, 24
    codes = rng.integers(0, 2**24, size=(h, w), dtype=np.int64)
    codes[0, :4] = [0, 1, 2**24 - 2, 2**24 - 1]
    rgb = np.stack([(codes >> 16) & 255, (codes >> 8) & 255, codes & 255], axis=-1).astype(np.uint8)
    Image.fromarray(rgb, "RGB").save(os.path.join(out, "depth_rlbench_24x16.png"))
    depth = release_depth(np.array(Image.open(os.path.join(out, "depth_rlbench_24x16.png")).convert("RGB")))
    assert depth.dtype == np.float64  # numpy promotes: the divisor needs uint32
    np.save(os.path.join(out, "depth_rlbench_24x16_m.npy"), depth)
    fx, fy, cx, cy = -351.6771208, -351.6771208, 128.0, 128.0
    pts = release_points(depth, fx, fy, cx, cy)
    assert pts.dtype == np.float64
    np.save(os.path.join(out, "points_rlbench_24x16.npy"), pts)

    shared = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "..", "shared")
    ddir = os.path.join(shared, "fixtures", "rlbench-imagine2act", "image", "depth")
    if os.path.isdir(ddir):
        import xxhash
        table = {}
        for name in sorted(os.listdir(ddir)):
            d = release_depth(np.array(Image.open(os.path.join(ddir, name)).convert("RGB")))
            wd = d.shape[1]
            f = -(wd / 2) / math.tan(math.radians(20.0))
            p = release_points(d, f, f, wd / 2, wd / 2)
            table[name] = {
                "size": [int(d.shape[1]), int(d.shape[0])],
                "fx": f,
                "depth_f64_xxh64": xxhash.xxh64(np.ascontiguousarray(d).tobytes()).hexdigest(),
                "points_f64_xxh64": xxhash.xxh64(np.ascontiguousarray(p).tobytes()).hexdigest(),
            }
        with open(os.path.join(out, "release_depth_hashes.json"), "w") as fh:
            json.dump(table, fh, indent=1, sort_keys=True)
            fh.write("\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
