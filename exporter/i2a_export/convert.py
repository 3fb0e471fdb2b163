"""Checkpoint tensors -> policy-file tensors (SPEC section 3).

Walks the official checkpoint layout in state-dict order: tensors the policy
reads are copied bit for bit (float32, row-major); every backbone conv is
replaced by its BatchNorm-folded weight and a new bias (right after the
weight); everything the policy never reads is dropped; the four noise
schedules go last. The result is checked against layout.policy_layout, the
same list the C++ reader checks files against.

Every float tensor that is used must be finite; a bad one is an error that
names it.
"""

from __future__ import annotations

from typing import List, Mapping, Tuple

import numpy as np

from i2a_reference.config import PolicyConfig
from i2a_reference.layout import bn_prefix_for_conv, checkpoint_layout, policy_layout
from i2a_reference.schedules import schedules

from .bn_fold import fold_batchnorm
from .errors import ExportError


def _numpy(sd: Mapping, name: str) -> np.ndarray:
    a = sd[name].detach().cpu().contiguous().numpy()
    if a.dtype != np.float32:
        raise ExportError(f"tensor '{name}': expected float32, got {a.dtype}")
    return a


def _finite(name: str, a: np.ndarray, what: str = "holds") -> None:
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ExportError(f"tensor '{name}' {what} {int(bad.sum())} non-finite value(s) "
                          f"(first at index {idx}: {a[idx]})")


def policy_tensors(sd: Mapping, cfg: PolicyConfig) -> List[Tuple[str, np.ndarray]]:
    out: List[Tuple[str, np.ndarray]] = []
    for spec in checkpoint_layout(cfg):
        if spec.fate == "keep":
            a = _numpy(sd, spec.name)
            _finite(spec.name, a)
            out.append((spec.name, a))
        elif spec.fate == "fold":
            bn = bn_prefix_for_conv(spec.name)
            parts = {}
            for n in ("weight", "bias", "running_mean", "running_var"):
                parts[n] = _numpy(sd, bn + n)
                _finite(bn + n, parts[n])
            if (parts["running_var"] < 0).any():
                raise ExportError(f"tensor '{bn}running_var' has negative variances")
            w = _numpy(sd, spec.name)
            _finite(spec.name, w)
            fw, fb = fold_batchnorm(w, parts["weight"], parts["bias"], parts["running_mean"],
                                    parts["running_var"])
            _finite(spec.name, fw, "folded with its BatchNorm gives")
            bias_name = spec.name[: -len("weight")] + "bias"
            _finite(bias_name, fb, "(folded BatchNorm bias) has")
            out.append((spec.name, fw))
            out.append((bias_name, fb))
    for name, t in schedules(cfg).items():
        out.append((name, t.numpy().astype(np.float32)))

    expected = policy_layout(cfg)
    got = [(n, tuple(a.shape)) for n, a in out]
    if got != expected:  # an internal inconsistency, never a user error
        raise AssertionError("policy tensors do not follow policy_layout")
    return out
