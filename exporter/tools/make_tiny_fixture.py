#!/usr/bin/python3
"""Generates fixtures/tiny/: the project's own small golden fixture.

Deterministic and seeded: a random-weight policy with the official key names
and checkpoint format, seeded inputs, the noise the reference drew, and every
intermediate and output of the project's PyTorch reference
(exporter/i2a_reference) under the official manifest names, plus a
manifest.json in the official style. The C++ runtime is golden-tested
against these files on a fresh clone, where ../shared is absent.

Variants (one folder each):
  fixtures/tiny/                 imagine2act, official checkpoint format
                                 (module. prefixes, optimizer, attnpool kept),
                                 F=24, 4 heads, nhist 3, 2 cameras, 64x32
                                 (H x W, non-square on purpose), RN50 layout at
                                 width 2, 53 x 64 instruction, B=2, L=3, 100 steps
  fixtures/tiny/ncam1/           the same checkpoint with one camera, B=1, L=1
  fixtures/tiny/diffuser_actor/  plain 3D Diffuser Actor saved as a bare state
                                 dict without the dropped tensors: F=18,
                                 3 heads, nhist 2, 32x32, other layer counts,
                                 no instruction, wxyz quaternions, T=50 with
                                 10 inference steps, FPS factor 4, B=1, L=2
  fixtures/tiny/vector_token/    this project's imagine2act_vector_token variant
                                 (format 1.1): the tiny imagine2act layout with the
                                 vector token's two Linear layers, backbone
                                 (1, 1, 1, 1), F=12, 2 heads, 32x32, bare state
                                 dict, B=2, L=1
  fixtures/tiny/goal_anchor/     this project's imagine2act_goal_anchor variant
                                 (format 1.2): vector_token's layout plus the
                                 goal-anchor embedding, B=1, L=1

Usage: make_tiny_fixture.py [--out DIR] [--only FOLDER]   (default: <repo>/fixtures/tiny, all)
Run with /usr/bin/python3; torch is pinned to one thread.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from i2a_reference.config import PolicyConfig, config_to_dict  # noqa: E402
from i2a_reference.layout import attnpool_shapes  # noqa: E402
from i2a_reference.model import run_policy  # noqa: E402
from i2a_reference.random_policy import (official_checkpoint, random_inputs,  # noqa: E402
                                         random_state_dict)

MEANINGS = {
    "rgb_obs": "input: (B,ncam,3,H,W) rgb in [0,1]; camera 0 = front, camera 1 = imagined goal",
    "pcd_obs": "input: (B,ncam,3,H,W) world xyz (m) per pixel",
    "instruction": "input: (B,tokens,dim) instruction token features (seeded N(0,1) stand-in)",
    "curr_gripper": "input: (B,nhist,8) xyz + quaternion (config order) + openness; the model uses [..., :7]",
    "gt_matrix": "input: (B,4,4) T_obj (rotation <= 60 deg, translation <= 0.3 m)",
    "trajectory_mask": "input: (B,L) bool, all False; only L is used",
    "gripper_loc_bounds": "(2,3) float64 workspace [[min xyz],[max xyz]], buffer already applied",
    "noise_init": "(B,L,9) first draw: initial trajectory x_T",
    "noise_pos_steps": "(S-1,B,L,3) position DDPM variance noise; index k is used at the k-th step (none at t=0)",
    "noise_rot_steps": "(S-1,B,L,6) rotation DDPM variance noise; index k is used at the k-th step",
    "rgb_normalized": "(B,ncam,3,H,W) backbone input = CLIP-normalised rgb_obs",
    "backbone_res1_cam0": "(B,w,H/2,W/2) ModifiedResNet 'res1' (stem) of camera 0",
    "backbone_res2_cam0": "(B,4w,H/4,W/4) 'res2' (layer1) of camera 0",
    "backbone_res3_cam0": "(B,8w,H/8,W/8) 'res3' (layer2) of camera 0",
    "backbone_res4_cam0": "(B,16w,H/16,W/16) 'res4' (layer3) of camera 0",
    "backbone_res5_cam0": "(B,32w,H/32,W/32) 'res5' (layer4) of camera 0",
    "fpn_res3": "(B,ncam,F,H/8,W/8) FPN output level 'res3' (the only level used)",
    "context_feats_pre_vl": "(B,N,F) rearranged fpn_res3 (before language attention)",
    "instr_feats": "(B,tokens,F) instruction_encoder(instruction)",
    "curr_gripper_internal": "(B,nhist,9) curr_gripper after workspace normalisation + 6D",
    "gripper_feats": "(B,nhist,F) gripper-history encoder output",
    "context_feats": "(B,N,F) after vision-language attention (= pre_vl without instruction)",
    "context": "(B,N,3) normalised xyz of each context token (bilinear-resized pcd)",
    "adaln_gripper_feats": "(B,M,F) gripper_feats (+ transformation token as last row for imagine2act)",
    "fps_indices": "(B,K) int64 farthest point sampling indices into the N context tokens",
    "fps_feats": "(K,B,F) sampled context_feats (sequence-first)",
    "fps_pos": "(B,K,F,2) rotary codes (cos, sin) of the sampled context positions",
    "steps_timestep": "(S,B) int64 timestep of each head call",
    "steps_trajectory_in": "(S,B,L,9) trajectory fed to the head at each step",
    "steps_eps": "(S,B,L,10) head output at each step",
    "steps_x0_pos": "(S,B,L,3) position x0 estimate (after clipping)",
    "steps_x0_rot": "(S,B,L,6) rotation x0 estimate (after clipping)",
    "steps_prev_pos": "(S,B,L,3) position x_(t-1) after each step",
    "steps_prev_rot": "(S,B,L,6) rotation x_(t-1) after each step",
    "trajectory_final_internal": "(B,L,10) after the loop: [pos(3), rot6D(6), openness logit of the last head call]",
    "output_trajectory": "(B,L,8) model output: xyz (world), quaternion (config order), openness probability",
    "sched_pos_betas": "(T,) float32 betas of the position scheduler",
    "sched_pos_alphas_cumprod": "(T,) float32 alphas_cumprod of the position scheduler",
    "sched_rot_betas": "(T,) float32 betas of the rotation scheduler",
    "sched_rot_alphas_cumprod": "(T,) float32 alphas_cumprod of the rotation scheduler",
    "sched_timesteps": "(S,) int64 inference timesteps",
}

TINY_I2A = PolicyConfig(
    architecture="imagine2act", embedding_dim=24, num_heads=4, nhist=3, num_cameras=2,
    image_size=(64, 32), use_instruction=True, instruction_tokens=53, instruction_dim=64,
    fps_factor=5, quaternion_order="xyzw", backbone_layers=(3, 4, 6, 3), backbone_width=2,
    workspace_bounds=np.array([[-0.35, -0.6, 0.67], [0.69, 0.56, 1.55]]),
    train_timesteps=100, inference_steps=100)

TINY_DA = PolicyConfig(
    architecture="diffuser_actor", embedding_dim=18, num_heads=3, nhist=2, num_cameras=2,
    image_size=(32, 32), use_instruction=False, vl_attention_layers=0, lang_attention_layers=0,
    fps_factor=4, quaternion_order="wxyz",
    backbone_layers=(2, 1, 2, 1), backbone_width=2, gripper_context_layers=2,
    cross_attn_layers=1, self_attn_layers=2, rotation_self_attn_layers=1,
    position_self_attn_layers=1,
    workspace_bounds=np.array([[-0.5, -0.4, 0.6], [0.5, 0.6, 1.4]]),
    train_timesteps=50, inference_steps=10)

VARIANTS = [
    # (folder, config, weight seed, input seed, noise seed, batch, length, checkpoint)
    ("", TINY_I2A, 11, 12, 13, 2, 3, "official"),
    ("ncam1", None, None, 22, 23, 1, 1, "../checkpoint.pth"),
    ("diffuser_actor", TINY_DA, 31, 32, 33, 1, 2, "bare"),
    ("vector_token", dataclasses.replace(TINY_I2A, architecture="imagine2act_vector_token",
                                         embedding_dim=12, num_heads=2, backbone_layers=(1, 1, 1, 1),
                                         image_size=(32, 32)),
     41, 42, 43, 2, 1, "bare"),
    ("goal_anchor", dataclasses.replace(TINY_I2A, architecture="imagine2act_goal_anchor",
                                        embedding_dim=12, num_heads=2, backbone_layers=(1, 1, 1, 1),
                                        image_size=(32, 32)),
     51, 52, 53, 1, 1, "bare"),
]
INPUT_NAMES = ("rgb_obs", "pcd_obs", "instruction", "curr_gripper", "gt_matrix", "trajectory_mask")


def export_args(cfg: PolicyConfig) -> list:
    """i2a-export options that reproduce cfg from the checkpoint (paths relative
    to the variant's folder); exporter/tools/export_fixture.py applies them."""
    args = ["--bounds", "gripper_loc_bounds.npy", "--bounds-buffer", "0",
            "--heads", str(cfg.num_heads), "--cameras", str(cfg.num_cameras),
            "--image-size", str(cfg.image_size[0]), str(cfg.image_size[1]),
            "--fps-factor", str(cfg.fps_factor), "--steps", str(cfg.train_timesteps),
            "--inference-steps", str(cfg.inference_steps), "--quaternion", cfg.quaternion_order,
            "--instruction-tokens", str(cfg.instruction_tokens)]
    if not cfg.use_instruction:
        args.append("--no-instruction")
    return args


def _save_npy(path: str, a: np.ndarray) -> None:
    with open(path, "wb") as f:
        np.save(f, np.ascontiguousarray(a), allow_pickle=False)


def make_variant(out_dir: str, folder: str, cfg: PolicyConfig, weight_seed, input_seed: int,
                 noise_seed: int, batch: int, length: int, checkpoint: str, shared_sd=None):
    d = os.path.join(out_dir, folder) if folder else out_dir
    os.makedirs(d, exist_ok=True)
    if checkpoint == "official":
        sd = random_state_dict(cfg, torch.Generator().manual_seed(weight_seed),
                               attnpool_shapes(cfg.backbone_width, spacial=2, output_dim=16))
        torch.save(official_checkpoint(sd), os.path.join(d, "checkpoint.pth"))
        ck_meaning = ("official-format checkpoint: {'weight': {'module.'+k: v}, 'optimizer': "
                      "AdamW state_dict (two groups), 'iter': 0, 'best_loss': None}")
    elif checkpoint == "bare":
        sd = random_state_dict(cfg, torch.Generator().manual_seed(weight_seed), include_dropped=False)
        torch.save(sd, os.path.join(d, "checkpoint.pth"))
        ck_meaning = ("bare state dict (no 'module.' prefix, no wrapper) without the tensors "
                      "the policy drops (attnpool, goal_gripper_embed, dead FPN levels, ...)")
    else:
        sd = shared_sd
        ck_meaning = None

    inputs = random_inputs(cfg, torch.Generator().manual_seed(input_seed), batch, length)
    if not cfg.use_instruction:
        del inputs["instruction"]
    if not cfg.transformation_token:
        del inputs["gt_matrix"]
    out, rec = run_policy(sd, cfg, inputs, seed=noise_seed, record=True)

    files = {}

    def put(name, a):
        a = np.asarray(a)
        _save_npy(os.path.join(d, name + ".npy"), a)
        files[name + ".npy"] = {"shape": list(a.shape), "dtype": str(a.dtype),
                                "meaning": MEANINGS.get(name, name)}

    for name in INPUT_NAMES:
        if name in inputs:
            put(name, inputs[name])
    put("gripper_loc_bounds", np.asarray(cfg.workspace_bounds, dtype=np.float64))
    for name in sorted(rec):
        put(name, rec[name])
    if ck_meaning:
        files["checkpoint.pth"] = {"meaning": ck_meaning,
                                   "bytes": os.path.getsize(os.path.join(d, "checkpoint.pth"))}
    manifest = {
        "config_name": f"tiny{'/' + folder if folder else ''}",
        "generator": "exporter/tools/make_tiny_fixture.py (project reference exporter/i2a_reference)",
        "config": config_to_dict(cfg),
        "checkpoint": "checkpoint.pth" if ck_meaning else checkpoint,
        "export_args": export_args(cfg),
        "batch": batch, "traj_len": length,
        "seeds": {"weights torch.Generator": weight_seed, "inputs torch.Generator": input_seed,
                  "noise torch.Generator (reference draw order)": noise_seed},
        "noise_replay_order": "draws in order: noise_init, then for each step with t > 0: "
                              "noise_pos_steps[k], noise_rot_steps[k]",
        "environment": {"torch": torch.__version__, "numpy": np.__version__, "threads": 1,
                        "note": "float intermediates depend on the BLAS library (torch's "
                                "libblas.so.3) in the last bits; made with OpenBLAS"},
        "weights_rule": "see exporter/i2a_reference/random_policy.py",
        "files": files,
    }
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1, sort_keys=False)
        f.write("\n")
    return sd


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.dirname(HERE)),
                                                  "fixtures", "tiny"))
    ap.add_argument("--only", default=None, help="write only this variant's folder ('' = the base)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    base_sd = None
    for folder, cfg, ws, ins, ns, b, l, ck in VARIANTS:
        if args.only is not None and folder != args.only and not (folder == "" and args.only == "ncam1"):
            continue
        if cfg is None:
            cfg = dataclasses.replace(TINY_I2A, num_cameras=1)
        sd = make_variant(args.out, folder, cfg, ws, ins, ns, b, l, ck, shared_sd=base_sd)
        if folder == "":
            base_sd = sd
    return 0


if __name__ == "__main__":
    sys.exit(main())
