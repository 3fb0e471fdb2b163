"""Shared helpers of the Python tests: locations, tolerances, reports.

The official golden data lives in ../shared (env I2A_SHARED_DIR, set by
ctest; falls back to <repo>/../shared). A fresh clone has none: tests that
need it skip with a message saying so.
"""

from __future__ import annotations

import os
import sys
import unittest

import numpy as np
import torch

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
EXPORTER = os.path.join(REPO, "exporter")
TINY = os.path.join(REPO, "fixtures", "tiny")
if EXPORTER not in sys.path:
    sys.path.insert(0, EXPORTER)

torch.set_num_threads(1)


def shared_dir() -> str:
    env = os.environ.get("I2A_SHARED_DIR")
    return env if env else os.path.join(REPO, "..", "shared")


def official_small() -> str:
    return os.path.join(shared_dir(), "fixtures", "official", "small")


def require_official_small(test: unittest.TestCase = None) -> str:
    d = official_small()
    if not os.path.isfile(os.path.join(d, "checkpoint.pth")):
        msg = (f"official golden data not found at {d} (set I2A_SHARED_DIR to the shared "
               f"folder; a fresh clone has none)")
        raise unittest.SkipTest(msg)
    return d


def rel_error(got: np.ndarray, ref: np.ndarray) -> float:
    """max |got - ref| / max |ref| (0 when both are all zero)."""
    got = np.asarray(got, dtype=np.float64)
    ref = np.asarray(ref, dtype=np.float64)
    err = float(np.max(np.abs(got - ref))) if ref.size else 0.0
    scale = float(np.max(np.abs(ref))) if ref.size else 0.0
    if scale == 0.0:
        return err
    return err / scale


def report(title: str, rows) -> str:
    """rows: (name, max_abs_err, max_abs_ref, rel, bit_exact)."""
    lines = [title, f"  {'tensor':34s} {'max|err|':>10s} {'max|ref|':>10s} {'rel':>10s}  bits"]
    for name, err, ref, rel, exact in rows:
        lines.append(f"  {name:34s} {err:10.3e} {ref:10.3e} {rel:10.3e}  "
                     f"{'exact' if exact else 'differ'}")
    return "\n".join(lines)


def compare_row(name: str, got: np.ndarray, ref: np.ndarray):
    got = np.asarray(got)
    ref = np.asarray(ref)
    if got.shape != ref.shape:
        raise AssertionError(f"{name}: shape {got.shape} != reference {ref.shape}")
    exact = bool(np.array_equal(got, ref))
    err = float(np.max(np.abs(got.astype(np.float64) - ref))) if ref.size else 0.0
    mx = float(np.max(np.abs(ref.astype(np.float64)))) if ref.size else 0.0
    return name, err, mx, (err / mx if mx else err), exact


def run_export(args):
    """Runs i2a-export in-process: (exit code, stdout, stderr)."""
    import contextlib
    import io
    from i2a_export.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in args])
    torch.set_num_threads(1)
    return rc, out.getvalue(), err.getvalue()


def fixture_export_args(fixture_dir: str):
    """(checkpoint path, i2a-export options) recorded in a fixture manifest."""
    import json
    with open(os.path.join(fixture_dir, "manifest.json")) as f:
        m = json.load(f)
    args = [os.path.join(fixture_dir, a) if a.endswith(".npy") else a for a in m["export_args"]]
    return os.path.normpath(os.path.join(fixture_dir, m["checkpoint"])), args, m


def find_i2a():
    """The C++ `i2a` tool of the build under test, or None."""
    build = os.environ.get("I2A_BUILD_DIR")
    for d in ([build] if build else []) + [os.path.join(REPO, "build", "release")]:
        p = os.path.join(d, "bin", "i2a")
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    return None


def check_policy_tensors(test: unittest.TestCase, sd, cfg, tensors, seed: int = 0) -> dict:
    """Every file tensor against the checkpoint after the documented
    transformations: kept ones bit for bit; folded convs numerically (conv
    with the folded weight and bias == conv then eval BatchNorm, float64, on
    random input) and bit for bit against an independent float64 fold; the
    name list and shapes against policy_layout; schedules against the
    reference tables. Returns counts per kind."""
    import torch.nn.functional as F
    from i2a_reference.layout import bn_prefix_for_conv, checkpoint_layout, policy_layout
    from i2a_reference.schedules import schedules
    test.assertEqual([(n, tuple(a.shape)) for n, a in tensors.items()], policy_layout(cfg))
    gen = torch.Generator().manual_seed(seed)
    counts = {"kept": 0, "folded": 0, "dropped": 0, "schedules": 0, "worst_fold_rel": 0.0}
    for spec in checkpoint_layout(cfg):
        if spec.fate == "keep":
            np.testing.assert_array_equal(tensors[spec.name], sd[spec.name].numpy(), err_msg=spec.name)
            counts["kept"] += 1
        elif spec.fate == "fold":
            bn = bn_prefix_for_conv(spec.name)
            w = sd[spec.name].double()
            g, b = sd[bn + "weight"].double(), sd[bn + "bias"].double()
            mu, var = sd[bn + "running_mean"].double(), sd[bn + "running_var"].double()
            fw = tensors[spec.name]
            fb = tensors[spec.name[:-len("weight")] + "bias"]
            s = g / torch.sqrt(var + 1e-5)
            np.testing.assert_array_equal(fw, (w * s[:, None, None, None]).float().numpy(), err_msg=spec.name)
            np.testing.assert_array_equal(fb, (b - mu * s).float().numpy(), err_msg=spec.name)
            k = w.shape[-1]
            x = torch.randn((2, w.shape[1], 5, 5), generator=gen, dtype=torch.float64)
            ref = F.batch_norm(F.conv2d(x, w, None, 1, k // 2), mu, var, g, b, False, 0.0, 1e-5)
            got = F.conv2d(x, torch.from_numpy(np.array(fw)).double(), torch.from_numpy(np.array(fb)).double(), 1, k // 2)
            rel = float((got - ref).abs().max() / ref.abs().max())
            counts["worst_fold_rel"] = max(counts["worst_fold_rel"], rel)
            test.assertLess(rel, 1e-6, f"{spec.name}: folded conv differs from conv+BN by {rel:.2e}")
            counts["folded"] += 1
        else:
            test.assertNotIn(spec.name, tensors)
            counts["dropped"] += 1
    for name, t in schedules(cfg).items():
        np.testing.assert_array_equal(tensors[name], t.numpy(), err_msg=name)
        counts["schedules"] += 1
    return counts
