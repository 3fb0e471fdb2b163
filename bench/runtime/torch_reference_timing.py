#!/usr/bin/python3
"""The project's PyTorch reference (exporter/i2a_reference) timed per stage
on the same policy and the same inputs as `i2a bench`, in the same run, and
the ratios reference / engine.

    /usr/bin/python3 bench/runtime/torch_reference_timing.py --i2a build/x/bin/i2a \
        [--policy FILE] [--runs N] [--engine-threads 2] [--torch-threads 1,2] [--out DIR]

Without --policy, `i2a bench` writes its synthetic paper-size policy first
(/tmp/i2a_bench_paper.i2a). The inputs are seeded (random_inputs of the
reference), written as .npy into --out and given to `i2a bench --inputs`.
The reference runs the way the official code runs (eval mode, no_grad,
float32, torch's own kernels) with each torch thread count of
--torch-threads; the fastest is reported ("best thread setting").
Stages, as in `i2a bench`: backbone + FPN of one camera image, one denoising
head call, the full inference (100 steps; the reference recomputes the goal
camera every call, so its full inference is compared with the engine's
steady state and with its uncached first call). The project's reference
computes only the FPN level the policy reads; the official code computes
all five (6.4 instead of 0.49 GFLOP), so the official backbone + FPN is
slower than this reference's.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "exporter"))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from i2a_export.metadata import config_from_metadata  # noqa: E402
from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.backbone import fpn_res3, resnet_features  # noqa: E402
from i2a_reference.encoder import convert_inputs, encode  # noqa: E402
from i2a_reference.head import denoising_head  # noqa: E402
from i2a_reference.model import check_inputs, run_policy  # noqa: E402
from i2a_reference.random_policy import random_inputs  # noqa: E402
from i2a_reference.weights import Weights  # noqa: E402


def timed(fn, runs):
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--i2a", required=True, help="the i2a binary")
    ap.add_argument("--policy", default=None)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--engine-threads", type=int, default=2)
    ap.add_argument("--torch-threads", default="1,2")
    ap.add_argument("--out", default="/tmp/i2a_torch_reference_timing")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    policy = a.policy
    if policy is None:
        policy = "/tmp/i2a_bench_paper.i2a"
        subprocess.run([a.i2a, "bench", "--runs", "1", "--threads", "1"], check=True, stdout=subprocess.DEVNULL)
    meta, tensors = read_policy(policy)
    cfg = config_from_metadata(meta)
    inputs = random_inputs(cfg, torch.Generator().manual_seed(7), 1, 1)
    for k, v in inputs.items():
        np.save(os.path.join(a.out, k + ".npy"), v)

    # The engine first, in the same run.
    engine_json = os.path.join(a.out, "i2a_bench.json")
    subprocess.run([a.i2a, "bench", "--policy", policy, "--inputs", a.out, "--threads", str(a.engine_threads),
                    "--runs", str(a.runs), "--json", engine_json], check=True)
    with open(engine_json) as f:
        engine = json.load(f)

    w = Weights(tensors)
    x = check_inputs(cfg, inputs)
    bounds = torch.tensor(np.asarray(cfg.workspace_bounds, dtype=np.float64))
    results = {}
    for threads in [int(t) for t in a.torch_threads.split(",")]:
        torch.set_num_threads(threads)
        with torch.no_grad():
            pcd, gripper = convert_inputs(x["pcd_obs"], x["curr_gripper"], cfg, bounds)
            img = x["rgb_obs"][:, 0].clone()
            backbone = timed(lambda: fpn_res3(resnet_features(img, w, cfg), w), a.runs)
            fixed = encode(w, cfg, x["rgb_obs"], pcd, x["instruction"], gripper, x["gt_matrix"], lambda n, t: None)
            traj = torch.randn((1, 1, 9), generator=torch.Generator().manual_seed(1))
            tvec = torch.full((1,), 50, dtype=torch.long)
            head = timed(lambda: denoising_head(w, cfg, traj, tvec, fixed), max(5, 4 * a.runs))
        full = timed(lambda: run_policy(w, cfg, inputs, seed=1), a.runs)
        results[threads] = {"backbone_fpn": backbone, "denoising_step": head, "full_inference": full}
        print(f"torch {torch.__version__}, {threads} thread(s): backbone+FPN {backbone:.1f} ms, head call "
              f"{head:.2f} ms, full inference {full:.1f} ms")
    best = min(results, key=lambda t: results[t]["full_inference"])
    ref = results[best]
    print(f"\nreference (best: {best} torch thread(s)) / engine ({engine['isa']}, {engine['threads']} threads):")
    for stage in ("backbone_fpn", "denoising_step", "full_inference"):
        e = engine[stage]["median_ms"]
        print(f"  {stage:16s} reference {ref[stage]:10.2f} ms  engine {e:10.2f} ms  ratio {ref[stage] / e:6.2f}x")
    u = engine["full_inference_uncached_ms"]
    print(f"  {'full (uncached)':16s} reference {ref['full_inference']:10.2f} ms  engine {u:10.2f} ms  "
          f"ratio {ref['full_inference'] / u:6.2f}x")
    with open(os.path.join(a.out, "ratios.json"), "w") as f:
        json.dump({"reference_ms": results, "best_torch_threads": best, "engine": engine}, f, indent=1)


if __name__ == "__main__":
    main()
