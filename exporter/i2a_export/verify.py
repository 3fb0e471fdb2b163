"""--verify: the exported file computes what the checkpoint computes.

Runs the project's PyTorch reference (exporter/i2a_reference) twice on the
same seeded random inputs and the same noise: once on the raw checkpoint
(BatchNorm separate) with the config inferred from it, once on the tensors
read back from the policy file with the config rebuilt from the file's
metadata. Optionally (--i2a BINARY) the C++ runtime runs the policy file on
those inputs and noise (`i2a infer --policy F --inputs D --noise D --out D
--dump`) and is compared with the reference on the file.

Pass criteria (the runtime golden-test bounds of the project): every
encoder intermediate within 1e-4 relative (max |err| / max |ref|),
steps_eps within 1e-4 relative at every step, the same set of FPS points,
final xyz within 1e-4 m, rotation within 1e-3 rad, openness within 1e-4.

FPS: two runs whose features differ in the last bits (folded BatchNorm,
other kernels) can meet a near-tie of distances and pick the same points in
another order. The head attends over the FPS tokens without any order
(attention is permutation-invariant over keys and the output reads only the
trajectory rows), so the order does not change the result; the sampled
features and codes are then compared in index order.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
import torch

from i2a_reference.config import PolicyConfig
from i2a_reference.model import run_policy
from i2a_reference.random_policy import random_inputs

from .errors import ExportError
from .metadata import config_from_metadata
from .policy_file import read_policy

REL_TOL = 1e-4
XYZ_TOL_M = 1e-4
ROT_TOL_RAD = 1e-3
OPEN_TOL = 1e-4
NOISE_KEYS = ("noise_init", "noise_pos_steps", "noise_rot_steps")
ENCODER_KEYS = ("rgb_normalized", "backbone_res1_cam0", "backbone_res2_cam0", "backbone_res3_cam0",
                "backbone_res4_cam0", "backbone_res5_cam0", "fpn_res3", "context_feats_pre_vl",
                "instr_feats", "curr_gripper_internal", "gripper_feats", "context_feats", "context",
                "adaln_gripper_feats", "fps_feats", "fps_pos")


def _rel(a: np.ndarray, b: np.ndarray) -> Tuple[float, float]:
    a64, b64 = np.asarray(a, np.float64), np.asarray(b, np.float64)
    err = float(np.max(np.abs(a64 - b64))) if b64.size else 0.0
    scale = float(np.max(np.abs(b64))) if b64.size else 0.0
    return err, (err / scale if scale else err)


def _quat_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    q1 = q1 / np.linalg.norm(q1, axis=-1, keepdims=True)
    q2 = q2 / np.linalg.norm(q2, axis=-1, keepdims=True)
    dot = np.clip(np.abs(np.sum(q1.astype(np.float64) * q2, axis=-1)), 0.0, 1.0)
    return float(np.max(2.0 * np.arccos(dot)))


def compare_runs(got: Dict[str, np.ndarray], ref: Dict[str, np.ndarray]) -> Tuple[List[tuple], List[str]]:
    """Rows (name, max|err|, rel, ok) over the keys both have, and failures."""
    rows, failures = [], []
    got = dict(got)
    ref = dict(ref)
    if "fps_indices" in got and "fps_indices" in ref:
        gi, ri = got["fps_indices"], ref["fps_indices"]
        same_set = gi.shape == ri.shape and np.array_equal(np.sort(gi, axis=1), np.sort(ri, axis=1))
        moved = int(np.sum(gi != ri)) if gi.shape == ri.shape else -1
        label = ("fps_indices (identical)" if moved == 0 else
                 f"fps_indices (same set, {moved} in other order)" if same_set else "fps_indices (other points)")
        rows.append((label, float(moved), float("nan"), same_set))
        if not same_set:
            failures.append("FPS picked other points")
        elif moved:
            for d in (got, ref):   # compare sampled tokens in index order
                order = np.argsort(d["fps_indices"], axis=1, kind="stable")
                if "fps_feats" in d:
                    d["fps_feats"] = np.stack([d["fps_feats"][order[b], b] for b in range(order.shape[0])], 1)
                if "fps_pos" in d:
                    d["fps_pos"] = np.stack([d["fps_pos"][b, order[b]] for b in range(order.shape[0])], 0)
    for name in ENCODER_KEYS:
        if name in got and name in ref:
            err, rel = _rel(got[name], ref[name])
            ok = rel <= REL_TOL
            rows.append((name, err, rel, ok))
            if not ok:
                failures.append(f"{name} rel {rel:.2e} > {REL_TOL:g}")
    if "steps_eps" in got and "steps_eps" in ref:
        worst, worst_k = 0.0, 0
        for k in range(min(len(got["steps_eps"]), len(ref["steps_eps"]))):
            _, rel = _rel(got["steps_eps"][k], ref["steps_eps"][k])
            if rel >= worst:
                worst, worst_k = rel, k
        ok = worst <= REL_TOL
        rows.append((f"steps_eps (worst step {worst_k})", float("nan"), worst, ok))
        if not ok:
            failures.append(f"steps_eps rel {worst:.2e} > {REL_TOL:g} at step {worst_k}")
    if "output_trajectory" in got and "output_trajectory" in ref:
        g, r = got["output_trajectory"], ref["output_trajectory"]
        xyz = float(np.max(np.abs(g[..., :3].astype(np.float64) - r[..., :3])))
        rot = _quat_angle(g[..., 3:7], r[..., 3:7])
        opn = float(np.max(np.abs(g[..., 7].astype(np.float64) - r[..., 7])))
        for name, v, tol in (("output xyz [m]", xyz, XYZ_TOL_M), ("output rotation [rad]", rot, ROT_TOL_RAD),
                             ("output openness", opn, OPEN_TOL)):
            rows.append((name, v, float("nan"), v <= tol))
            if v > tol:
                failures.append(f"{name} {v:.2e} > {tol:g}")
    return rows, failures


def format_rows(title: str, rows) -> str:
    lines = [title, f"  {'tensor':42s} {'max|err|':>10s} {'rel':>10s}  ok"]
    for name, err, rel, ok in rows:
        lines.append(f"  {name:42s} {err:10.3e} {rel:10.3e}  {'yes' if ok else 'NO'}")
    return "\n".join(lines)


def _runtime_run(i2a: str, policy: str, inputs: Dict[str, np.ndarray], noise: Dict[str, np.ndarray],
                 work: str) -> Dict[str, np.ndarray]:
    ind, nd, od = (os.path.join(work, n) for n in ("inputs", "noise", "out"))
    for d in (ind, nd, od):
        os.makedirs(d, exist_ok=True)
    for k, v in inputs.items():
        np.save(os.path.join(ind, k + ".npy"), v)
    for k, v in noise.items():
        np.save(os.path.join(nd, k + ".npy"), v)
    cmd = [i2a, "infer", "--policy", policy, "--inputs", ind, "--noise", nd, "--out", od, "--dump"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        msg = (proc.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise ExportError(f"runtime '{i2a} infer' failed (exit {proc.returncode}): {msg}")
    out = {}
    for f in sorted(os.listdir(od)):
        if f.endswith(".npy"):
            out[f[:-4]] = np.load(os.path.join(od, f), allow_pickle=False)
    if "output_trajectory" not in out:
        raise ExportError(f"runtime '{i2a} infer' wrote no output_trajectory.npy")
    return out


def verify_export(sd, cfg: PolicyConfig, policy_path: str, seed: int = 0, batch: int = 1,
                  length: int = 1, i2a: Optional[str] = None,
                  log: Callable[[str], None] = print) -> List[str]:
    """Returns the list of failed criteria (empty: verified)."""
    meta, file_tensors = read_policy(policy_path)
    fcfg = config_from_metadata(meta)
    inputs = random_inputs(fcfg, torch.Generator().manual_seed(seed), batch, length)
    if not fcfg.use_instruction:
        inputs.pop("instruction")
    if not fcfg.transformation_token:
        inputs.pop("gt_matrix")
    _, rec_ckpt = run_policy(sd, cfg, inputs, seed=seed + 1, record=True)
    noise = {k: rec_ckpt[k] for k in NOISE_KEYS}
    tensors = {k: np.array(v) for k, v in file_tensors.items()}
    _, rec_file = run_policy(tensors, fcfg, inputs, noise=noise, record=True)
    rows, failures = compare_runs(rec_file, rec_ckpt)
    log(format_rows(f"verify: reference on the policy file vs on the checkpoint "
                    f"(seed {seed}, B={batch}, L={length}, {fcfg.inference_steps} steps)", rows))
    if i2a:
        with tempfile.TemporaryDirectory(prefix="i2a-verify-") as work:
            got = _runtime_run(i2a, policy_path, inputs, noise, work)
        rrows, rfail = compare_runs(got, rec_file)
        log(format_rows("verify: C++ runtime vs reference on the policy file", rrows))
        failures += [f"runtime: {f}" for f in rfail]
    return failures
