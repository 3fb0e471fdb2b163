"""One DDPM denoising step (diffusers DDPMScheduler.step, epsilon, fixed_small).

All arithmetic is float32 on 0-dim tensors, in the reference's order:
  abar_t = alphas_cumprod[t]; abar_prev = alphas_cumprod[prev] (1 if prev < 0)
  alpha_t = abar_t / abar_prev; beta_t = 1 - alpha_t   (recomputed, not the table)
  x0 = (x - sqrt(1 - abar_t) * eps) / sqrt(abar_t), clipped to [-r, r]
  mean = sqrt(abar_prev) * beta_t / (1 - abar_t) * x0
       + sqrt(alpha_t) * (1 - abar_prev) / (1 - abar_t) * x
  x_prev = mean + sqrt(max((1 - abar_prev) / (1 - abar_t) * beta_t, 1e-20)) * z
           for t > 0; no noise at t = 0.
"""

from __future__ import annotations

from typing import Optional, Tuple

import torch

_ONE = torch.tensor(1.0)


def ddpm_step(eps: torch.Tensor, t: int, prev_t: int, x: torch.Tensor,
              alphas_cumprod: torch.Tensor, noise: Optional[torch.Tensor],
              clip_sample: bool = True, clip_range: float = 1.0
              ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Returns (x_prev, x0). `noise` is z for t > 0 and ignored at t = 0."""
    abar_t = alphas_cumprod[t]
    abar_prev = alphas_cumprod[prev_t] if prev_t >= 0 else _ONE
    beta_prod_t = 1 - abar_t
    beta_prod_prev = 1 - abar_prev
    alpha_t = abar_t / abar_prev
    beta_t = 1 - alpha_t
    x0 = (x - beta_prod_t ** 0.5 * eps) / abar_t ** 0.5
    if clip_sample:
        x0 = x0.clamp(-clip_range, clip_range)
    x0_coeff = (abar_prev ** 0.5 * beta_t) / beta_prod_t
    x_coeff = alpha_t ** 0.5 * beta_prod_prev / beta_prod_t
    prev = x0_coeff * x0 + x_coeff * x
    if t > 0:
        if noise is None:
            raise ValueError(f"ddpm_step: noise required at t={t}")
        var_beta = 1 - abar_t / abar_prev
        variance = torch.clamp((1 - abar_prev) / (1 - abar_t) * var_beta, min=1e-20)
        prev = prev + (variance ** 0.5) * noise
    return prev, x0
