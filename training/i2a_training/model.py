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
from typing import Dict, List, Optional, Tuple

import torch

from i2a_reference.config import PolicyConfig
from i2a_reference.encoder import Fixed, convert_inputs, encode
from i2a_reference.head import denoising_head
from i2a_reference.layout import BACKBONE, FPN, checkpoint_layout
from i2a_reference.weights import Weights

BUFFER_SUFFIXES = ("running_mean", "running_var", "num_batches_tracked")
VECTOR_TOKEN = "encoder.transform_vector_encoder."
VECTOR_TOKEN_OUTPUT = VECTOR_TOKEN + "2."
GOAL_ANCHOR = "prediction_head.goal_anchor_encoder."
# The tensors of this project's variants: their own optimizer groups (after
# the official two) and learning rate.
VARIANT_PREFIXES = (VECTOR_TOKEN, GOAL_ANCHOR)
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
        elif name.startswith(VECTOR_TOKEN_OUTPUT):
            t.zero_()                                  # the vector token starts as the official one
        elif name.startswith(GOAL_ANCHOR):
            t.zero_()                                  # the anchors start unused: the vector-token policy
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


def optimizer_groups(params: Dict[str, torch.Tensor], lr: float,
                     vector_lr: Optional[float] = None) -> List[dict]:
    """Doc §5: weight decay 0 for names containing 'bias' (also in_proj_bias),
    5e-4 for everything else (LayerNorm weights and embeddings included).
    The vector token's tensors (this project's variant) get two groups of
    their own after those, with the same rule and `vector_lr`, so that an
    official-token checkpoint's optimizer state resumes into the first two."""
    no_decay, decay, vec_no_decay, vec_decay = [], [], [], []
    for name, p in params.items():
        if is_buffer(name):
            continue
        vec = name.startswith(VARIANT_PREFIXES)
        if NO_DECAY in name:
            (vec_no_decay if vec else no_decay).append(p)
        else:
            (vec_decay if vec else decay).append(p)
    groups = [{"params": no_decay, "weight_decay": 0.0, "lr": lr},
              {"params": decay, "weight_decay": WEIGHT_DECAY, "lr": lr}]
    if vec_no_decay or vec_decay:
        vlr = lr if vector_lr is None else vector_lr
        groups += [{"params": vec_no_decay, "weight_decay": 0.0, "lr": vlr},
                   {"params": vec_decay, "weight_decay": WEIGHT_DECAY, "lr": vlr}]
    return groups


def make_optimizer(params: Dict[str, torch.Tensor], lr: float,
                   vector_lr: Optional[float] = None) -> torch.optim.AdamW:
    return torch.optim.AdamW(optimizer_groups(params, lr, vector_lr), lr=lr, betas=(0.9, 0.999),
                             eps=1e-8)


def add_vector_token(sd: Dict[str, torch.Tensor], fresh: Dict[str, torch.Tensor],
                     opt_state: dict) -> Tuple["OrderedDict[str, torch.Tensor]", dict]:
    """An official-token checkpoint resumed as the vector-token variant: the
    vector encoder's tensors come from `fresh` (its output layer zero, so the
    policy starts as the checkpoint's), inserted where the layout puts them;
    the optimizer state gains the two empty groups optimizer_groups adds."""
    missing = [k for k in fresh if k not in sd]
    if any(not k.startswith(VECTOR_TOKEN) for k in missing):
        raise ValueError("the checkpoint lacks tensors other than the vector token's: " +
                         ", ".join(k for k in missing if not k.startswith(VECTOR_TOKEN)))
    out: "OrderedDict[str, torch.Tensor]" = OrderedDict()
    for k, v in fresh.items():
        out[k] = sd[k] if k in sd else v
    extra = [k for k in sd if k not in fresh]
    if extra:
        raise ValueError("the checkpoint has tensors the configuration does not: " + ", ".join(extra))
    if opt_state:
        groups = opt_state["param_groups"]
        if len(groups) != 2:
            raise ValueError(f"expected the official optimizer's 2 parameter groups, got {len(groups)}")
        n = sum(len(g["params"]) for g in groups)
        new_no_decay = [k for k in missing if NO_DECAY in k]
        new_decay = [k for k in missing if NO_DECAY not in k]
        g0 = dict(groups[0])
        g0["params"] = list(range(n, n + len(new_no_decay)))
        g1 = dict(groups[1])
        g1["params"] = list(range(n + len(new_no_decay), n + len(missing)))
        opt_state = {"state": opt_state["state"], "param_groups": list(groups) + [g0, g1]}
    return out, opt_state


def add_goal_anchor(sd: Dict[str, torch.Tensor], fresh: Dict[str, torch.Tensor],
                    opt_state: dict) -> Tuple["OrderedDict[str, torch.Tensor]", dict]:
    """A vector-token checkpoint resumed as the goal-anchor variant: the
    anchor encoder (zero) comes from `fresh`; its tensors are appended to the
    variant's two groups (bias to no-decay, weight to decay) after the
    resumed ones, so the AdamW state keeps its indices and the new tensors
    start with none."""
    missing = [k for k in fresh if k not in sd]
    if any(not k.startswith(GOAL_ANCHOR) for k in missing):
        raise ValueError("the checkpoint lacks tensors other than the goal anchors': " +
                         ", ".join(k for k in missing if not k.startswith(GOAL_ANCHOR)))
    extra = [k for k in sd if k not in fresh]
    if extra:
        raise ValueError("the checkpoint has tensors the configuration does not: " + ", ".join(extra))
    out: "OrderedDict[str, torch.Tensor]" = OrderedDict((k, sd[k] if k in sd else v) for k, v in fresh.items())
    if opt_state:
        groups = [dict(g) for g in opt_state["param_groups"]]
        if len(groups) != 4:
            raise ValueError(f"expected the vector-token optimizer's 4 parameter groups, got {len(groups)}")
        # Renumber: torch numbers parameters group by group, so the new
        # tensors' slots shift the decay group's indices by one.
        old = [list(g["params"]) for g in groups]
        new_no_decay = [k for k in missing if NO_DECAY in k]
        new_decay = [k for k in missing if NO_DECAY not in k]
        sizes = [len(old[0]), len(old[1]), len(old[2]) + len(new_no_decay), len(old[3]) + len(new_decay)]
        state, start, remap = {}, 0, {}
        for gi, g in enumerate(old):
            for j, idx in enumerate(g):
                remap[idx] = start + j
            start += sizes[gi]
        for idx, st in opt_state["state"].items():
            state[remap[idx]] = st
        start = 0
        for gi in range(4):
            groups[gi]["params"] = list(range(start, start + sizes[gi]))
            start += sizes[gi]
        opt_state = {"state": state, "param_groups": groups}
    return out, opt_state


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
    # The goal-anchor variant reads T_obj about the world origin (its anchors
    # are T_obj applied to the history poses); the others the centroid convention.
    gt = (batch["gt_matrix_origin"] if cfg.goal_anchor else batch["gt_matrix"]) if cfg.transformation_token else None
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
           "make_optimizer", "add_vector_token", "add_goal_anchor", "target_internal", "encode_batch", "head", "count_parameters",
           "dead_tensor_names"]
