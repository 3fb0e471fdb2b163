"""The denoising head: one call per diffusion step (policy doc section 8).

trajectory (B, L, 9) noisy normalised xyz + 6D, timestep (B,) int64,
`Fixed` encoder outputs -> (B, L, 10) = [eps_pos 3, eps_rot 6, openness logit 1].
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from .attention import (cross_attention_module, linear, parallel_attention,
                        self_attention_module)
from .config import PolicyConfig
from .encoder import Fixed
from .position_encodings import rotary_3d, sinusoidal

H = "prediction_head."


def _mlp(x, w, p: str) -> torch.Tensor:
    """Linear ReLU Linear with the reference's Sequential indices (0, 2)."""
    return linear(F.relu(linear(x, w, p + "0.")), w, p + "2.")


def denoising_head(w, cfg: PolicyConfig, trajectory: torch.Tensor, timestep: torch.Tensor,
                   fx: Fixed) -> torch.Tensor:
    f, heads = cfg.embedding_dim, cfg.num_heads
    bsz, length = trajectory.shape[:2]

    # 8.1-8.2 trajectory tokens, language attention, step-index code.
    traj = linear(trajectory, w, H + "traj_encoder.")
    if cfg.goal_anchor:
        # This project's variant: the noisy position's offsets to the goal
        # anchors (normalised units), anchor-major, through one Linear.
        off = (fx.goal_anchor_xyz[:, None, :, :] - trajectory[:, :, None, :3]).reshape(bsz, length, -1)
        traj = traj + linear(off, w, H + "goal_anchor_encoder.")
    tpos = sinusoidal(f, torch.arange(0, length, device=traj.device))[None].repeat(bsz, 1, 1)
    if cfg.use_instruction:
        for i in range(cfg.lang_attention_layers):
            traj = parallel_attention(traj, fx.instr_feats, w,
                                      f"{H}traj_lang_attention.0.layers.{i}.", heads,
                                      apply_ffn=False, seq1_sem_pos=tpos)
    traj = (traj + tpos).permute(1, 0, 2)                         # (L, B, F)
    context_feats = fx.context_feats.permute(1, 0, 2)             # (N, B, F)

    # 8.3 conditioning: denoising step + gripper history (+ token).
    time = linear(F.relu(linear(sinusoidal(f, timestep), w, H + "time_emb.1.")), w, H + "time_emb.3.")
    grip = fx.adaln_gripper_feats.flatten(1)
    time = time + _mlp(grip, w, H + "curr_gripper_emb.")

    # 8.4-8.6 rotary codes, cross-attention to the context, shared self-attention.
    traj_pos = rotary_3d(trajectory[..., :3], f)
    context_pos = rotary_3d(fx.context[..., :3], f)
    traj = cross_attention_module(traj, context_feats, w, H + "cross_attn.", cfg.cross_attn_layers,
                                  heads, time, traj_pos, context_pos)
    feats = torch.cat([traj, fx.fps_feats], 0)
    pos = torch.cat([traj_pos, fx.fps_pos], 1)
    feats = self_attention_module(feats, w, H + "self_attn.", cfg.self_attn_layers, heads, time, pos)

    # 8.7 rotation and position branches.
    rot = self_attention_module(feats, w, H + "rotation_self_attn.", cfg.rotation_self_attn_layers,
                                heads, time, pos)
    rot = linear(rot[:length].permute(1, 0, 2), w, H + "rotation_proj.")
    rotation = _mlp(rot, w, H + "rotation_predictor.")
    posf = self_attention_module(feats, w, H + "position_self_attn.", cfg.position_self_attn_layers,
                                 heads, time, pos)
    posf = linear(posf[:length].permute(1, 0, 2), w, H + "position_proj.")
    position = _mlp(posf, w, H + "position_predictor.")
    openness = _mlp(posf, w, H + "openess_predictor.")
    return torch.cat((position, rotation, openness), -1)
