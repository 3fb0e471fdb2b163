"""DDPM noise schedules and timesteps (policy doc section 9).

Both schedulers are diffusers' DDPMScheduler with T train steps:
- position: 'scaled_linear': betas = float32 torch.linspace(sqrt(1e-4),
  sqrt(0.02), T) squared (torch's own linspace: other formulas differ by one
  ulp in about a quarter of the entries);
- rotation: 'squaredcos_cap_v2': beta_i = min(1 - abar((i+1)/T)/abar(i/T),
  0.999) in float64, abar(s) = cos((s + 0.008)/1.008 * pi/2)^2, cast to float32.
alphas_cumprod = torch.cumprod(1 - betas) (float32 in, float64 accumulation
inside torch, float32 out). Inference timesteps use 'leading' spacing:
arange(S) * (T // S), reversed; each step's predecessor is the next entry,
-1 after the last.
"""

from __future__ import annotations

import math
from typing import Dict

import numpy as np
import torch


def betas_for(schedule: str, t: int, beta_start: float, beta_end: float) -> torch.Tensor:
    if schedule == "scaled_linear":
        return torch.linspace(beta_start ** 0.5, beta_end ** 0.5, t, dtype=torch.float32) ** 2
    if schedule == "linear":
        return torch.linspace(beta_start, beta_end, t, dtype=torch.float32)
    if schedule == "squaredcos_cap_v2":
        def abar(s):
            return math.cos((s + 0.008) / 1.008 * math.pi / 2) ** 2
        betas = [min(1 - abar((i + 1) / t) / abar(i / t), 0.999) for i in range(t)]
        return torch.tensor(betas, dtype=torch.float32)
    raise ValueError(f"unknown beta schedule '{schedule}'")


def alphas_cumprod_for(betas: torch.Tensor) -> torch.Tensor:
    return torch.cumprod(1.0 - betas, dim=0)


def inference_timesteps(train_timesteps: int, inference_steps: int) -> np.ndarray:
    ratio = train_timesteps // inference_steps
    return (np.arange(0, inference_steps) * ratio).round()[::-1].copy().astype(np.int64)


def schedules(cfg) -> Dict[str, torch.Tensor]:
    """The four float32 (T,) tables under their policy-file names."""
    t = cfg.train_timesteps
    pb = betas_for(cfg.position_beta_schedule, t, cfg.position_beta_start, cfg.position_beta_end)
    rb = betas_for(cfg.rotation_beta_schedule, t, cfg.rotation_beta_start, cfg.rotation_beta_end)
    return {"diffusion.position.betas": pb,
            "diffusion.position.alphas_cumprod": alphas_cumprod_for(pb),
            "diffusion.rotation.betas": rb,
            "diffusion.rotation.alphas_cumprod": alphas_cumprod_for(rb)}
