#!/usr/bin/python3
"""One denoising-head call of a policy file, exported to ONNX for ONNX
Runtime (issue 9: the engine's step against ONNX Runtime on the same
machine, in the same run; bench/onnx/onnx_step_timing.sh drives it).

    /usr/bin/python3 bench/onnx/export_head_step.py --policy P --out DIR

The graph is the project's PyTorch reference head (exporter/i2a_reference/
head.py, the official operator order) traced with the encoder's outputs as
inputs, so ONNX Runtime computes exactly one step of what the engine times
as `denoising_step`: the weights become constants, the inputs are seeded
(random_inputs of the reference, seed 7, as torch_reference_timing.py).
Writes DIR/head_step.onnx, DIR/inputs.json (name, shape, dtype and raw file
of each input) with the raw little-endian inputs, and DIR/torch_output.bin
(the reference's output, to check ONNX Runtime's result against).
"""

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "exporter"))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from i2a_export.metadata import config_from_metadata  # noqa: E402
from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.encoder import Fixed, convert_inputs, encode  # noqa: E402
from i2a_reference.head import denoising_head  # noqa: E402
from i2a_reference.model import check_inputs  # noqa: E402
from i2a_reference.random_policy import random_inputs  # noqa: E402
from i2a_reference.weights import Weights  # noqa: E402


class HeadStep(torch.nn.Module):
    def __init__(self, w, cfg, has_instruction):
        super().__init__()
        self.w, self.cfg, self.has_instruction = w, cfg, has_instruction

    def forward(self, trajectory, timestep, context_feats, context, adaln_gripper_feats, fps_feats, fps_pos,
                instr_feats=None):
        fx = Fixed(context_feats, context, instr_feats if self.has_instruction else None, adaln_gripper_feats,
                   fps_feats, fps_pos)
        return denoising_head(self.w, self.cfg, trajectory, timestep, fx)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--opset", type=int, default=14)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    meta, tensors = read_policy(a.policy)
    cfg = config_from_metadata(meta)
    inputs = random_inputs(cfg, torch.Generator().manual_seed(7), 1, 1)
    w = Weights(tensors)
    x = check_inputs(cfg, inputs)
    bounds = torch.tensor(np.asarray(cfg.workspace_bounds, dtype=np.float64))
    with torch.no_grad():
        pcd, gripper = convert_inputs(x["pcd_obs"], x["curr_gripper"], cfg, bounds)
        fx = encode(w, cfg, x["rgb_obs"], pcd, x["instruction"], gripper, x["gt_matrix"], lambda n, t: None)
        trajectory = torch.randn((1, 1, 9), generator=torch.Generator().manual_seed(1))
        timestep = torch.full((1,), 50, dtype=torch.long)
        has_instruction = fx.instr_feats is not None
        named = [("trajectory", trajectory), ("timestep", timestep), ("context_feats", fx.context_feats),
                 ("context", fx.context), ("adaln_gripper_feats", fx.adaln_gripper_feats),
                 ("fps_feats", fx.fps_feats), ("fps_pos", fx.fps_pos)]
        if has_instruction:
            named.append(("instr_feats", fx.instr_feats))
        model = HeadStep(w, cfg, has_instruction)
        args = tuple(t for _, t in named)
        expected = model(*args)
        path = os.path.join(a.out, "head_step.onnx")
        torch.onnx.export(model, args, path, input_names=[n for n, _ in named], output_names=["eps"],
                          opset_version=a.opset, do_constant_folding=True)
    manifest = []
    for name, t in named:
        arr = t.numpy()
        fname = name + ".bin"
        arr.tofile(os.path.join(a.out, fname))
        manifest.append({"name": name, "shape": list(arr.shape), "dtype": str(arr.dtype), "file": fname})
    expected.numpy().astype(np.float32).tofile(os.path.join(a.out, "torch_output.bin"))
    with open(os.path.join(a.out, "inputs.json"), "w") as f:
        json.dump({"inputs": manifest, "output_shape": list(expected.shape), "torch": torch.__version__,
                   "policy": os.path.abspath(a.policy)}, f, indent=1)
    print(f"wrote {path} ({os.path.getsize(path) / 1e6:.1f} MB), {len(named)} inputs, output {tuple(expected.shape)}")


if __name__ == "__main__":
    main()
