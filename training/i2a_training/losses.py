"""The official training objective (doc §3-§4): L = L_diff + 2.0 * L_soft.

diffusion_loss: 30 * mean|eps_hat_pos - eps_pos| + 10 * mean|eps_hat_rot -
  eps_rot| + BCEWithLogits(openness logit, openness), plain means over every
  element (doc §4.1).

soft_pose_loss (doc §4.2): one-step x0 estimates of each sample's target
  from the predicted noise (per part with its own alphas_cumprod, sqrt(abar)
  floored at 1e-12, 1 - abar clamped >= 0, not clipped), positions in
  metres; start = edge_mask in {1, 3}, end = edge_mask in {2, 3}, the k-th
  start paired with the k-th end; R_hat = R_e R_s^T, p_hat = p_e - R_hat p_s;
  theta = acos(clamp((sum_ij R_hat_ij R_obj_ij - 1) / 2, -1+1e-6, 1-1e-6)),
  d = |p_hat - p_obj|; L_soft = mean over pairs of
  sigmoid(k (theta - tau_r)) + sigmoid(k (d - tau_t)), k = 10, tau_r = 0.1,
  tau_t = 0.01.

Two rotation modes:
  "intent"   (default, the paper's): the rotations are the 6D
             Gram-Schmidt matrices of the x0 estimates, and the target is
             T_obj about the world origin (t_obj_origin: the world-frame
             motion R_hat, p_hat estimate). An exact object-consistent pair
             (end pose = T_obj * start pose) scores theta = acos(1 - 1e-6)
             (the clamp's floor, 0.0014 rad) and d = 0.
  "official" (the released code): the rotation goes 6D -> matrix ->
             quaternion -> xyzw, and the xyzw quaternion is read by the
             real-part-first conversion (so R_hat has the wrong axis), and
             the target is the policy's gt_matrix as fed (centroid
             convention here).
"""

from __future__ import annotations

from typing import Dict, NamedTuple, Optional

import torch
import torch.nn.functional as F

from i2a_reference.encoder import unnormalize_pos
from i2a_reference.rotations import (matrix_to_quaternion, ortho6d_to_matrix,
                                     quaternion_to_matrix, wxyz_to_xyzw)

POS_WEIGHT, ROT_WEIGHT = 30.0, 10.0
SOFT_WEIGHT, SOFT_K, TAU_R, TAU_T = 2.0, 10.0, 0.1, 0.01
COS_EPS = 1e-6
ROTATION_MODES = ("intent", "official")


class DiffusionTerms(NamedTuple):
    total: torch.Tensor
    position: torch.Tensor
    rotation: torch.Tensor
    openness: torch.Tensor


class SoftTerms(NamedTuple):
    total: torch.Tensor       # mean over pairs of both sigmoids (0-dim)
    theta: torch.Tensor       # (K,) rad
    distance: torch.Tensor    # (K,) m
    pairs: int


def diffusion_loss(pred: torch.Tensor, noise: torch.Tensor, openness: torch.Tensor) -> DiffusionTerms:
    """pred (B, L, 10) head output, noise (B, L, 9), openness (B, L, 1) in {0, 1}."""
    pos = (pred[..., :3] - noise[..., :3]).abs().mean()
    rot = (pred[..., 3:9] - noise[..., 3:9]).abs().mean()
    if openness.numel() > 0:
        opn = F.binary_cross_entropy_with_logits(pred[..., 9:10], openness)
    else:
        opn = torch.zeros((), dtype=pred.dtype)
    return DiffusionTerms(POS_WEIGHT * pos + ROT_WEIGHT * rot + opn, pos, rot, opn)


def add_noise(x0: torch.Tensor, noise: torch.Tensor, t: torch.Tensor, pos_ac: torch.Tensor,
              rot_ac: torch.Tensor) -> torch.Tensor:
    """diffusers add_noise per part: sqrt(abar) x0 + sqrt(1 - abar) eps."""
    def part(x, e, ac):
        a = ac[t].view(-1, *([1] * (x.dim() - 1)))
        return a.sqrt() * x + (1 - a).sqrt() * e
    return torch.cat([part(x0[..., :3], noise[..., :3], pos_ac),
                      part(x0[..., 3:9], noise[..., 3:9], rot_ac)], -1)


def predict_x0(x_t: torch.Tensor, eps: torch.Tensor, t: torch.Tensor, ac: torch.Tensor) -> torch.Tensor:
    a = ac[t].view(-1, *([1] * (x_t.dim() - 1)))
    return (x_t - (1 - a).clamp(min=0).sqrt() * eps) / a.sqrt().clamp(min=1e-12)


def rotation_matrices(rot6d: torch.Tensor, mode: str) -> torch.Tensor:
    """(N, 6) -> (N, 3, 3) as the soft loss sees them in `mode`."""
    m = ortho6d_to_matrix(rot6d)
    if mode == "intent":
        return m
    if mode == "official":
        return quaternion_to_matrix(wxyz_to_xyzw(matrix_to_quaternion(m)))
    raise ValueError(f"soft loss rotation mode: expected one of {ROTATION_MODES}, got '{mode}'")


def pose_deviation(pos_s, rot_s, pos_e, rot_e, target: torch.Tensor):
    """theta (K,), d (K,) of the pairs' relative motion against target (K, 4, 4)."""
    r_hat = rot_e @ rot_s.transpose(-1, -2)
    p_hat = pos_e - (r_hat @ pos_s.unsqueeze(-1)).squeeze(-1)
    cos = ((r_hat * target[:, :3, :3]).sum((-1, -2)) - 1) / 2
    theta = torch.acos(cos.clamp(-1 + COS_EPS, 1 - COS_EPS))
    d = (p_hat - target[:, :3, 3]).norm(dim=-1)
    return theta, d


def soft_pose_loss(x_t: torch.Tensor, pred: torch.Tensor, t: torch.Tensor,
                   pos_ac: torch.Tensor, rot_ac: torch.Tensor, edge_mask: torch.Tensor,
                   gt_matrix: torch.Tensor, t_obj_origin: Optional[torch.Tensor],
                   bounds: torch.Tensor, mode: str = "intent") -> Optional[SoftTerms]:
    """None when the batch has no pair (the official code then adds nothing)."""
    starts = torch.nonzero((edge_mask == 1) | (edge_mask == 3)).flatten()
    ends = torch.nonzero((edge_mask == 2) | (edge_mask == 3)).flatten()
    if starts.numel() != ends.numel():
        raise ValueError(f"soft pose loss: {starts.numel()} chunk starts but {ends.numel()} ends "
                         f"in edge_mask")
    if starts.numel() == 0:
        return None
    last = x_t.shape[1] - 1   # the representative step: the next keypose
    x0_pos = predict_x0(x_t[:, last, :3], pred[:, last, :3], t, pos_ac)
    x0_rot = predict_x0(x_t[:, last, 3:9], pred[:, last, 3:9], t, rot_ac)
    pos = unnormalize_pos(x0_pos, bounds)
    rot = rotation_matrices(x0_rot, mode)
    target = t_obj_origin if mode == "intent" else gt_matrix
    if target is None:
        raise ValueError("soft pose loss (intent): t_obj_origin is required")
    theta, d = pose_deviation(pos[starts], rot[starts], pos[ends], rot[ends], target[starts])
    total = (torch.sigmoid(SOFT_K * (theta - TAU_R)) + torch.sigmoid(SOFT_K * (d - TAU_T))).mean()
    return SoftTerms(total, theta, d, int(starts.numel()))


def schedule_tensors(sched: Dict[str, torch.Tensor]):
    return sched["diffusion.position.alphas_cumprod"], sched["diffusion.rotation.alphas_cumprod"]
