"""Seeded random policies and inputs in the official formats.

random_state_dict(cfg, gen, attnpool) builds a state dict with the official
key names, order and shapes (layout.checkpoint_layout) and the value rules
the official golden set used ("rerandomize_policy" in its manifest):
  >= 2-dim tensors          N(0, 1/sqrt(fan_in)), fan_in = prod(shape[1:])
  LayerNorm/BatchNorm weight 1 + N(0, 0.1)
  other 1-dim (biases)      N(0, 0.05)
  BatchNorm running_mean    N(0, 0.1)
  BatchNorm running_var     U(0.5, 1.5)
  num_batches_tracked       0 (int64 scalar)
official_checkpoint(sd) wraps it as the official training code saves it:
{"weight": {"module." + k: v}, "optimizer": AdamW state_dict with the
official two groups (no weight decay for biases), "iter": 0, "best_loss": None}.

random_inputs(cfg, gen, batch, length) makes inputs of the manifest names in
the documented units: rgb in [0, 1]; pcd a smooth surface inside the
workspace (metres); instruction N(0, 1) stand-ins for CLIP token features;
gripper history inside the workspace with random unit quaternions (in the
configured order) and openness 0/1; T_obj a rotation <= 60 deg and a
translation <= 0.3 m; trajectory_mask all False.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import Dict, Optional

import numpy as np
import torch

from .config import PolicyConfig
from .layout import checkpoint_layout


def random_state_dict(cfg: PolicyConfig, gen: torch.Generator,
                      attnpool: Optional[dict] = None, include_dropped: bool = True) -> "OrderedDict":
    sd: "OrderedDict[str, torch.Tensor]" = OrderedDict()
    for spec in checkpoint_layout(cfg, attnpool):
        if spec.fate == "drop" and not include_dropped:
            continue
        if spec.shape is None:
            raise ValueError(f"random_state_dict: shape of '{spec.name}' unknown; pass attnpool shapes")
        shape = spec.shape
        if spec.kind == "bn_count":
            sd[spec.name] = torch.tensor(0, dtype=torch.int64)
        elif spec.kind == "bn_var":
            sd[spec.name] = torch.rand(shape, generator=gen) + 0.5
        elif spec.kind == "bn_mean":
            sd[spec.name] = torch.randn(shape, generator=gen) * 0.1
        elif spec.kind == "norm_weight":
            sd[spec.name] = 1.0 + torch.randn(shape, generator=gen) * 0.1
        elif len(shape) >= 2:
            fan_in = int(np.prod(shape[1:]))
            sd[spec.name] = torch.randn(shape, generator=gen) / math.sqrt(fan_in)
        else:
            sd[spec.name] = torch.randn(shape, generator=gen) * 0.05
    return sd


def official_checkpoint(sd: Dict[str, torch.Tensor], lr: float = 1e-4) -> dict:
    params = OrderedDict()
    for k, v in sd.items():
        is_buffer = k.endswith(("running_mean", "running_var", "num_batches_tracked"))
        if not is_buffer:
            params[k] = torch.nn.Parameter(v.clone())
    no_decay = ("bias", "LayerNorm.weight", "LayerNorm.bias")
    groups = [{"params": [], "weight_decay": 0.0, "lr": lr},
              {"params": [], "weight_decay": 5e-4, "lr": lr}]
    for name, p in params.items():
        groups[0 if any(nd in name for nd in no_decay) else 1]["params"].append(p)
    optimizer = torch.optim.AdamW(groups)
    return {"weight": OrderedDict(("module." + k, v) for k, v in sd.items()),
            "optimizer": optimizer.state_dict(), "iter": 0, "best_loss": None}


def _random_rotation(gen: torch.Generator, max_angle: float) -> np.ndarray:
    axis = torch.randn(3, generator=gen, dtype=torch.float64).numpy()
    axis /= np.linalg.norm(axis)
    angle = float(torch.rand(1, generator=gen, dtype=torch.float64)) * max_angle
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def random_inputs(cfg: PolicyConfig, gen: torch.Generator, batch: int, length: int) -> Dict[str, np.ndarray]:
    h, w = cfg.image_size
    ncam = cfg.num_cameras
    lo, hi = (np.asarray(cfg.workspace_bounds, dtype=np.float64)[i] for i in (0, 1))
    span = hi - lo
    rgb = torch.rand((batch, ncam, 3, h, w), generator=gen).numpy()

    v, u = np.meshgrid(np.linspace(0.0, 1.0, h), np.linspace(0.0, 1.0, w), indexing="ij")
    pcd = np.empty((batch, ncam, 3, h, w), dtype=np.float64)
    for b in range(batch):
        for c in range(ncam):
            phase = torch.rand(2, generator=gen, dtype=torch.float64).numpy() * 2 * math.pi
            jitter = torch.randn((3, h, w), generator=gen, dtype=torch.float64).numpy() * 0.003
            pcd[b, c, 0] = lo[0] + span[0] * (0.05 + 0.9 * u)
            pcd[b, c, 1] = lo[1] + span[1] * (0.05 + 0.9 * v)
            pcd[b, c, 2] = lo[2] + span[2] * (0.3 + 0.15 * np.sin(4 * u + phase[0])
                                               * np.cos(3 * v + phase[1]))
            pcd[b, c] += jitter

    out = {"rgb_obs": rgb.astype(np.float32), "pcd_obs": pcd.astype(np.float32)}
    out["instruction"] = torch.randn((batch, cfg.instruction_tokens, cfg.instruction_dim),
                                     generator=gen).numpy()
    grip = np.empty((batch, cfg.nhist, 8), dtype=np.float64)
    grip[..., :3] = lo + span * (0.1 + 0.8 * torch.rand((batch, cfg.nhist, 3), generator=gen,
                                                        dtype=torch.float64).numpy())
    q = torch.randn((batch, cfg.nhist, 4), generator=gen, dtype=torch.float64).numpy()
    grip[..., 3:7] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    grip[..., 7] = (torch.rand((batch, cfg.nhist), generator=gen) > 0.5).numpy()
    out["curr_gripper"] = grip.astype(np.float32)
    gt = np.zeros((batch, 4, 4), dtype=np.float64)
    for b in range(batch):
        gt[b, :3, :3] = _random_rotation(gen, math.pi / 3)
        t = torch.randn(3, generator=gen, dtype=torch.float64).numpy()
        gt[b, :3, 3] = t / np.linalg.norm(t) * 0.3 * float(torch.rand(1, generator=gen))
        gt[b, 3, 3] = 1.0
    out["gt_matrix"] = gt.astype(np.float32)
    out["trajectory_mask"] = np.zeros((batch, length), dtype=bool)
    return out
