"""Why a policy does not place: the transformation token and the place labels.

Three questions the held-out errors alone do not answer (docs/training.md,
"Session 4"):

- `place_fit`: how the pre-place label follows from T_obj and the grasp in
  the data (it is T_obj about the origin applied to the grasp, exactly; the
  centroid convention's translation alone is off by the grasp's distance
  from the centroid turned by R).
- `token_jacobian`: what the transformation token can carry. The official
  token (doc §7.5, exporter/i2a_reference/encoder.py) passes each of the 12
  scalars [R row-major, t] through the same Linear(1, F) -> ReLU ->
  Linear(F, F) and sums the 12 results with one weight each
  (transform_len_agg). Where the ReLUs do not switch, that sum moves along
  the same F-vector for every scalar: t_x and t_y arrive as one number.
  `collinearity` measures it as |cos| between the token's derivatives with
  respect to t_x and t_y (1 = indistinguishable).
- `token_response`: how far the policy's prediction moves when T_obj's
  translation is scaled (0 = the token's translation is not used), its
  spread over sampler seeds, and its shrink toward the data's mean.
"""

from __future__ import annotations

from typing import Dict, Sequence

import numpy as np
import torch
import torch.nn.functional as F

from i2a_reference.config import VECTOR_TOKEN_TRANSLATION_SCALE, PolicyConfig
from i2a_reference.model import run_policy

from .data import Demonstrations, all_frames

PRE_PLACE, GRASP = 3, 1


def place_fit(demos: Demonstrations) -> Dict[str, float]:
    """Residuals (m, medians) of the pre-place label against T_obj and the grasp."""
    grasp = np.stack([e.action[GRASP, :3] for e in demos.episodes]).astype(np.float64)
    pre = np.stack([e.action[PRE_PLACE, :3] for e in demos.episodes]).astype(np.float64)
    t_origin = np.stack([e.t_obj_origin for e in demos.episodes]).astype(np.float64)
    t_centroid = np.stack([e.t_obj for e in demos.episodes]).astype(np.float64)
    moved = np.einsum("nij,nj->ni", t_origin[:, :3, :3], grasp) + t_origin[:, :3, 3]
    by_origin = np.linalg.norm((moved - pre)[:, :2], axis=1)
    by_translation = np.linalg.norm((grasp + t_centroid[:, :3, 3] - pre)[:, :2], axis=1)
    return {"episodes": len(demos.episodes),
            "move_xy_m_median": float(np.median(np.linalg.norm((pre - grasp)[:, :2], axis=1))),
            "origin_T_times_grasp_xy_residual_m_median": float(np.median(by_origin)),
            "grasp_plus_centroid_t_xy_residual_m_median": float(np.median(by_translation)),
            "translation_m_std": np.std(t_centroid[:, :3, 3], axis=0).tolist(),
            "rotation_entry_std": float(np.mean(np.std(t_centroid[:, :3, :3].reshape(-1, 9), axis=0)))}


def transformation_token(tensors: Dict[str, torch.Tensor], vec: torch.Tensor) -> torch.Tensor:
    """(B, 12) [R row-major, t] -> (B, F): the reference's token, doc §7.5
    (plus the vector encoder's MLP for the imagine2act_vector_token variant)."""
    p = "encoder.transform_scalar_encoder."
    h = F.relu(F.linear(vec.unsqueeze(-1), tensors[p + "0.weight"], tensors[p + "0.bias"]))
    tok = F.linear(h, tensors[p + "2.weight"], tensors[p + "2.bias"])           # (B, 12, F)
    agg_w, agg_b = tensors["encoder.transform_len_agg.weight"], tensors["encoder.transform_len_agg.bias"]
    token = torch.einsum("i,bif->bf", agg_w[0], tok) + agg_b[0]
    v = "encoder.transform_vector_encoder."
    if v + "0.weight" in tensors:   # the vector-token variant: + its MLP of all 12 numbers
        scale = torch.ones(12, dtype=vec.dtype)
        scale[9:] = VECTOR_TOKEN_TRANSLATION_SCALE
        hidden = F.relu(F.linear(vec * scale, tensors[v + "0.weight"], tensors[v + "0.bias"]))
        token = token + F.linear(hidden, tensors[v + "2.weight"], tensors[v + "2.bias"])
    return token


def token_jacobian(tensors: Dict[str, torch.Tensor], matrices: np.ndarray) -> np.ndarray:
    """(N, F, 12): d token / d [R row-major, t] at each T_obj (N, 4, 4)."""
    m = torch.as_tensor(np.asarray(matrices), dtype=torch.float32)
    vec = torch.cat([m[:, :3, :3].reshape(-1, 9), m[:, :3, 3]], 1)
    sd = {k: v.detach().float() for k, v in tensors.items()}
    rows = []
    for v in vec:
        j = torch.autograd.functional.jacobian(lambda x: transformation_token(sd, x.unsqueeze(0))[0], v)
        rows.append(j.numpy())
    return np.stack(rows)


def collinearity(jac: np.ndarray) -> Dict[str, float]:
    """|cos| between the token's derivatives along t_x and t_y, and their norms."""
    dx, dy = jac[:, :, 9], jac[:, :, 10]
    nx, ny = np.linalg.norm(dx, axis=1), np.linalg.norm(dy, axis=1)
    ok = (nx > 0) & (ny > 0)
    cos = np.abs(np.sum(dx * dy, axis=1)[ok] / (nx[ok] * ny[ok]))
    return {"abs_cos_tx_ty_median": float(np.median(cos)) if cos.size else float("nan"),
            "d_token_d_tx_norm_median": float(np.median(nx)),
            "d_token_d_ty_norm_median": float(np.median(ny)),
            "d_token_d_r00_norm_median": float(np.median(np.linalg.norm(jac[:, :, 0], axis=1)))}


def _predict(tensors, cfg: PolicyConfig, frames, sel, gt_matrix, seed: int) -> np.ndarray:
    """gt_matrix: centroid convention (possibly with its translation moved).
    The goal-anchor variant reads T_obj about the world origin: it gets the
    frames' origin-convention matrix moved by the same translation (a change
    of t is the same displacement in both conventions)."""
    if cfg.goal_anchor:
        gt_matrix = frames["gt_matrix_origin"][sel] + (gt_matrix - frames["gt_matrix"][sel])
    inputs = {"rgb_obs": frames["rgb"][sel], "pcd_obs": frames["pcd"][sel],
              "curr_gripper": frames["history"][sel],
              "trajectory_mask": torch.zeros((len(sel), 1), dtype=torch.bool),
              "gt_matrix": gt_matrix}
    if cfg.use_instruction:
        inputs["instruction"] = frames["instruction"][sel]
    out, _ = run_policy({k: v.detach() for k, v in tensors.items()}, cfg, inputs, seed=seed)
    return out[:, -1].astype(np.float64)


def token_response(tensors, cfg: PolicyConfig, demos: Demonstrations, mean_target: np.ndarray,
                   keyframe: int = PRE_PLACE, factors: Sequence[float] = (0.0, 2.0),
                   seed: int = 0) -> Dict:
    """The policy at `keyframe` (teacher-forced) with T_obj's translation scaled.

    response: least-squares 2x2 map from the change an exact use of t would
    make (factor - 1) * t_xy to the change of the predicted xy (identity =
    fully used, 0 = ignored). gain: the predicted move from the history's last
    state projected on the true move (1 = full length). shrink_to_mean: the
    prediction's offset from `mean_target` projected on the target's (1 = no
    regression to the mean)."""
    frames = all_frames(demos, cfg.nhist)
    kidx = np.concatenate([np.arange(e.action.shape[0]) for e in demos.episodes])
    sel = np.where(kidx == keyframe)[0]
    gt = frames["gt_matrix"][sel].clone()
    target = frames["target"][sel][:, -1].numpy().astype(np.float64)
    last = frames["history"][sel][:, -1, :3].numpy().astype(np.float64)
    base = _predict(tensors, cfg, frames, sel, gt, seed)
    other = _predict(tensors, cfg, frames, sel, gt, seed + 1)
    true_move, pred_move = (target[:, :3] - last)[:, :2], (base[:, :3] - last)[:, :2]
    d_true, d_pred = (target[:, :2] - mean_target[:2]), (base[:, :2] - mean_target[:2])
    res = {"keyframe": keyframe, "samples": int(sel.size),
           "position_error_m_median": float(np.median(np.linalg.norm(base[:, :3] - target[:, :3], axis=1))),
           "seed_spread_m_median": float(np.median(np.linalg.norm(base[:, :3] - other[:, :3], axis=1))),
           "gain_median": float(np.median(np.sum(pred_move * true_move, 1) / np.sum(true_move ** 2, 1))),
           "shrink_to_mean": float(np.sum(d_pred * d_true) / np.sum(d_true * d_true)),
           "translation_scaled": {}}
    t = gt[:, :3, 3].numpy().astype(np.float64)
    for f in factors:
        g = gt.clone()
        g[:, :3, 3] *= float(f)
        moved = _predict(tensors, cfg, frames, sel, g, seed)
        exact = (float(f) - 1.0) * t[:, :2]
        m, _, _, _ = np.linalg.lstsq(exact, moved[:, :2] - base[:, :2], rcond=None)
        res["translation_scaled"][str(f)] = {
            "response": m.T.tolist(),
            "moved_m_median": float(np.median(np.linalg.norm(moved[:, :2] - base[:, :2], axis=1))),
            "exact_use_would_move_m_median": float(np.median(np.linalg.norm(exact, axis=1)))}
    return res
