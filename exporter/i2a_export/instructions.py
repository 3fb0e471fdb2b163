"""Converting the official instruction-embedding pickle for the runtime.

Input: the pickle the official preprocessing writes
(data_preprocessing/preprocess_rlbench_instructions.py):
  {task: {variation (int): tensor (n, 53, 512) float32}}
also accepted: {task: tensor (n, 53, 512) or (53, 512)} and
{task: [tensor or array (53, 512), ...]} (taken as variation 0). The
pickle is read with an allow-list of globals (tensors, numpy arrays, plain
containers): it cannot run code.

Output: a folder (written to a temporary sibling, then renamed into place,
so it is never half-written):
  DIR/index.json                     {"format": "i2a-instructions 1", "source_name",
                                      "source_sha256", "tokens", "dim", "entries":
                                      [{"task", "variation", "file", "count"}]}
  DIR/<task>/var<variation>.npy      (n, tokens, dim) float32 C order
Row i of a file is one phrasing of the task; the runtime's --inputs folder
takes one row as instruction.npy with shape (1, tokens, dim) (or B rows).
Tasks and variations are written sorted, so the same pickle gives the same
bytes.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import re
import shutil
import tempfile

import numpy as np
import torch

from .checkpoint import safe_torch_load, sha256_file
from .errors import ExportError

FORMAT = "i2a-instructions 1"
_TASK = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")

_ALLOWED = {
    ("collections", "OrderedDict"),
    ("torch._utils", "_rebuild_tensor_v2"), ("torch._utils", "_rebuild_tensor"),
    ("torch._utils", "_rebuild_parameter"), ("torch.storage", "_load_from_bytes"),
    ("numpy.core.multiarray", "_reconstruct"), ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy.core.multiarray", "scalar"),
}


def _storage_from_bytes(b):
    # torch pickles a storage as the bytes of a nested torch.save; load that
    # one with the same restricted unpickler.
    return safe_torch_load(io.BytesIO(b))


class _Unpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) == ("torch.storage", "_load_from_bytes"):
            return _storage_from_bytes
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        raise ExportError(f"instructions pickle refers to '{module}.{name}'; only tensors, "
                          f"arrays and plain containers are accepted")


def _as_array(task: str, var, v) -> np.ndarray:
    if isinstance(v, torch.Tensor):
        a = v.detach().cpu().numpy()
    elif isinstance(v, np.ndarray):
        a = v
    elif isinstance(v, (list, tuple)) and v:
        items = [_as_array(task, var, x) for x in v]
        if len({x.shape[1:] for x in items}) != 1:
            raise ExportError(f"instructions '{task}' variation {var}: list items differ in shape")
        a = np.concatenate(items, axis=0)
    else:
        raise ExportError(f"instructions '{task}' variation {var}: expected a tensor, array or "
                          f"list, got {type(v).__name__}")
    if a.ndim == 2:
        a = a[None]
    if a.ndim != 3 or a.shape[0] < 1 or a.shape[1] < 1 or a.shape[2] < 1:
        raise ExportError(f"instructions '{task}' variation {var}: expected (n, tokens, dim), "
                          f"got shape {a.shape}")
    if a.dtype != np.float32:
        if a.dtype.kind != "f":
            raise ExportError(f"instructions '{task}' variation {var}: expected float, got {a.dtype}")
        a = a.astype(np.float32)
    if not np.all(np.isfinite(a)):
        raise ExportError(f"instructions '{task}' variation {var}: contains NaN or Inf")
    return np.ascontiguousarray(a)


def read_instructions(path: str):
    if not os.path.isfile(path):
        raise ExportError(f"cannot read instructions '{path}': no such file")
    try:
        with open(path, "rb") as f:
            data = _Unpickler(f).load()
    except ExportError:
        raise
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        raise ExportError(f"'{path}' is not an instructions pickle ({type(e).__name__}: "
                          f"{str(e)[:120]})") from None
    if not isinstance(data, dict) or not data:
        raise ExportError(f"'{path}': expected a dict task -> instructions, got {type(data).__name__}")
    entries = []
    for task in sorted(data, key=str):
        if not isinstance(task, str) or not _TASK.match(task):
            raise ExportError(f"instructions '{path}': task name {task!r} is not a plain name")
        per = data[task]
        if isinstance(per, dict):
            if not per:
                raise ExportError(f"instructions '{task}': no variations")
            for var in sorted(per):
                if isinstance(var, bool) or not isinstance(var, (int, np.integer)) or var < 0:
                    raise ExportError(f"instructions '{task}': variation key {var!r} is not an int >= 0")
                entries.append((task, int(var), _as_array(task, var, per[var])))
        else:
            entries.append((task, 0, _as_array(task, 0, per)))
    shapes = {a.shape[1:] for _, _, a in entries}
    if len(shapes) != 1:
        raise ExportError(f"instructions '{path}': token shapes differ between entries: {sorted(shapes)}")
    return entries


def convert_instructions(pkl_path: str, out_dir: str) -> dict:
    entries = read_instructions(pkl_path)
    tokens, dim = entries[0][2].shape[1:]
    out_dir = os.path.abspath(out_dir)
    parent = os.path.dirname(out_dir)
    if not os.path.isdir(parent):
        raise ExportError(f"output folder's parent '{parent}' does not exist")
    if os.path.exists(out_dir) and not (os.path.isdir(out_dir) and (
            not os.listdir(out_dir) or os.path.isfile(os.path.join(out_dir, "index.json")))):
        raise ExportError(f"'{out_dir}' exists and is not an instructions folder; not overwriting it")
    index = {"format": FORMAT, "source_name": os.path.basename(pkl_path),
             "source_sha256": sha256_file(pkl_path), "tokens": int(tokens), "dim": int(dim),
             "entries": []}
    tmp = tempfile.mkdtemp(prefix=".i2a-instructions-", dir=parent)
    try:
        for task, var, a in entries:
            rel = f"{task}/var{var}.npy"
            os.makedirs(os.path.join(tmp, task), exist_ok=True)
            with open(os.path.join(tmp, rel), "wb") as f:
                np.save(f, a, allow_pickle=False)
            index["entries"].append({"task": task, "variation": var, "file": rel,
                                     "count": int(a.shape[0])})
        with open(os.path.join(tmp, "index.json"), "w") as f:
            json.dump(index, f, indent=1)
            f.write("\n")
        if os.path.exists(out_dir):
            shutil.rmtree(out_dir)
        os.rename(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return index
