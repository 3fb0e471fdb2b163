"""Rotation conversions at the policy's interface (policy doc 3.2 and 10).

Quaternions here are wxyz (real part first) unless a function says
otherwise; the model reorders xyzw <-> wxyz at its boundary.

- normalise_quat: q / max(|q|, 1e-10)
- quaternion_to_matrix: PyTorch3D's rule, two_s = 2 / |q|^2
- matrix_to_ortho6d: first two columns, col0 then col1, (..., 6)
- ortho6d_to_matrix: Gram-Schmidt with cross products, norm floor 1e-8,
  R = [a b z] as columns
- matrix_to_quaternion: PyTorch3D's best-conditioned candidate (argmax of
  q_abs, first on ties), candidates divided by 2*max(q_abs, 0.1); no sign
  standardisation.

Float32 torch ops in the reference's order, so results are bit-exact.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def normalise_quat(q: torch.Tensor) -> torch.Tensor:
    return q / torch.clamp(q.square().sum(dim=-1).sqrt().unsqueeze(-1), min=1e-10)


def quaternion_to_matrix(q: torch.Tensor) -> torch.Tensor:
    r, i, j, k = torch.unbind(q, -1)
    two_s = 2.0 / (q * q).sum(-1)
    o = torch.stack((
        1 - two_s * (j * j + k * k), two_s * (i * j - k * r), two_s * (i * k + j * r),
        two_s * (i * j + k * r), 1 - two_s * (i * i + k * k), two_s * (j * k - i * r),
        two_s * (i * k - j * r), two_s * (j * k + i * r), 1 - two_s * (i * i + j * j),
    ), -1)
    return o.reshape(q.shape[:-1] + (3, 3))


def matrix_to_ortho6d(m: torch.Tensor) -> torch.Tensor:
    """(N, 3, 3) -> (N, 6): column 0 then column 1."""
    return m[:, :, :2].permute(0, 2, 1).flatten(-2)


def _normalize_vector(v: torch.Tensor) -> torch.Tensor:
    batch = v.shape[0]
    mag = torch.sqrt(v.pow(2).sum(1))
    mag = torch.max(mag, torch.tensor([1e-8], dtype=torch.float32, device=v.device))
    return v / mag.view(batch, 1).expand(batch, v.shape[1])


def _cross(u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    batch = u.shape[0]
    i = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    j = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    k = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    return torch.cat((i.view(batch, 1), j.view(batch, 1), k.view(batch, 1)), 1)


def ortho6d_to_matrix(o6: torch.Tensor) -> torch.Tensor:
    """(N, 6) -> (N, 3, 3)."""
    a = _normalize_vector(o6[:, 0:3])
    z = _normalize_vector(_cross(a, o6[:, 3:6]))
    b = _cross(z, a)
    return torch.cat((a.view(-1, 3, 1), b.view(-1, 3, 1), z.view(-1, 3, 1)), 2)


def _sqrt_positive_part(x: torch.Tensor) -> torch.Tensor:
    ret = torch.zeros_like(x)
    pos = x > 0
    ret[pos] = torch.sqrt(x[pos])
    return ret


def matrix_to_quaternion(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 4) wxyz."""
    batch_dim = m.shape[:-2]
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = torch.unbind(
        m.reshape(batch_dim + (9,)), dim=-1)
    q_abs = _sqrt_positive_part(torch.stack([
        1.0 + m00 + m11 + m22, 1.0 + m00 - m11 - m22,
        1.0 - m00 + m11 - m22, 1.0 - m00 - m11 + m22], dim=-1))
    by_rijk = torch.stack([
        torch.stack([q_abs[..., 0] ** 2, m21 - m12, m02 - m20, m10 - m01], dim=-1),
        torch.stack([m21 - m12, q_abs[..., 1] ** 2, m10 + m01, m02 + m20], dim=-1),
        torch.stack([m02 - m20, m10 + m01, q_abs[..., 2] ** 2, m12 + m21], dim=-1),
        torch.stack([m10 - m01, m20 + m02, m21 + m12, q_abs[..., 3] ** 2], dim=-1),
    ], dim=-2)
    floor = torch.tensor(0.1).to(dtype=q_abs.dtype, device=q_abs.device)
    candidates = by_rijk / (2.0 * q_abs[..., None].max(floor))
    pick = F.one_hot(q_abs.argmax(dim=-1), num_classes=4) > 0.5
    return candidates[pick, :].reshape(batch_dim + (4,))


def xyzw_to_wxyz(q: torch.Tensor) -> torch.Tensor:
    return q[..., (3, 0, 1, 2)]


def wxyz_to_xyzw(q: torch.Tensor) -> torch.Tensor:
    return q[..., (1, 2, 3, 0)]
