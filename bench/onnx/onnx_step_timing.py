#!/usr/bin/python3
"""One denoising step: the engine (`i2a bench`) against ONNX Runtime on the
same paper-size policy, in the same run, and the ratio (issue 9's target:
the engine's step >= 5x faster than ONNX Runtime where it is installed).

    /usr/bin/python3 bench/onnx/onnx_step_timing.py --i2a build/x/bin/i2a --ort-dir DIR \
        [--policy FILE] [--runs N] [--engine-threads 2] [--ort-threads 1,2] [--out DIR]

--ort-dir: where `ONNXRUNTIME_NODE_INSTALL=skip npm install onnxruntime-node`
was run (the package ships its CPU library; no download at install time
with that variable). Without --policy, `i2a bench` writes its synthetic
paper-size policy first (/tmp/i2a_bench_paper.i2a). The head step is
exported by export_head_step.py (the project's PyTorch reference head,
traced, weights as constants, opset 14) and timed by time_head_step.js
(CPU provider, full graph optimisation, each thread count; the best is
reported, as for PyTorch). ONNX Runtime's output is checked against the
reference's (printed). Prints a table and writes DIR/onnx_ratios.json.
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--i2a", required=True)
    ap.add_argument("--ort-dir", required=True, help="the folder holding node_modules/onnxruntime-node")
    ap.add_argument("--policy", default=None)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--engine-threads", type=int, default=2)
    ap.add_argument("--ort-threads", default="1,2")
    ap.add_argument("--out", default="/tmp/i2a_onnx_step_timing")
    a = ap.parse_args()
    modules = os.path.join(os.path.abspath(a.ort_dir), "node_modules")
    if not os.path.isdir(os.path.join(modules, "onnxruntime-node")):
        sys.exit(f"onnx_step_timing: no onnxruntime-node under {modules} "
                 "(run `ONNXRUNTIME_NODE_INSTALL=skip npm install onnxruntime-node` there)")
    os.makedirs(a.out, exist_ok=True)
    policy = a.policy
    if policy is None:
        policy = "/tmp/i2a_bench_paper.i2a"
        subprocess.run([a.i2a, "bench", "--runs", "1", "--threads", "1"], check=True, stdout=subprocess.DEVNULL)
    subprocess.run([sys.executable, os.path.join(HERE, "export_head_step.py"), "--policy", policy, "--out", a.out],
                   check=True)
    # The engine, then ONNX Runtime, one after the other in the same run.
    engine_json = os.path.join(a.out, "i2a_bench.json")
    subprocess.run([a.i2a, "bench", "--policy", policy, "--threads", str(a.engine_threads), "--runs", str(a.runs),
                    "--json", engine_json], check=True, stdout=subprocess.DEVNULL)
    with open(engine_json) as f:
        engine = json.load(f)
    env = dict(os.environ, NODE_PATH=modules)
    ort = json.loads(subprocess.run(["node", os.path.join(HERE, "time_head_step.js"), a.out, "--runs", str(a.runs),
                                     "--threads", a.ort_threads], check=True, env=env, capture_output=True,
                                    text=True).stdout)
    step = engine["denoising_step"]
    print(f"engine ({engine['isa']}, {engine['threads']} threads): denoising step median {step['median_ms']:.2f} ms, "
          f"p99 {step['p99_ms']:.2f}, max {step['max_ms']:.2f}")
    best = None
    for t, r in sorted(ort["threads"].items(), key=lambda kv: int(kv[0])):
        print(f"ONNX Runtime {ort['onnxruntime']}, {t} thread(s): median {r['median_ms']:.2f} ms, "
              f"p99 {r['p99_ms']:.2f}, max {r['max_ms']:.2f}; max |ORT - torch| {r['max_abs_diff_vs_torch']:.2e}")
        if best is None or r["median_ms"] < ort["threads"][best]["median_ms"]:
            best = t
    ratio = ort["threads"][best]["median_ms"] / step["median_ms"]
    print(f"ratio ONNX Runtime (best: {best} thread(s)) / engine: {ratio:.2f}x (target >= 5x)")
    with open(os.path.join(a.out, "onnx_ratios.json"), "w") as f:
        json.dump({"engine": {"isa": engine["isa"], "threads": engine["threads"], "denoising_step": step},
                   "onnxruntime": ort, "best_ort_threads": int(best), "ratio": ratio}, f, indent=1)


if __name__ == "__main__":
    main()
