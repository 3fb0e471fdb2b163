"""The whole Imagine2Act / 3D Diffuser Actor inference, stage by stage.

run_policy(tensors, cfg, inputs, noise=None, seed=None, record=False)
  tensors  state-dict tensors without 'module.': raw checkpoint (BatchNorm
           separate) or policy-file tensors (BatchNorm folded)
  cfg      PolicyConfig with workspace_bounds set
  inputs   dict of arrays (numpy or torch), float32 unless noted:
             rgb_obs (B, ncam, 3, H, W) in [0, 1]
             pcd_obs (B, ncam, 3, H, W) world xyz in metres
             instruction (B, tokens, dim) (only with use_instruction)
             curr_gripper (B, nhist, 8 or 7) xyz, quaternion (cfg order), openness
             gt_matrix (B, 4, 4) (only for imagine2act)
             trajectory_mask (B, L) any dtype; only L is used
  noise    dict with noise_init (B, L, 9), noise_pos_steps (S-1, B, L, 3),
           noise_rot_steps (S-1, B, L, 6) (index k used at the k-th step,
           none at t = 0), or None to draw from torch.Generator(seed) in the
           reference's order: init, then per step t > 0 pos then rot.
Returns (output_trajectory (B, L, 8) numpy: xyz world, quaternion in cfg
order, openness probability; dict of intermediates under the official
manifest names, numpy copies, empty unless record).

Float32 eval-mode arithmetic throughout, torch ops in the reference's order:
with 1 torch thread the raw-checkpoint run reproduces the official code bit
for bit.
"""

from __future__ import annotations

from typing import Dict, Mapping, Optional, Tuple

import numpy as np
import torch

from .config import PolicyConfig
from .encoder import convert_inputs, encode, unnormalize_pos
from .head import denoising_head
from .rotations import matrix_to_quaternion, ortho6d_to_matrix
from .sampler import ddpm_step
from .schedules import inference_timesteps, schedules
from .weights import Weights


class InputError(ValueError):
    """An input array with the wrong shape, dtype or values; names the input."""


def _as_tensor(name: str, v, dtype=torch.float32) -> torch.Tensor:
    if isinstance(v, np.ndarray):
        v = torch.from_numpy(np.ascontiguousarray(v))
    if not isinstance(v, torch.Tensor):
        raise InputError(f"input '{name}': expected an array, got {type(v).__name__}")
    if dtype is not None:
        if v.dtype != dtype:
            raise InputError(f"input '{name}': expected dtype {str(dtype).replace('torch.', '')}, "
                             f"got {str(v.dtype).replace('torch.', '')}")
        if not torch.isfinite(v).all():
            raise InputError(f"input '{name}': contains NaN or Inf")
    return v


def _expect_shape(name: str, t: torch.Tensor, shape: Tuple) -> None:
    got = tuple(t.shape)
    if len(got) != len(shape) or any(s is not None and g != s for g, s in zip(got, shape)):
        want = tuple("*" if s is None else s for s in shape)
        raise InputError(f"input '{name}': expected shape {want}, got {got}")


def check_inputs(cfg: PolicyConfig, inputs: Mapping) -> Dict[str, torch.Tensor]:
    for k in ("rgb_obs", "pcd_obs", "curr_gripper"):
        if k not in inputs:
            raise InputError(f"input '{k}' is missing")
    out = {k: _as_tensor(k, inputs[k]) for k in ("rgb_obs", "pcd_obs", "curr_gripper")}
    bsz = out["rgb_obs"].shape[0] if out["rgb_obs"].dim() > 0 else 0
    if bsz < 1:
        raise InputError("input 'rgb_obs': batch size must be >= 1")
    h, w = cfg.image_size
    _expect_shape("rgb_obs", out["rgb_obs"], (bsz, cfg.num_cameras, 3, h, w))
    _expect_shape("pcd_obs", out["pcd_obs"], (bsz, cfg.num_cameras, 3, h, w))
    g = out["curr_gripper"]
    if g.dim() != 3 or g.shape[0] != bsz or g.shape[1] != cfg.nhist or g.shape[2] not in (7, 8):
        raise InputError(f"input 'curr_gripper': expected shape ({bsz}, {cfg.nhist}, 8), "
                         f"got {tuple(g.shape)}")
    if cfg.use_instruction:
        if "instruction" not in inputs:
            raise InputError("input 'instruction' is missing (the policy uses instructions)")
        out["instruction"] = _as_tensor("instruction", inputs["instruction"])
        _expect_shape("instruction", out["instruction"],
                      (bsz, cfg.instruction_tokens, cfg.instruction_dim))
    else:
        out["instruction"] = None
    if cfg.transformation_token:
        if "gt_matrix" not in inputs:
            raise InputError("input 'gt_matrix' is missing (imagine2act needs T_obj)")
        out["gt_matrix"] = _as_tensor("gt_matrix", inputs["gt_matrix"])
        _expect_shape("gt_matrix", out["gt_matrix"], (bsz, 4, 4))
    else:
        out["gt_matrix"] = None
    if "trajectory_mask" in inputs:
        m = _as_tensor("trajectory_mask", inputs["trajectory_mask"], dtype=None)
        if m.dim() != 2 or m.shape[0] != bsz or m.shape[1] < 1:
            raise InputError(f"input 'trajectory_mask': expected shape ({bsz}, L >= 1), "
                             f"got {tuple(m.shape)}")
        out["traj_len"] = int(m.shape[1])
    elif "traj_len" in inputs:
        out["traj_len"] = int(inputs["traj_len"])
    else:
        raise InputError("input 'trajectory_mask' is missing (it sets the trajectory length L)")
    return out


class _Noise:
    """Injected noise arrays, or a seeded generator drawing in the reference's order."""

    def __init__(self, noise: Optional[Mapping], seed: Optional[int], bsz: int, length: int,
                 steps: int):
        self.arrays = None
        self.gen = None
        if noise is not None:
            want = {"noise_init": (bsz, length, 9),
                    "noise_pos_steps": (steps - 1, bsz, length, 3),
                    "noise_rot_steps": (steps - 1, bsz, length, 6)}
            self.arrays = {}
            for k, shape in want.items():
                if k not in noise:
                    raise InputError(f"noise '{k}' is missing")
                t = _as_tensor(k, noise[k])
                _expect_shape(k, t, shape)
                self.arrays[k] = t
        else:
            self.gen = torch.Generator().manual_seed(int(0 if seed is None else seed))

    def draw(self, key: str, k: int, shape) -> torch.Tensor:
        if self.arrays is not None:
            a = self.arrays[key]
            return a.clone() if key == "noise_init" else a[k].clone()
        return torch.randn(shape, generator=self.gen, dtype=torch.float32)


def run_policy(tensors, cfg: PolicyConfig, inputs: Mapping, noise: Optional[Mapping] = None,
               seed: Optional[int] = None, record: bool = False
               ) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    cfg.validate()
    if cfg.workspace_bounds is None:
        raise InputError("config: workspace_bounds must be set")
    w = tensors if isinstance(tensors, Weights) else Weights(tensors)
    x = check_inputs(cfg, inputs)
    rec: Dict[str, np.ndarray] = {}

    def keep(name: str, t: torch.Tensor) -> None:
        if record:
            rec[name] = t.detach().clone().numpy()

    bounds = torch.tensor(np.asarray(cfg.workspace_bounds, dtype=np.float64))
    bsz, length = x["rgb_obs"].shape[0], x["traj_len"]
    timesteps = inference_timesteps(cfg.train_timesteps, cfg.inference_steps)
    sched = schedules(cfg)
    pos_ac = sched["diffusion.position.alphas_cumprod"]
    rot_ac = sched["diffusion.rotation.alphas_cumprod"]
    keep("sched_pos_betas", sched["diffusion.position.betas"])
    keep("sched_pos_alphas_cumprod", pos_ac)
    keep("sched_rot_betas", sched["diffusion.rotation.betas"])
    keep("sched_rot_alphas_cumprod", rot_ac)
    keep("sched_timesteps", torch.from_numpy(timesteps))
    rng = _Noise(noise, seed, bsz, length, len(timesteps))

    with torch.no_grad():
        pcd, gripper = convert_inputs(x["pcd_obs"], x["curr_gripper"], cfg, bounds)
        keep("curr_gripper_internal", gripper)
        fixed = encode(w, cfg, x["rgb_obs"], pcd, x["instruction"], gripper, x["gt_matrix"], keep)

        trajectory = rng.draw("noise_init", 0, (bsz, length, 9))
        keep("noise_init", trajectory)
        steps = {k: [] for k in ("timestep", "trajectory_in", "eps", "x0_pos", "x0_rot",
                                 "prev_pos", "prev_rot", "noise_pos", "noise_rot")}
        out = None
        for k, t in enumerate(timesteps.tolist()):
            t_vec = t * torch.ones(bsz).long()
            out = denoising_head(w, cfg, trajectory, t_vec, fixed)
            prev_t = int(timesteps[k + 1]) if k + 1 < len(timesteps) else -1
            z_pos = rng.draw("noise_pos_steps", k, (bsz, length, 3)) if t > 0 else None
            pos, x0_pos = ddpm_step(out[..., :3], t, prev_t, trajectory[..., :3], pos_ac, z_pos,
                                    cfg.clip_sample, cfg.clip_sample_range)
            z_rot = rng.draw("noise_rot_steps", k, (bsz, length, 6)) if t > 0 else None
            rot, x0_rot = ddpm_step(out[..., 3:9], t, prev_t, trajectory[..., 3:9], rot_ac, z_rot,
                                    cfg.clip_sample, cfg.clip_sample_range)
            if record:
                if k == 0:
                    keep(f"head_t{t}_in_trajectory", trajectory)
                    keep(f"head_t{t}_in_timestep", t_vec)
                    keep(f"head_t{t}_out", out)
                for key, v in (("timestep", t_vec), ("trajectory_in", trajectory), ("eps", out),
                               ("x0_pos", x0_pos), ("x0_rot", x0_rot), ("prev_pos", pos),
                               ("prev_rot", rot)):
                    steps[key].append(v.detach().clone())
                if z_pos is not None:
                    steps["noise_pos"].append(z_pos)
                    steps["noise_rot"].append(z_rot)
            trajectory = torch.cat((pos, rot), -1)

        final = torch.cat((trajectory, out[..., 9:]), -1)
        keep("trajectory_final_internal", final)
        result = _output_conversion(final, cfg, bounds)
        keep("output_trajectory", result)
    if record:
        for key in ("timestep", "trajectory_in", "eps", "x0_pos", "x0_rot", "prev_pos", "prev_rot"):
            rec[f"steps_{key}"] = torch.stack(steps[key]).numpy()
        shape_pos, shape_rot = (0, bsz, length, 3), (0, bsz, length, 6)
        rec["noise_pos_steps"] = (torch.stack(steps["noise_pos"]).numpy() if steps["noise_pos"]
                                  else np.zeros(shape_pos, np.float32))
        rec["noise_rot_steps"] = (torch.stack(steps["noise_rot"]).numpy() if steps["noise_rot"]
                                  else np.zeros(shape_rot, np.float32))
    return result.numpy().copy(), rec


def _output_conversion(final: torch.Tensor, cfg: PolicyConfig, bounds: torch.Tensor) -> torch.Tensor:
    """(B, L, 10) internal -> (B, L, 8): world xyz, quaternion, openness probability."""
    bsz, length = final.shape[:2]
    quat = matrix_to_quaternion(ortho6d_to_matrix(final[..., 3:9].reshape(bsz * length, 6)))
    sig = torch.cat([final[..., :3], quat.reshape(bsz, length, 4)], dim=-1)
    sig = torch.cat((sig, final[..., 9:]), -1)
    if cfg.quaternion_order == "xyzw":
        sig[..., 3:7] = sig[..., (4, 5, 6, 3)]
    sig[:, :, :3] = unnormalize_pos(sig[:, :, :3], bounds)
    sig[..., 7] = sig[..., 7].sigmoid()
    return sig
