"""Workspace bounds from the command line (the checkpoint does not hold them).

Sources:
  - the official bounds JSON, task -> [[min x, y, z], [max x, y, z]]: the
    union over all tasks (min of mins, max of maxes), as the official
    evaluation does, or one task with --task NAME (an unknown task is an
    error, where the official code would silently fall back to the union);
  - a .npy file holding a (2, 3) array [[min], [max]];
  - six numbers: min x, y, z, max x, y, z.
Then min -= buffer, max += buffer (default 0.04 as in the official
evaluation; pass 0 for bounds that already include it). All float64, metres.
Returns ((2, 3) float64 array, description of the source and rule).
"""

from __future__ import annotations

import json
import math
import os
from typing import List, Optional, Tuple

import numpy as np

from .errors import ExportError


def _finite_box(b: np.ndarray, where: str) -> np.ndarray:
    b = np.asarray(b, dtype=np.float64)
    if b.shape != (2, 3):
        raise ExportError(f"bounds {where}: expected [[min x, y, z], [max x, y, z]] (2, 3), got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ExportError(f"bounds {where}: values must be finite")
    return b


def _from_json(path: str, task: Optional[str]) -> Tuple[np.ndarray, str]:
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        raise ExportError(f"bounds file '{path}': cannot read JSON ({e})") from None
    if not isinstance(data, dict) or not data:
        raise ExportError(f"bounds file '{path}': expected an object task -> [[min], [max]]")
    boxes = {}
    for name, v in data.items():
        try:
            boxes[name] = _finite_box(np.array(v, dtype=np.float64), f"'{path}' task '{name}'")
        except (TypeError, ValueError):
            raise ExportError(f"bounds file '{path}' task '{name}': expected [[min x, y, z], "
                              f"[max x, y, z]]") from None
    if task is not None:
        if task not in boxes:
            raise ExportError(f"bounds file '{path}': no task '{task}' (has {len(boxes)}: "
                              f"{', '.join(sorted(boxes)[:6])}{', ...' if len(boxes) > 6 else ''})")
        return boxes[task], f"{os.path.basename(path)} task {task}"
    lo = np.min(np.stack([b[0] for b in boxes.values()]), axis=0)
    hi = np.max(np.stack([b[1] for b in boxes.values()]), axis=0)
    return np.stack([lo, hi]), f"{os.path.basename(path)} union of {len(boxes)} tasks"


def parse_bounds(values: Optional[List[str]], task: Optional[str], buffer: float) -> Tuple[np.ndarray, str]:
    if not values:
        raise ExportError("workspace bounds missing: the checkpoint does not hold them; give "
                          "--bounds FILE.json|FILE.npy or --bounds MINX MINY MINZ MAXX MAXY MAXZ")
    if not math.isfinite(buffer) or buffer < 0:
        raise ExportError(f"--bounds-buffer: expected a finite value >= 0, got {buffer}")
    if len(values) == 6:
        try:
            nums = [float(v) for v in values]
        except ValueError:
            raise ExportError(f"--bounds: six numbers expected, got {' '.join(values)}") from None
        box, source = _finite_box(np.array(nums).reshape(2, 3), "(command line)"), "command line"
        if task is not None:
            raise ExportError("--task only applies to a bounds JSON file")
    elif len(values) == 1:
        path = values[0]
        if not os.path.isfile(path):
            raise ExportError(f"bounds file '{path}': no such file")
        if path.endswith(".npy"):
            try:
                arr = np.load(path, allow_pickle=False)
            except (OSError, ValueError) as e:
                raise ExportError(f"bounds file '{path}': not a readable .npy ({e})") from None
            box, source = _finite_box(arr, f"'{path}'"), os.path.basename(path)
            if task is not None:
                raise ExportError("--task only applies to a bounds JSON file")
        else:
            box, source = _from_json(path, task)
    else:
        raise ExportError(f"--bounds: expected one file or six numbers, got {len(values)} values")
    box = box.copy()
    box[0] -= buffer
    box[1] += buffer
    if not np.all(box[0] < box[1]):
        raise ExportError(f"bounds from {source}: min {box[0].tolist()} must be < max {box[1].tolist()}")
    return box, f"{source}, buffer {buffer:g}"
