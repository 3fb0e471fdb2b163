"""A small synthetic demonstration folder in the `i2a-world demos` format,
for tests on a fresh clone (no world build, no ../shared). Seeded; the
numbers mean nothing beyond being plausible: RGB noise, a tilted plane of
world points inside the workspace, random keyposes, T_obj a yaw and a shift.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np


def _quat_xyzw(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def write_synthetic_demos(root: str, episodes: int = 3, size: int = 32, frames: int = 6,
                          instructions: int = 2, tokens: int = 53, dim: int = 16,
                          seed: int = 0) -> str:
    rng = np.random.Generator(np.random.PCG64(seed))
    os.makedirs(os.path.join(root, "episodes"), exist_ok=True)
    np.save(os.path.join(root, "instructions.npy"),
            rng.normal(size=(instructions, tokens, dim)).astype(np.float32))
    v, u = np.meshgrid(np.linspace(0, 1, size), np.linspace(0, 1, size), indexing="ij")
    for e in range(episodes):
        d = os.path.join(root, "episodes", f"{e:06d}")
        os.makedirs(d, exist_ok=True)

        def plane():
            xyz = np.stack([-0.1 + 0.5 * u, -0.3 + 0.6 * v, 0.75 + 0.05 * u * v + 0.01 * rng.random()])
            return xyz.astype(np.float32)

        poses = np.zeros((frames + 1, 8), np.float32)
        for k in range(frames + 1):
            poses[k, :3] = [rng.uniform(-0.05, 0.3), rng.uniform(-0.25, 0.25), rng.uniform(0.8, 1.1)]
            poses[k, 3:7] = _quat_xyzw(rng)
            poses[k, 7] = float(rng.random() > 0.5)
        yaw = rng.uniform(-1, 1)
        t_origin = np.eye(4, dtype=np.float32)
        t_origin[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        t_origin[:3, 3] = rng.uniform(-0.2, 0.2, 3) * [1, 1, 0.05]
        c = np.array([0.1, 0.0, 0.8], np.float32)
        t_centroid = t_origin.copy()
        t_centroid[:3, 3] = t_origin[:3, :3] @ c + t_origin[:3, 3] - c
        files = {
            "rgb.npy": rng.integers(0, 256, size=(frames, 3, size, size), dtype=np.uint8),
            "xyz.npy": np.stack([plane() for _ in range(frames)]),
            "action.npy": poses[1:], "gripper.npy": poses[:-1],
            "goal_rgb.npy": rng.random((3, size, size)).astype(np.float32),
            "goal_xyz.npy": plane(),
            "t_obj.npy": t_centroid, "t_obj_origin.npy": t_origin,
            "instruction.npy": np.array([e % instructions], np.int64),
        }
        for name, a in files.items():
            np.save(os.path.join(d, name), a)
    with open(os.path.join(root, "dataset.json"), "w") as f:
        json.dump({"seed": seed, "size": size, "synthetic": True}, f)
    return root
