"""Farthest point sampling over feature vectors (policy doc 7.4).

dgl's `farthest_point_sampler` CPU kernel semantics, per batch item:
points (N, D) cast to float64; start at index 0; each iteration computes
the squared Euclidean distance of every point to the last pick, summed
over the D dimensions in order; the first iteration sets the distances,
later ones keep the minimum; the next pick is the first index whose
distance is strictly greater than a running maximum that starts at -1 (so
ties go to the lowest index, NaN is never picked, all-zero gives 0).

Returns (B, n) int64 indices.
"""

from __future__ import annotations

import numpy as np


def farthest_point_sampling(points: np.ndarray, n: int, start: int = 0) -> np.ndarray:
    points = np.asarray(points)
    if points.ndim != 3:
        raise ValueError(f"fps: expected (B, N, D) points, got shape {points.shape}")
    bsz, npts, dim = points.shape
    if not 1 <= n <= npts:
        raise ValueError(f"fps: cannot sample {n} of {npts} points")
    out = np.empty((bsz, n), dtype=np.int64)
    # Vectorised over the batch (training calls this with dozens of items);
    # every element sees the same float64 operations in the same order as
    # the per-item loop, so the picks are identical.
    # (B, D, N) so each dimension's differences are one contiguous vector and
    # the sum runs over dimensions in order, as the C kernel's loop does.
    cols = np.ascontiguousarray(np.transpose(points.astype(np.float64), (0, 2, 1)))
    rows = np.arange(bsz)
    dist = np.zeros((bsz, npts), dtype=np.float64)
    idx = np.full(bsz, start, dtype=np.int64)
    out[:, 0] = idx
    for i in range(n - 1):
        one = np.zeros((bsz, npts), dtype=np.float64)
        for d in range(dim):
            diff = cols[:, d] - cols[rows, d, idx][:, None]
            one += diff * diff
        if i == 0:
            dist = one
        else:
            # Only a strictly smaller distance replaces the kept one
            # (a NaN never does, a NaN kept distance is never replaced).
            dist = np.where(dist > one, one, dist)
        valid = np.where(np.isnan(dist), -np.inf, dist)
        j = np.argmax(valid, axis=1)
        idx = np.where(valid[rows, j] > -1.0, j, 0).astype(np.int64)
        out[:, i + 1] = idx
    return out
