"""Visual encoder: CLIP ModifiedResNet features and the FPN level 'res3'.

Input images (N, 3, H, W), already CLIP-normalised, N = B * ncam (all
cameras go through the backbone as one batch, like the reference, so the
convolutions see the same shapes). Every conv is bias-free and followed by
BatchNorm (eps 1e-5) in a raw checkpoint; in a policy file the BatchNorm is
folded into a conv with bias. `conv_bn` handles both: a conv that has a
'.bias' tensor is taken as folded. A weights view with `training = True`
runs BatchNorm on batch statistics (training only; never for inference).

Outputs: res1 (w, H/2), res2 (4w, H/4), res3 (8w, H/8), res4 (16w, H/16),
res5 (32w, H/32); fpn_res3 (F, H/8, W/8). Only the FPN blocks feeding
'res3' are evaluated (inner 2, 3, 4 and layer 2): the others are dead.
"""

from __future__ import annotations

from typing import Dict

import torch
import torch.nn.functional as F

from .config import PolicyConfig
from .layout import BACKBONE, FPN, FPN_LEVEL, backbone_blocks, bn_prefix_for_conv

BN_EPS = 1e-5


def conv_bn(x: torch.Tensor, w, conv: str, stride: int = 1, padding: int = 0) -> torch.Tensor:
    weight = w(conv + "weight")
    if w.has(conv + "bias"):
        return F.conv2d(x, weight, w(conv + "bias"), stride, padding)
    y = F.conv2d(x, weight, None, stride, padding)
    bn = bn_prefix_for_conv(conv + "weight")
    # A training view (training/i2a_training) sets `training`: batch
    # statistics and running-statistics updates (momentum 0.1), as the
    # official model.train() does; inference uses the running statistics.
    return F.batch_norm(y, w(bn + "running_mean"), w(bn + "running_var"), w(bn + "weight"),
                        w(bn + "bias"), bool(getattr(w, "training", False)), 0.1, BN_EPS)


def bottleneck(x: torch.Tensor, w, p: str, stride: int, has_downsample: bool) -> torch.Tensor:
    out = F.relu(conv_bn(x, w, p + "conv1."))
    out = F.relu(conv_bn(out, w, p + "conv2.", padding=1))
    if stride > 1:
        out = F.avg_pool2d(out, stride)
    out = conv_bn(out, w, p + "conv3.")
    if has_downsample:
        identity = x
        if stride > 1:
            identity = F.avg_pool2d(identity, stride)
        identity = conv_bn(identity, w, p + "downsample.0.")
    else:
        identity = x
    out += identity
    return F.relu(out)


def resnet_features(x: torch.Tensor, w, cfg: PolicyConfig) -> Dict[str, torch.Tensor]:
    x = F.relu(conv_bn(x, w, BACKBONE + "conv1.", stride=2, padding=1))
    x = F.relu(conv_bn(x, w, BACKBONE + "conv2.", padding=1))
    res1 = F.relu(conv_bn(x, w, BACKBONE + "conv3.", padding=1))
    x = F.avg_pool2d(res1, 2)
    feats = {"res1": res1}
    stage_outputs = []
    current_stage = None
    for p, _, _, stride, down in backbone_blocks(cfg):
        stage = p[len(BACKBONE):].split(".")[0]
        if current_stage is not None and stage != current_stage:
            stage_outputs.append(x)
        current_stage = stage
        x = bottleneck(x, w, p, stride, down)
    stage_outputs.append(x)
    for i, out in enumerate(stage_outputs):
        feats[f"res{i + 2}"] = out
    return feats


def fpn_res3(feats: Dict[str, torch.Tensor], w) -> torch.Tensor:
    """torchvision FeaturePyramidNetwork output of level 'res3' (index 2)."""
    levels = ["res1", "res2", "res3", "res4", "res5"]
    last = F.conv2d(feats["res5"], w(f"{FPN}inner_blocks.4.0.weight"), w(f"{FPN}inner_blocks.4.0.bias"))
    for idx in range(3, FPN_LEVEL - 1, -1):
        lateral = F.conv2d(feats[levels[idx]], w(f"{FPN}inner_blocks.{idx}.0.weight"),
                           w(f"{FPN}inner_blocks.{idx}.0.bias"))
        top_down = F.interpolate(last, size=lateral.shape[-2:], mode="nearest")
        last = lateral + top_down
    return F.conv2d(last, w(f"{FPN}layer_blocks.{FPN_LEVEL}.0.weight"),
                    w(f"{FPN}layer_blocks.{FPN_LEVEL}.0.bias"), padding=1)
