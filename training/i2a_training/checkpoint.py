"""The official checkpoint format (doc §5), which exporter/i2a-export reads.

{"weight": {"module." + name: tensor} (DistributedDataParallel's prefix,
BatchNorm running statistics included), "optimizer": AdamW state_dict,
"iter": steps done, "best_loss": None}. The official code's best.pth equals
its last.pth (doc §5); this writes one file.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from typing import Dict, Optional, Tuple

import torch


def save_checkpoint(path: str, params: Dict[str, torch.Tensor],
                    optimizer: Optional[torch.optim.Optimizer], iteration: int) -> None:
    weight = OrderedDict(("module." + k, v.detach().clone()) for k, v in params.items())
    ck = {"weight": weight, "optimizer": optimizer.state_dict() if optimizer is not None else {},
          "iter": int(iteration), "best_loss": None}
    tmp = path + ".tmp"
    torch.save(ck, tmp)
    os.replace(tmp, path)  # a reader (the exporter) never sees a half-written file


def load_checkpoint(path: str) -> Tuple["OrderedDict[str, torch.Tensor]", dict, int]:
    ck = torch.load(path, map_location="cpu")
    if not isinstance(ck, dict) or "weight" not in ck:
        raise ValueError(f"{path}: expected an official checkpoint dict with 'weight'")
    sd = OrderedDict((k[len("module."):] if k.startswith("module.") else k, v)
                     for k, v in ck["weight"].items())
    return sd, ck.get("optimizer") or {}, int(ck.get("iter", 0))
