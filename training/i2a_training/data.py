"""Demonstrations of the simulated world as training chunks (doc §2.2, §2.4).

`load_demonstrations(root)` reads every episode `i2a-world demos` wrote
(docs/world.md, "Demonstrations on disk") into memory. `ChunkSampler` draws
batches the way the official loader does, from one seeded numpy generator:
per chunk an episode, a chunk index c uniform in {0, ..., ceil(K/5) - 1}
(frames 5c ... 5c+4), optionally one scale-and-crop draw shared by every
image of the chunk; chunks are concatenated along the frame axis.

Per frame i of a chunk (official names in brackets):
  rgb      (2, 3, H, W) [rgbs]  front RGB / 255, then the goal camera's RGB
                                as stored ([0, 1], as the evaluation loads it)
  pcd      (2, 3, H, W) [pcds]  front world xyz, goal world xyz
  history  (nhist, 8) [curr_gripper_history] keyframe states of frames
                                max(0, i-nhist+1) ... i, oldest first
  target   (1, 8) [trajectory]  the next keypose (L = 1, keypose_only)
  instruction (53, 512) [instr] the episode's instruction stand-in
  gt_matrix (4, 4) [matrix]     T_obj, centroid convention (what the policy
                                and the demo are fed)
  t_obj_origin (4, 4)           the same motion about the world origin (the
                                soft loss's target under the paper's intent)
  edge_mask ()                  1 first frame, 2 last, 0 between, 3 alone
"""

from __future__ import annotations

import json
import math
import os
from typing import Dict, List, NamedTuple, Optional, Sequence

import numpy as np
import torch
import torch.nn.functional as F

from .canonical import canonical_episode_arrays, read_symmetry_order

CHUNK = 5  # max_episode_length of the official configuration


class DataError(ValueError):
    """A demonstration folder that does not hold what `i2a-world demos` writes."""


class Episode(NamedTuple):
    name: str
    rgb: np.ndarray          # (K, 3, H, W) uint8
    xyz: np.ndarray          # (K, 3, H, W) float32
    action: np.ndarray       # (K, 8) float32
    gripper: np.ndarray      # (K, 8) float32
    goal_rgb: np.ndarray     # (3, H, W) float32 in [0, 1]
    goal_xyz: np.ndarray     # (3, H, W) float32
    t_obj: np.ndarray        # (4, 4) float32, centroid convention
    t_obj_origin: np.ndarray  # (4, 4) float32, origin convention (following canonical labels)
    # The goal stage's T_obj about the world origin as written (never
    # canonicalised): the goal-anchor variant's gt_matrix, as the demo feeds it.
    t_obj_origin_estimated: np.ndarray
    instruction: int


class Demonstrations(NamedTuple):
    root: str
    episodes: List[Episode]
    instructions: np.ndarray  # (ids, tokens, dim) float32
    image_size: int


def _load(path: str, shape: Optional[Sequence[Optional[int]]], dtype) -> np.ndarray:
    if not os.path.isfile(path):
        raise DataError(f"{path}: missing (expected a file written by i2a-world demos)")
    a = np.load(path, allow_pickle=False)
    if a.dtype != dtype:
        raise DataError(f"{path}: expected dtype {np.dtype(dtype).name}, got {a.dtype}")
    if shape is not None and (a.ndim != len(shape) or
                              any(s is not None and g != s for g, s in zip(a.shape, shape))):
        want = tuple("*" if s is None else s for s in shape)
        raise DataError(f"{path}: expected shape {want}, got {a.shape}")
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        raise DataError(f"{path}: contains NaN or Inf")
    return a


def load_episode(d: str, canonical_yaw: bool = False) -> Episode:
    """canonical_yaw: the keyposes' and states' hand yaws as canonical.py
    defines them (and the soft loss's target following them)."""
    rgb = _load(os.path.join(d, "rgb.npy"), (None, 3, None, None), np.uint8)
    k, _, h, w = rgb.shape
    if k < 1 or h != w:
        raise DataError(f"{d}/rgb.npy: expected K >= 1 square images, got shape {rgb.shape}")
    action = _load(os.path.join(d, "action.npy"), (k, 8), np.float32)
    gripper = _load(os.path.join(d, "gripper.npy"), (k, 8), np.float32)
    t_obj_origin = _load(os.path.join(d, "t_obj_origin.npy"), (4, 4), np.float32)
    t_obj_origin_estimated = t_obj_origin.copy()
    if canonical_yaw:
        try:
            order = read_symmetry_order(d)
        except (OSError, ValueError, KeyError) as err:
            raise DataError(f"{d}: {err}") from err
        action, gripper, t_obj_origin = canonical_episode_arrays(action, gripper, t_obj_origin, order)
    return Episode(
        name=os.path.basename(d.rstrip("/")), rgb=rgb,
        xyz=_load(os.path.join(d, "xyz.npy"), (k, 3, h, w), np.float32),
        action=action, gripper=gripper,
        goal_rgb=_load(os.path.join(d, "goal_rgb.npy"), (3, h, w), np.float32),
        goal_xyz=_load(os.path.join(d, "goal_xyz.npy"), (3, h, w), np.float32),
        t_obj=_load(os.path.join(d, "t_obj.npy"), (4, 4), np.float32),
        t_obj_origin=t_obj_origin, t_obj_origin_estimated=t_obj_origin_estimated,
        instruction=int(_load(os.path.join(d, "instruction.npy"), (1,), np.int64)[0]))


def load_demonstrations(root: str, limit: Optional[int] = None,
                        canonical_yaw: bool = False) -> Demonstrations:
    ep_root = os.path.join(root, "episodes")
    if not os.path.isdir(ep_root):
        raise DataError(f"{root}: no 'episodes' folder (expected the output of i2a-world demos)")
    names = sorted(n for n in os.listdir(ep_root) if os.path.isdir(os.path.join(ep_root, n)))
    if limit is not None:
        names = names[:limit]
    if not names:
        raise DataError(f"{ep_root}: no episodes")
    instructions = _load(os.path.join(root, "instructions.npy"), (None, None, None), np.float32)
    episodes = [load_episode(os.path.join(ep_root, n), canonical_yaw) for n in names]
    size = episodes[0].rgb.shape[-1]
    for e in episodes:
        if e.rgb.shape[-1] != size:
            raise DataError(f"{ep_root}/{e.name}: image size {e.rgb.shape[-1]}, the first "
                            f"episode has {size}")
        if not 0 <= e.instruction < instructions.shape[0]:
            raise DataError(f"{ep_root}/{e.name}: instruction id {e.instruction} not in "
                            f"instructions.npy (0..{instructions.shape[0] - 1})")
    return Demonstrations(root, episodes, instructions, size)


def dataset_summary(demos: Demonstrations) -> Dict:
    meta = {}
    p = os.path.join(demos.root, "dataset.json")
    if os.path.isfile(p):
        with open(p) as f:
            j = json.load(f)
        meta = {k: j[k] for k in ("format", "seed", "image_size", "goal_view_size", "t_obj_source",
                                  "perturbation") if k in j}
        meta["episodes_attempted"] = len(j.get("episodes", []))
    return {"root": demos.root, "episodes": len(demos.episodes),
            "keyframes": int(sum(e.action.shape[0] for e in demos.episodes)),
            "image_size": demos.image_size, **meta}


def workspace_bounds(demos: Demonstrations, buffer: float = 0.04) -> np.ndarray:
    """(2, 3) float64: min / max of every keypose and gripper state, +- buffer."""
    pts = np.concatenate([np.concatenate([e.action[:, :3], e.gripper[:, :3]]) for e in demos.episodes])
    return np.stack([pts.min(0) - buffer, pts.max(0) + buffer]).astype(np.float64)


def history_indices(i: int, nhist: int) -> List[int]:
    return [max(0, i - nhist + 1 + j) for j in range(nhist)]


def chunk_frames(num_frames: int, c: int) -> List[int]:
    return list(range(CHUNK * c, min(CHUNK * c + CHUNK, num_frames)))


def edge_mask(m: int) -> np.ndarray:
    if m == 1:
        return np.array([3.0], np.float32)
    e = np.zeros(m, np.float32)
    e[0], e[-1] = 1.0, 2.0
    return e


def scale_and_crop(images: torch.Tensor, scale: float, top: int, left: int) -> torch.Tensor:
    """Doc §2.4 on (n, c, S, S): nearest resize to floor(S*scale)^2, reflect pad
    right/bottom back to S if smaller, then the S x S crop at (top, left)."""
    s = images.shape[-1]
    size = int(math.floor(s * scale))
    out = F.interpolate(images, size=(size, size), mode="nearest")
    if size < s:
        out = F.pad(out, (0, s - size, 0, s - size), mode="reflect")
    return out[..., top:top + s, left:left + s]


def crop_params(rng: np.random.Generator, size: int, scale_range) -> Optional[tuple]:
    if scale_range is None:
        return None
    scale = float(rng.uniform(scale_range[0], scale_range[1]))
    padded = max(int(math.floor(size * scale)), size)
    top = int(rng.integers(0, padded - size + 1))
    left = int(rng.integers(0, padded - size + 1))
    return scale, top, left


def episode_frames(demos: Demonstrations, e: Episode, frames: Sequence[int], nhist: int,
                   crop: Optional[tuple] = None,
                   history_offsets: Optional[np.ndarray] = None) -> Dict[str, torch.Tensor]:
    """The policy's training inputs for `frames` of one episode (one chunk).

    history_offsets: (len(frames), nhist, 3) metres added to the history's
    positions (ChunkSampler's history noise), or None."""
    m = len(frames)
    front = torch.from_numpy(e.rgb[list(frames)].astype(np.float32) / np.float32(255.0))
    goal = torch.from_numpy(e.goal_rgb).unsqueeze(0).expand(m, -1, -1, -1)
    rgb = torch.stack([front, goal], 1)
    pcd = torch.stack([torch.from_numpy(e.xyz[list(frames)]),
                       torch.from_numpy(e.goal_xyz).unsqueeze(0).expand(m, -1, -1, -1)], 1)
    if crop is not None:
        n, cams = rgb.shape[:2]
        both = torch.cat([rgb, pcd], 2).reshape((n * cams, 6) + tuple(rgb.shape[-2:]))
        both = scale_and_crop(both, *crop).reshape((n, cams, 6) + tuple(rgb.shape[-2:]))
        rgb, pcd = both[:, :, :3].contiguous(), both[:, :, 3:].contiguous()
    hist = np.stack([e.gripper[history_indices(i, nhist)] for i in frames])
    if history_offsets is not None:
        hist = hist.copy()
        hist[..., :3] += history_offsets.astype(np.float32)
    instr = torch.from_numpy(demos.instructions[e.instruction]).unsqueeze(0).expand(m, -1, -1)
    return {"rgb": rgb.contiguous(), "pcd": pcd.contiguous(),
            "history": torch.from_numpy(hist),
            "target": torch.from_numpy(e.action[list(frames)]).unsqueeze(1),
            "instruction": instr.contiguous(),
            "gt_matrix": torch.from_numpy(e.t_obj).unsqueeze(0).expand(m, -1, -1).contiguous(),
            "t_obj_origin": torch.from_numpy(e.t_obj_origin).unsqueeze(0).expand(m, -1, -1).contiguous(),
            "gt_matrix_origin": torch.from_numpy(e.t_obj_origin_estimated).unsqueeze(0).expand(m, -1, -1).contiguous(),
            "edge_mask": torch.from_numpy(edge_mask(m))}


def collate(parts: Sequence[Dict[str, torch.Tensor]]) -> Dict[str, torch.Tensor]:
    return {k: torch.cat([p[k] for p in parts], 0) for k in parts[0]}


class ChunkSampler:
    """Seeded batches of `chunks` chunks (official batch_size counts chunks).

    Episodes are visited in the order of a fresh permutation per pass over
    the data (the official sampler shuffles once, with a fixed seed).
    """

    def __init__(self, demos: Demonstrations, nhist: int, chunks: int, seed: int,
                 scale_range=(0.75, 1.25), history_noise: float = 0.0):
        self.demos, self.nhist, self.chunks = demos, nhist, chunks
        self.scale_range = scale_range
        # Closed loop, the history holds the states the policy itself reached,
        # a centimetre or two off the expert's keyposes; with exact states the
        # policy learns to copy the last one (grasp = pre-grasp - 10 cm) and
        # inherits that error. N(0, history_noise^2) per axis on every state
        # the robot reached (keyframe >= 1; the initial state is exact).
        self.history_noise = float(history_noise)
        if not (0.0 <= self.history_noise < 1.0):
            raise ValueError(f"history noise {history_noise}: expected a std in metres in [0, 1)")
        # Its own stream, so that the batches' episodes, chunks and crops are
        # the same with and without it.
        self.noise_rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 0x6869])))
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self._order: List[int] = []

    def _next_episode(self) -> int:
        if not self._order:
            self._order = self.rng.permutation(len(self.demos.episodes)).tolist()
        return self._order.pop()

    def batch(self) -> Dict[str, torch.Tensor]:
        parts = []
        for _ in range(self.chunks):
            e = self.demos.episodes[self._next_episode()]
            k = e.action.shape[0]
            c = int(self.rng.integers(0, int(math.ceil(k / CHUNK))))
            crop = crop_params(self.rng, self.demos.image_size, self.scale_range)
            frames = chunk_frames(k, c)
            offsets = None
            if self.history_noise > 0:
                offsets = self.noise_rng.normal(0.0, self.history_noise, (len(frames), self.nhist, 3))
                reached = np.array([[j >= 1 for j in history_indices(i, self.nhist)] for i in frames])
                offsets *= reached[..., None]
            parts.append(episode_frames(self.demos, e, frames, self.nhist, crop, offsets))
        return collate(parts)


def all_frames(demos: Demonstrations, nhist: int) -> Dict[str, torch.Tensor]:
    """Every keyframe of every episode, chunk by chunk, no augmentation."""
    parts = []
    for e in demos.episodes:
        k = e.action.shape[0]
        for c in range(int(math.ceil(k / CHUNK))):
            parts.append(episode_frames(demos, e, chunk_frames(k, c), nhist))
    return collate(parts)
