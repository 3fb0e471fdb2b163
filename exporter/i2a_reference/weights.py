"""Read-only view of a policy's tensors for the reference model.

Holds float32 torch tensors by state-dict name (no `module.` prefix), either
as the raw checkpoint has them (BatchNorm separate) or as a policy file has
them (BatchNorm folded into conv weight + bias). The model code asks for
names; a missing one is an error that names it.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import torch


class Weights:
    def __init__(self, tensors: Mapping):
        self._t = {}
        for name, v in tensors.items():
            if isinstance(v, np.ndarray):
                v = torch.from_numpy(np.ascontiguousarray(v))
            self._t[name] = v

    def __call__(self, name: str) -> torch.Tensor:
        try:
            return self._t[name]
        except KeyError:
            raise KeyError(f"policy tensor '{name}' is missing") from None

    def has(self, name: str) -> bool:
        return name in self._t

    def names(self):
        return list(self._t)


def strip_module_prefix(state_dict: Mapping) -> dict:
    """Removes DistributedDataParallel's 'module.' prefix where present."""
    return {(k[len("module."):] if k.startswith("module.") else k): v
            for k, v in state_dict.items()}
