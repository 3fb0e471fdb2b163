"""Encoder stages of the policy (policy doc sections 3, 4 and 7).

`convert_inputs` normalises positions into the workspace and quaternions
into 6D; `encode` runs the visual encoder, the instruction projection, the
vision-language attention, the gripper-history encoder, FPS and the
transformation token, and returns the `Fixed` inputs every head call reads.
Shapes: B batch, ncam cameras, N = ncam*h*w context tokens, K FPS tokens,
M = nhist (+1 with the transformation token). Positions in the normalised
workspace ([-1, 1] inside the bounds).
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import torch
import torch.nn.functional as F

from .attention import cross_attention_module, linear, parallel_attention
from .backbone import fpn_res3, resnet_features
from .config import CLIP_MEAN, CLIP_STD, VECTOR_TOKEN_TRANSLATION_SCALE, PolicyConfig
from .fps import farthest_point_sampling
from .position_encodings import rotary_3d
from .rotations import matrix_to_ortho6d, normalise_quat, quaternion_to_matrix

Recorder = Callable[[str, torch.Tensor], None]


class Fixed(NamedTuple):
    context_feats: torch.Tensor          # (B, N, F)
    context: torch.Tensor                # (B, N, 3)
    instr_feats: Optional[torch.Tensor]  # (B, 53, F) or None without instruction
    adaln_gripper_feats: torch.Tensor    # (B, M, F)
    fps_feats: torch.Tensor              # (K, B, F)
    fps_pos: torch.Tensor                # (B, K, F, 2)
    goal_anchor_xyz: Optional[torch.Tensor] = None  # (B, nhist, 3), the goal-anchor variant only


def normalize_pos(pos: torch.Tensor, bounds: torch.Tensor) -> torch.Tensor:
    lo, hi = bounds[0].float(), bounds[1].float()
    return (pos - lo) / (hi - lo) * 2.0 - 1.0


def unnormalize_pos(pos: torch.Tensor, bounds: torch.Tensor) -> torch.Tensor:
    lo, hi = bounds[0].float(), bounds[1].float()
    return (pos + 1.0) / 2.0 * (hi - lo) + lo


def convert_inputs(pcd_obs, curr_gripper, cfg: PolicyConfig, bounds: torch.Tensor):
    """pcd (B,ncam,3,H,W) world -> normalised; gripper (B,nhist,8) -> (B,nhist,9)."""
    gripper = curr_gripper[..., :7]
    if cfg.relative:
        # The reference shifts inputs to the last gripper position (and does
        # not shift the output back).
        center = gripper[:, -1, :3]
        bs = center.shape[0]
        pcd_obs = pcd_obs - center.view(bs, 1, 3, 1, 1)
        gripper = gripper.clone()
        gripper[..., :3] = gripper[..., :3] - center.view(bs, 1, 3)
    pcd = pcd_obs.clone()
    gripper = gripper.clone()
    # Same permutes as the reference: they fix the memory layout the
    # bilinear resize later sees, and with it the bits.
    pcd = torch.permute(normalize_pos(torch.permute(pcd, [0, 1, 3, 4, 2]), bounds), [0, 1, 4, 2, 3])
    gripper[..., :3] = normalize_pos(gripper[..., :3], bounds)
    gripper[..., 3:7] = normalise_quat(gripper[..., 3:7])
    if cfg.quaternion_order == "xyzw":
        gripper[..., 3:7] = gripper[..., (6, 3, 4, 5)]
    rot = quaternion_to_matrix(gripper[..., 3:7])
    b, n = rot.shape[:2]
    rot6d = matrix_to_ortho6d(rot.reshape(b * n, 3, 3)).reshape(b, n, 6)
    return pcd, torch.cat([gripper[..., :3], rot6d], dim=-1)


def goal_anchor_xyz(cfg: PolicyConfig, gripper, gt_matrix) -> torch.Tensor:
    """This project's goal anchors (config.ARCH_IMAGINE2ACT_GOAL_ANCHOR):
    anchor i = T_obj applied to history position i, with T_obj about the
    world origin (this variant's gt_matrix convention): h = the normalised
    history xyz un-normalised, a = ((R0 h0 + R1 h1) + R2 h2) + t column by
    column in float32, normalised again. (B, nhist, 3)."""
    bounds = torch.as_tensor(cfg.workspace_bounds)
    h = unnormalize_pos(gripper[..., :3], bounds)                    # (B, nhist, 3) metres
    r = gt_matrix[:, :3, :3].to(torch.float32)
    t = gt_matrix[:, :3, 3].to(torch.float32)
    moved = (r[:, None, :, 0] * h[..., 0:1] + r[:, None, :, 1] * h[..., 1:2]) + r[:, None, :, 2] * h[..., 2:3]
    return normalize_pos(moved + t[:, None, :], bounds)


def _rearrange_cams(x: torch.Tensor, ncam: int) -> torch.Tensor:
    """'(b ncam) c h w -> b (ncam h w) c'."""
    bn, c, h, w = x.shape
    return x.reshape(bn // ncam, ncam, c, h, w).permute(0, 1, 3, 4, 2).reshape(bn // ncam, ncam * h * w, c)


def encode(w, cfg: PolicyConfig, rgb_obs, pcd, instruction, gripper, gt_matrix,
           record: Recorder) -> Fixed:
    f, heads, ncam = cfg.embedding_dim, cfg.num_heads, cfg.num_cameras
    bsz = rgb_obs.shape[0]

    # 4.1 CLIP normalisation (torchvision Normalize), all cameras as one batch.
    rgb = rgb_obs.reshape((bsz * ncam,) + tuple(rgb_obs.shape[2:])).clone()
    mean = torch.as_tensor(CLIP_MEAN, dtype=rgb.dtype).view(-1, 1, 1)
    std = torch.as_tensor(CLIP_STD, dtype=rgb.dtype).view(-1, 1, 1)
    rgb.sub_(mean).div_(std)
    record("rgb_normalized", rgb.reshape(rgb_obs.shape))

    # 4.2-4.3 backbone and FPN level res3.
    feats = resnet_features(rgb, w, cfg)
    for i in range(1, 6):
        r = feats[f"res{i}"]
        record(f"backbone_res{i}_cam0", r.reshape((bsz, ncam) + tuple(r.shape[1:]))[:, 0])
    level = fpn_res3(feats, w)
    fh, fw = level.shape[-2:]
    record("fpn_res3", level.reshape((bsz, ncam) + tuple(level.shape[1:])))

    # 4.4-4.5 point images resized to the feature grid; tokens camera-major.
    pcd_m = pcd.reshape((bsz * ncam,) + tuple(pcd.shape[2:]))
    pcd_i = F.interpolate(pcd_m, (fh, fw), mode="bilinear")
    context = _rearrange_cams(pcd_i, ncam)
    context_feats = _rearrange_cams(level, ncam)
    record("context_feats_pre_vl", context_feats)
    record("context", context)

    # 7.1-7.2 instruction and vision-to-language attention.
    instr_feats = None
    if cfg.use_instruction:
        instr_feats = linear(instruction, w, "encoder.instruction_encoder.")
        record("instr_feats", instr_feats)
        for i in range(cfg.vl_attention_layers):
            context_feats = parallel_attention(context_feats, instr_feats, w,
                                               f"encoder.vl_attention.0.layers.{i}.", heads,
                                               apply_ffn=cfg.vl_attention_ffn)
    record("context_feats", context_feats)

    # 7.3 gripper history: learned queries attend to the context.
    queries = w("encoder.curr_gripper_embed.weight").unsqueeze(0).repeat(bsz, 1, 1)
    gripper_pos = rotary_3d(gripper[..., :3], f)
    context_pos = rotary_3d(context, f)
    g = cross_attention_module(queries.permute(1, 0, 2), context_feats.permute(1, 0, 2), w,
                               "encoder.gripper_context_head.", cfg.gripper_context_layers,
                               heads, None, gripper_pos, context_pos)
    gripper_feats = g.permute(1, 0, 2)
    record("gripper_feats", gripper_feats)

    # 7.4 FPS over the feature vectors.
    ctx_seq = context_feats.transpose(0, 1)            # (N, B, F)
    ctx_pos = rotary_3d(context, f)                    # (B, N, F, 2)
    npts = ctx_seq.shape[0]
    k = max(npts // cfg.fps_factor, 1)
    inds = torch.from_numpy(farthest_point_sampling(
        ctx_seq.permute(1, 0, 2).detach().to(torch.float64).numpy(), k, 0))
    record("fps_indices", inds)
    fps_feats = torch.gather(ctx_seq, 0, inds.unsqueeze(-1).expand(-1, -1, f).permute(1, 0, 2))
    fps_pos = torch.gather(ctx_pos, 1, inds.unsqueeze(-1).unsqueeze(-1).expand(-1, -1, f, 2))
    record("fps_feats", fps_feats)
    record("fps_pos", fps_pos)

    # 7.5 transformation token: [R row-major, t] -> 12 tokens -> 1 token.
    adaln_gripper_feats = gripper_feats
    anchors = None
    if cfg.transformation_token:
        vec = torch.cat([gt_matrix[:, :3, :3].reshape(bsz, -1), gt_matrix[:, :3, 3]], dim=-1)
        tok = linear(F.relu(linear(vec.unsqueeze(-1), w, "encoder.transform_scalar_encoder.0.")),
                     w, "encoder.transform_scalar_encoder.2.")
        token = linear(tok.permute(0, 2, 1), w, "encoder.transform_len_agg.").permute(0, 2, 1)
        if cfg.vector_token:
            # This project's variant: all 12 numbers through one MLP, the
            # translation in decimetres, added to the official token.
            scale = torch.ones(12, dtype=vec.dtype)
            scale[9:] = VECTOR_TOKEN_TRANSLATION_SCALE
            hidden = F.relu(linear(vec * scale, w, "encoder.transform_vector_encoder.0."))
            token = token + linear(hidden, w, "encoder.transform_vector_encoder.2.").unsqueeze(1)
        adaln_gripper_feats = torch.cat([gripper_feats, token], dim=1)
        if cfg.goal_anchor:
            anchors = goal_anchor_xyz(cfg, gripper, gt_matrix)
            record("goal_anchor_xyz", anchors)
    record("adaln_gripper_feats", adaln_gripper_feats)
    return Fixed(context_feats, context, instr_feats, adaln_gripper_feats, fps_feats, fps_pos, anchors)
