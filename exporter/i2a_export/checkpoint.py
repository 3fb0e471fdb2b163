"""Reading a training checkpoint into a plain state dict.

Accepts the official format, torch.save({"weight": state_dict, "optimizer":
..., "iter": ..., "best_loss": ...}) with DistributedDataParallel's
'module.' key prefix, and a bare state dict (with or without the prefix).
Loading goes through torch.load with a restricted unpickler: tensors and
plain containers only (an allow-list of globals), so a checkpoint cannot run
code. (torch 1.13's own weights_only mode rejects the float in the official
optimizer state.) Keys of torchvision < 0.13's FPN
('inner_blocks.2.weight') are renamed to the current ones
('inner_blocks.2.0.weight').

Returns (state dict name -> tensor without 'module.', info) where info has
the file's sha256 (hex), byte size, base name and which format it was.
"""

from __future__ import annotations

import collections
import hashlib
import os
import pickle
import re
import types
from collections import OrderedDict
from typing import Tuple

import torch

from .errors import ExportError

_LEGACY_FPN = re.compile(r"^(encoder\.feature_pyramid\.(?:inner|layer)_blocks\.\d+)\.(weight|bias)$")


_ALLOWED_GLOBALS = {
    ("collections", "OrderedDict"): collections.OrderedDict,
    ("torch._utils", "_rebuild_tensor_v2"): torch._utils._rebuild_tensor_v2,
    ("torch._utils", "_rebuild_tensor"): torch._utils._rebuild_tensor,
    ("torch._utils", "_rebuild_parameter"): torch._utils._rebuild_parameter,
    ("torch", "Size"): torch.Size,
}


class RefusedGlobal(pickle.UnpicklingError):
    pass


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        try:
            return _ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            raise RefusedGlobal(f"refers to '{module}.{name}'; only tensors and plain "
                                f"containers are loaded") from None


# torch.load subclasses `pickle_module.Unpickler` (and resolves storage types
# itself before calling find_class), so this module-like object restricts it.
SAFE_PICKLE = types.SimpleNamespace(__name__="i2a_safe_pickle", Unpickler=_RestrictedUnpickler,
                                    load=lambda f, **kw: _RestrictedUnpickler(f, **kw).load())


def safe_torch_load(f):
    """torch.load through SAFE_PICKLE. torch 1.13's torch.load replaces any
    pickle_module by `pickle` unless weights_only is set (and weights_only
    rejects floats), so this calls its zip/legacy readers directly; newer
    torch versions without those internals get weights_only=True."""
    ser = torch.serialization
    if not all(hasattr(ser, n) for n in ("_open_file_like", "_is_zipfile", "_open_zipfile_reader",
                                         "_is_torchscript_zip", "_load", "_legacy_load")):
        return torch.load(f, map_location="cpu", weights_only=True)
    with ser._open_file_like(f, "rb") as opened:
        if ser._is_zipfile(opened):
            with ser._open_zipfile_reader(opened) as zf:
                if ser._is_torchscript_zip(zf):
                    raise pickle.UnpicklingError("a TorchScript archive, not a checkpoint")
                return ser._load(zf, "cpu", SAFE_PICKLE, encoding="utf-8")
        return ser._legacy_load(opened, "cpu", SAFE_PICKLE, encoding="utf-8")


def sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _strip(sd) -> "OrderedDict":
    out = OrderedDict()
    for k, v in sd.items():
        if not isinstance(k, str):
            raise ExportError(f"state dict key {k!r} is not a string")
        name = k[len("module."):] if k.startswith("module.") else k
        m = _LEGACY_FPN.match(name)
        if m:
            name = f"{m.group(1)}.0.{m.group(2)}"
        if name in out:
            raise ExportError(f"key '{k}' duplicates '{name}' after removing 'module.'")
        out[name] = v
    return out


def load_checkpoint(path: str) -> Tuple["OrderedDict", dict]:
    if not os.path.isfile(path):
        raise ExportError(f"cannot read checkpoint '{path}': no such file")
    try:
        obj = safe_torch_load(path)
    except RefusedGlobal as e:
        raise ExportError(f"'{path}': checkpoint {e}") from None
    except Exception as e:  # noqa: BLE001 - torch raises many types for bad files
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ExportError(f"'{path}' is not a PyTorch checkpoint (torch.load: {first[:200]})") from None
    if isinstance(obj, dict) and "weight" in obj:
        fmt, sd = "official", obj["weight"]
        if not isinstance(sd, dict):
            raise ExportError(f"'{path}': checkpoint['weight'] is a {type(sd).__name__}, "
                              f"expected a state dict")
    elif isinstance(obj, dict) and obj and all(isinstance(v, torch.Tensor) for v in obj.values()):
        fmt, sd = "bare", obj
    else:
        what = (f"a dict with keys {sorted(map(str, obj))[:5]}" if isinstance(obj, dict)
                else f"a {type(obj).__name__}")
        raise ExportError(f"'{path}' is not a checkpoint: expected {{'weight': state_dict, ...}} "
                          f"or a state dict, got {what}")
    if not sd:
        raise ExportError(f"'{path}': the state dict is empty")
    for k, v in sd.items():
        if not isinstance(v, torch.Tensor):
            raise ExportError(f"'{path}': state dict entry '{k}' is a {type(v).__name__}, not a tensor")
    info = {"sha256": sha256_file(path), "bytes": os.path.getsize(path),
            "name": os.path.basename(path), "format": fmt}
    return _strip(sd), info
