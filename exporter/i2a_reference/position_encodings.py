"""Position codes of the policy (policy doc sections 5 and 8.1).

rotary_3d(xyz, F): (B, n, 3) positions -> (B, n, F, 2) = (cos, sin) per
feature. Per axis d = F/3 features; frequencies exp(arange(0, d, 2) *
-ln(10000)/d); each frequency repeated twice (interleaved); axes x, y, z
concatenated. embed_rotary applies it: x*cos + rot(x)*sin with rot mapping
each pair (x0, x1) -> (-x1, x0).

sinusoidal(F, s): (n,) steps -> (n, F) = concat(sin, cos) of s * exp(arange(F/2)
* -ln(10000)/(F/2 - 1)).

Operations are the reference's own, in its order, so results are bit-exact.
"""

from __future__ import annotations

import math

import torch


def rotary_3d(xyz: torch.Tensor, feature_dim: int) -> torch.Tensor:
    bsize, npoint, _ = xyz.shape
    x, y, z = xyz[..., 0:1], xyz[..., 1:2], xyz[..., 2:3]
    d = feature_dim // 3
    div_term = torch.exp(torch.arange(0, d, 2, dtype=torch.float, device=xyz.device)
                         * (-math.log(10000.0) / d)).view(1, 1, -1)
    codes = []
    for axis in (x, y, z):
        codes.append((torch.sin(axis * div_term), torch.cos(axis * div_term)))

    def interleave(feat):
        return torch.stack([feat, feat], -1).view(bsize, npoint, -1)

    cos = torch.cat([interleave(c) for _, c in codes], dim=-1)
    sin = torch.cat([interleave(s) for s, _ in codes], dim=-1)
    return torch.stack([cos, sin], dim=-1)


def embed_rotary(x: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor) -> torch.Tensor:
    x2 = torch.stack([-x[..., 1::2], x[..., ::2]], dim=-1).reshape_as(x).contiguous()
    return x * cos + x2 * sin


def sinusoidal(feature_dim: int, steps: torch.Tensor) -> torch.Tensor:
    half = feature_dim // 2
    scale = math.log(10000) / (half - 1)
    freqs = torch.exp(torch.arange(half, device=steps.device) * -scale)
    arg = steps[:, None] * freqs[None, :]
    return torch.cat((arg.sin(), arg.cos()), dim=-1)
