"""Trainable parameters and the training-mode forward pass of the reference.

The reference model (exporter/i2a_reference) is functional: it reads tensors
by state-dict name from a `Weights` view. Training hands it a
`TrainingWeights` view over leaf tensors that require gradients; the view
sets `training` (BatchNorm on batch statistics, running statistics updated
with momentum 0.1, doc §6) and `dropout_p` (0.1 in the ParallelAttention
layers only, doc §6). Tensors no forward pass reads (goal_gripper_embed,
the dead FPN levels, the head language layer's FFN) never receive a
gradient and never change, as in the official training.

There are no CLIP weights here: the ModifiedResNet backbone is trained from
scratch together with the rest (the official code freezes a pretrained
one). Its initialisation follows CLIP's own rule for a ModifiedResNet
(PyTorch conv defaults, BatchNorm weight 1 / bias 0, the last BatchNorm of
every bottleneck zero so each block starts as its shortcut).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import Dict, List

import torch

from i2a_reference.config import PolicyConfig
from i2a_reference.encoder import Fixed, convert_inputs, encode
from i2a_reference.head import denoising_head
from i2a_reference.layout import BACKBONE, FPN, checkpoint_layout
from i2a_reference.weights import Weights

BUFFER_SUFFIXES = ("running_mean", "running_var", "num_batches_tracked")
NO_DECAY = "bias"          # doc §5: the only pattern that matches any name
WEIGHT_DECAY = 5e-4


class TrainingWeights(Weights):
    """A Weights view in training mode (BatchNorm batch statistics, dropout)."""

    def __init__(self, tensors, dropout_p: float = 0.1):
        super().__init__(tensors)
        self.training = True
        self.dropout_p = float(dropout_p)


def is_buffer(name: str) -> bool:
    return name.endswith(BUFFER_SUFFIXES)


def _linear_default(t: torch.Tensor, fan_in: int) -> None:
    # nn.Linear / nn.Conv2d reset_parameters: kaiming_uniform(a=sqrt(5)) for
    # weights = U(+-1/sqrt(fan_in)), biases U(+-1/sqrt(fan_in)).
    bound = 1.0 / math.sqrt(fan_in) if fan_in > 0 else 0.0
    torch.nn.init.uniform_(t, -bound, bound)


def init_state_dict(cfg: PolicyConfig, seed: int) -> "OrderedDict[str, torch.Tensor]":
    """Fresh tensors in the official layout (without CLIP's unused attention
    pool), initialised as doc §5 says, from torch's generator seeded `seed`."""
    torch.manual_seed(seed)
    specs = [s for s in checkpoint_layout(cfg) if ".attnpool." not in s.name]
    shapes = {s.name: s.shape for s in specs}
    sd: "OrderedDict[str, torch.Tensor]" = OrderedDict()
    for s in specs:
        name, shape = s.name, s.shape
        t = torch.empty(shape, dtype=torch.float32)
        if s.kind == "bn_count":
            sd[name] = torch.tensor(0, dtype=torch.int64)
            continue
        if s.kind == "bn_mean":
            t.zero_()
        elif s.kind == "bn_var":
            t.fill_(1.0)
        elif s.fate == "bn" and name.endswith(".weight"):
            # CLIP ModifiedResNet.initialize_parameters: bn3 of a block zero.
            t.fill_(0.0 if name.endswith(".bn3.weight") and ".layer" in name else 1.0)
        elif s.fate == "bn":
            t.zero_()
        elif name.startswith(BACKBONE):
            _linear_default(t, int(math.prod(shape[1:])))
        elif name.startswith(FPN):
            if name.endswith(".weight"):
                torch.nn.init.kaiming_uniform_(t, a=1)
            else:
                t.zero_()
        elif name.endswith("_embed.weight"):
            torch.nn.init.normal_(t)                  # nn.Embedding
        elif name.endswith("in_proj_weight"):
            torch.nn.init.xavier_uniform_(t)
        elif name.endswith(("in_proj_bias", "out_proj.bias")):
            t.zero_()
        elif ".adaln.modulation.1." in name:
            t.zero_()                                  # AdaLN output starts at identity
        elif s.kind == "norm_weight":
            t.fill_(1.0)
        elif ".norm" in name and name.endswith(".bias"):
            t.zero_()
        elif ".ffw_layers." in name and name.endswith(".weight"):
            torch.nn.init.xavier_uniform_(t)
        elif name.endswith(".weight"):
            _linear_default(t, int(math.prod(shape[1:])))
        else:                                          # a Linear's bias
            _linear_default(t, int(math.prod(shapes[name[:-len("bias")] + "weight"][1:])))
        sd[name] = t
    return sd


def make_parameters(sd: Dict[str, torch.Tensor]) -> "OrderedDict[str, torch.Tensor]":
    """Leaf tensors: parameters require gradients, BatchNorm buffers do not."""
    out: "OrderedDict[str, torch.Tensor]" = OrderedDict()
    for k, v in sd.items():
        t = v.detach().clone()
        if not is_buffer(k):
            t.requires_grad_(True)
        out[k] = t
    return out


def optimizer_groups(params: Dict[str, torch.Tensor], lr: float) -> List[dict]:
    """Doc §5: weight decay 0 for names containing 'bias' (also in_proj_bias),
    5e-4 for everything else (LayerNorm weights and embeddings included)."""
    no_decay, decay = [], []
    for name, p in params.items():
        if is_buffer(name):
            continue
        (no_decay if NO_DECAY in name else decay).append(p)
    return [{"params": no_decay, "weight_decay": 0.0, "lr": lr},
            {"params": decay, "weight_decay": WEIGHT_DECAY, "lr": lr}]


def make_optimizer(params: Dict[str, torch.Tensor], lr: float) -> torch.optim.AdamW:
    return torch.optim.AdamW(optimizer_groups(params, lr), lr=lr, betas=(0.9, 0.999), eps=1e-8)


def target_internal(target: torch.Tensor, cfg: PolicyConfig, bounds: torch.Tensor) -> torch.Tensor:
    """(B, L, 8) keyposes (xyz, quaternion in cfg order, openness) -> (B, L, 9)
    normalised xyz + 6D, with the same conversion as the gripper history."""
    dummy = torch.zeros((target.shape[0], 1, 3, 1, 1), dtype=torch.float32)
    _, x0 = convert_inputs(dummy, target, cfg, bounds)
    return x0


def encode_batch(w: Weights, cfg: PolicyConfig, batch: Dict[str, torch.Tensor],
                 bounds: torch.Tensor) -> Fixed:
    pcd, history = convert_inputs(batch["pcd"], batch["history"], cfg, bounds)
    instr = batch["instruction"] if cfg.use_instruction else None
    gt = batch["gt_matrix"] if cfg.transformation_token else None
    return encode(w, cfg, batch["rgb"], pcd, instr, history, gt, lambda name, t: None)


def head(w: Weights, cfg: PolicyConfig, noisy: torch.Tensor, t: torch.Tensor, fixed: Fixed) -> torch.Tensor:
    return denoising_head(w, cfg, noisy, t, fixed)


def count_parameters(params: Dict[str, torch.Tensor]) -> int:
    return int(sum(v.numel() for k, v in params.items() if not is_buffer(k)))


def dead_tensor_names(cfg: PolicyConfig) -> List[str]:
    """Tensors the forward pass never reads (they keep their initial values)."""
    out = []
    for s in checkpoint_layout(cfg):
        if ".attnpool." in s.name:
            continue
        if s.fate == "drop":
            out.append(s.name)
    return out


__all__ = ["TrainingWeights", "init_state_dict", "make_parameters", "optimizer_groups",
           "make_optimizer", "target_internal", "encode_batch", "head", "count_parameters",
           "dead_tensor_names"]
