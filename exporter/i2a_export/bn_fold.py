"""BatchNorm folding (SPEC section 3.1), computed in float64, rounded once.

conv weight W (out, in, k, k) float32 followed by BatchNorm(gamma, beta,
running_mean, running_var, eps 1e-5) in eval mode equals one conv with
  s  = gamma / sqrt(running_var + eps)
  W' = W * s[:, None, None, None]
  b' = beta - running_mean * s
Returns (W', b') as float32 numpy arrays.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

BN_EPS = 1e-5


def fold_batchnorm(weight, gamma, beta, mean, var, eps: float = BN_EPS) -> Tuple[np.ndarray, np.ndarray]:
    w = np.asarray(weight, dtype=np.float64)
    s = np.asarray(gamma, dtype=np.float64) / np.sqrt(np.asarray(var, dtype=np.float64) + eps)
    folded_w = w * s.reshape((-1,) + (1,) * (w.ndim - 1))
    folded_b = np.asarray(beta, dtype=np.float64) - np.asarray(mean, dtype=np.float64) * s
    return folded_w.astype(np.float32), folded_b.astype(np.float32)
