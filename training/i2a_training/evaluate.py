"""Held-out keypose errors with the reference's full sampler (doc §5's metrics).

Every keyframe of every held-out episode is one sample, with the
demonstration's own keyframe history (teacher forcing, as in training and as
the official validation does). The policy runs in eval mode (BatchNorm
running statistics, no dropout) through `run_policy` with its 100-step DDPM
sampler, seeded. Errors per sample: position |p - p*| (m), rotation angle
2 acos |<q, q*>| (rad, sign-symmetric; no gripper symmetry is removed), and
the same modulo the fingers' half turn about the hand's z axis,
openness correct when (prob >= 0.5) == (target > 0.5).
"""

from __future__ import annotations

from typing import Dict

import numpy as np
import torch

from i2a_reference.config import PolicyConfig
from i2a_reference.model import run_policy

from .canonical import rotation_errors
from .data import Demonstrations, all_frames


def _stats(a: np.ndarray) -> Dict[str, float]:
    return {"mean": float(np.mean(a)), "median": float(np.median(a)),
            "p90": float(np.percentile(a, 90)), "max": float(np.max(a))}


def evaluate(tensors: Dict[str, torch.Tensor], cfg: PolicyConfig, demos: Demonstrations,
             seed: int = 0, batch: int = 48) -> Dict:
    frames = all_frames(demos, cfg.nhist)
    n = frames["target"].shape[0]
    sd = {k: v.detach() for k, v in tensors.items()}
    outs = []
    for i, s in enumerate(range(0, n, batch)):
        sl = slice(s, min(s + batch, n))
        b = sl.stop - sl.start
        inputs = {"rgb_obs": frames["rgb"][sl], "pcd_obs": frames["pcd"][sl],
                  "curr_gripper": frames["history"][sl],
                  "trajectory_mask": torch.zeros((b, 1), dtype=torch.bool)}
        if cfg.use_instruction:
            inputs["instruction"] = frames["instruction"][sl]
        if cfg.transformation_token:
            inputs["gt_matrix"] = frames["gt_matrix"][sl]
        out, _ = run_policy(sd, cfg, inputs, seed=seed + i)
        outs.append(out[:, -1])
    pred = np.concatenate(outs)
    tgt = frames["target"][:, -1].numpy().astype(np.float64)
    pos = np.linalg.norm(pred[:, :3] - tgt[:, :3], axis=1)
    qp = pred[:, 3:7] / np.linalg.norm(pred[:, 3:7], axis=1, keepdims=True)
    qt = tgt[:, 3:7] / np.linalg.norm(tgt[:, 3:7], axis=1, keepdims=True)
    rot = 2 * np.arccos(np.clip(np.abs(np.sum(qp * qt, axis=1)), 0.0, 1.0))
    _, rot_half = rotation_errors(qp, qt)
    opn = (pred[:, 7] >= 0.5) == (tgt[:, 7] > 0.5)
    # Keyframe index within its episode (every episode has the same count).
    per_ep = demos.episodes[0].action.shape[0]
    kidx = np.concatenate([np.arange(e.action.shape[0]) for e in demos.episodes])
    per_key = {}
    for k in range(per_ep):
        sel = kidx == k
        if np.any(sel):
            per_key[str(k)] = {"position_m_median": float(np.median(pos[sel])),
                               "rotation_rad_median": float(np.median(rot[sel])),
                               "rotation_modulo_half_turn_rad_median": float(np.median(rot_half[sel])),
                               "openness_accuracy": float(np.mean(opn[sel]))}
    return {"samples": int(n), "episodes": len(demos.episodes), "sampler_steps": cfg.inference_steps,
            "seed": int(seed), "position_m": _stats(pos), "rotation_rad": _stats(rot),
            "position_within_1cm": float(np.mean(pos < 0.01)),
            "position_within_2cm": float(np.mean(pos < 0.02)),
            "rotation_within_10deg": float(np.mean(rot < np.deg2rad(10))),
            "rotation_modulo_half_turn_rad": _stats(rot_half),
            "rotation_modulo_half_turn_within_10deg": float(np.mean(rot_half < np.deg2rad(10))),
            "openness_accuracy": float(np.mean(opn)), "per_keyframe": per_key}
