"""The training loop: seeded, deterministic where torch allows, with a
progress bar on stderr, official-format checkpoints, loss curves, a
held-out evaluation and a JSON report.

One step (doc §3): zero_grad -> L = L_diff + lambda * L_soft -> backward ->
AdamW step. Random draws in a step, in order: the batch (numpy PCG64 seeded
`seed`), then torch's generator (seeded `seed` after initialisation):
dropout masks during the encoder, the noise eps (B, L, 9), the timesteps t
uniform in {0, ..., T-1}, dropout in the head.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import sys
import time
from typing import Dict, List, Optional

import numpy as np
import torch

from i2a_reference.config import ARCH_DIFFUSER_ACTOR, ARCH_IMAGINE2ACT, PolicyConfig, config_to_dict
from i2a_reference.schedules import schedules

from .checkpoint import load_checkpoint, save_checkpoint
from .data import ChunkSampler, dataset_summary, load_demonstrations, workspace_bounds
from .evaluate import evaluate
from .losses import (SOFT_WEIGHT, add_noise, diffusion_loss, schedule_tensors,
                     soft_pose_loss)
from .model import (GOAL_ANCHOR, VECTOR_TOKEN, add_goal_anchor, add_vector_token, TrainingWeights, count_parameters, encode_batch, head, init_state_dict,
                    make_optimizer, make_parameters, target_internal)
from .plots import plot_losses


@dataclasses.dataclass
class TrainOptions:
    data: str = ""
    out: str = ""
    steps: int = 1000
    max_minutes: Optional[float] = None
    chunks: int = 8
    lr: float = 3e-4
    seed: int = 0
    threads: int = 1
    soft_weight: float = SOFT_WEIGHT
    soft_rotation: str = "intent"
    dropout: float = 0.1
    augment: bool = True
    canonical_yaw: bool = False          # canonical.py: one hand yaw per grasp
    history_noise: float = 0.0           # metres (std per axis) on the reached states of the history
    bounds_file: Optional[str] = None    # workspace bounds from a file (a resumed run keeps its own)
    scale_range: tuple = (0.75, 1.25)
    bounds_buffer: float = 0.04
    checkpoint_every: int = 250
    snapshot_every: int = 0
    eval_data: Optional[str] = None
    eval_episodes: Optional[int] = None
    eval_seed: int = 0
    limit_episodes: Optional[int] = None
    resume: Optional[str] = None
    vector_lr: Optional[float] = None    # lr of the vector token's tensors (default: lr)
    progress: bool = True
    # Architecture (the policy file records all of it).
    architecture: str = ARCH_IMAGINE2ACT
    embedding_dim: int = 48
    num_heads: int = 4
    nhist: int = 3
    backbone_width: int = 8
    backbone_layers: tuple = (1, 1, 1, 1)
    vl_attention_layers: int = 1
    gripper_context_layers: int = 2
    cross_attn_layers: int = 2
    self_attn_layers: int = 2
    rotation_self_attn_layers: int = 1
    position_self_attn_layers: int = 1
    lang_attention_layers: int = 1
    fps_factor: int = 5


def policy_config(o: TrainOptions, image_size: int, instruction_shape, bounds) -> PolicyConfig:
    cfg = PolicyConfig(
        architecture=o.architecture, embedding_dim=o.embedding_dim, num_heads=o.num_heads,
        nhist=o.nhist, num_cameras=2, image_size=(image_size, image_size), use_instruction=True,
        instruction_tokens=int(instruction_shape[0]), instruction_dim=int(instruction_shape[1]),
        fps_factor=o.fps_factor, quaternion_order="xyzw", backbone_layers=tuple(o.backbone_layers),
        backbone_width=o.backbone_width, vl_attention_layers=o.vl_attention_layers,
        gripper_context_layers=o.gripper_context_layers, lang_attention_layers=o.lang_attention_layers,
        cross_attn_layers=o.cross_attn_layers, self_attn_layers=o.self_attn_layers,
        rotation_self_attn_layers=o.rotation_self_attn_layers,
        position_self_attn_layers=o.position_self_attn_layers,
        workspace_bounds=np.asarray(bounds, dtype=np.float64), train_timesteps=100,
        inference_steps=100)
    cfg.validate()
    return cfg


def setup_determinism(threads: int) -> None:
    torch.set_num_threads(int(threads))
    torch.use_deterministic_algorithms(True)


def training_step(params, cfg: PolicyConfig, batch: Dict[str, torch.Tensor], bounds: torch.Tensor,
                  pos_ac: torch.Tensor, rot_ac: torch.Tensor, o: TrainOptions):
    """Forward and losses of one batch; returns (total loss tensor, float terms)."""
    w = TrainingWeights(params, o.dropout)
    fixed = encode_batch(w, cfg, batch, bounds)
    x0 = target_internal(batch["target"], cfg, bounds)
    noise = torch.randn(x0.shape, dtype=torch.float32)
    t = torch.randint(0, cfg.train_timesteps, (x0.shape[0],), dtype=torch.int64)
    x_t = add_noise(x0, noise, t, pos_ac, rot_ac)
    pred = head(w, cfg, x_t, t, fixed)
    d = diffusion_loss(pred, noise, batch["target"][..., 7:8])
    total = d.total
    terms = {"diffusion": float(d.total), "position": float(d.position),
             "rotation": float(d.rotation), "openness": float(d.openness)}
    if o.soft_weight > 0:
        s = soft_pose_loss(x_t, pred, t, pos_ac, rot_ac, batch["edge_mask"], batch["gt_matrix"],
                           batch["t_obj_origin"], bounds, o.soft_rotation)
        if s is not None:
            total = total + o.soft_weight * s.total
            terms["soft"] = float(s.total)
            terms["soft_theta_median"] = float(s.theta.median())
            terms["soft_distance_median"] = float(s.distance.median())
    terms["total"] = float(total)
    terms["samples"] = int(x0.shape[0])
    return total, terms


class Progress:
    """A one-line progress bar on stderr, redrawn at most every `period` s."""

    def __init__(self, total: int, enabled: bool, period: float = 2.0, start: int = 0):
        self.total, self.enabled, self.period, self.first = total, enabled, period, start
        self.start = time.monotonic()
        self.last = 0.0

    def update(self, step: int, loss: float, extra: str = "", force: bool = False) -> None:
        now = time.monotonic()
        if not self.enabled or (not force and now - self.last < self.period):
            return
        self.last = now
        el = now - self.start
        rate = (step - self.first) / el if el > 0 else 0.0
        eta = (self.total - step) / rate if rate > 0 else float("inf")
        frac = step / max(self.total, 1)
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        sys.stderr.write(f"\r[{bar}] {step}/{self.total} {rate:.2f} it/s eta {eta / 60:.1f} min "
                         f"loss {loss:.4f} {extra}   ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _write_json(path: str, obj) -> None:
    with open(path + ".tmp", "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
    os.replace(path + ".tmp", path)


def train(o: TrainOptions, command: Optional[List[str]] = None) -> Dict:
    setup_determinism(o.threads)
    os.makedirs(o.out, exist_ok=True)
    wall0 = time.time()
    demos = load_demonstrations(o.data, o.limit_episodes, o.canonical_yaw)
    if o.bounds_file:
        bounds_np = np.load(o.bounds_file).astype(np.float64)
        if bounds_np.shape != (2, 3) or not np.all(np.isfinite(bounds_np)) or np.any(bounds_np[0] >= bounds_np[1]):
            raise ValueError(f"{o.bounds_file}: expected (2, 3) finite bounds with min < max, got {bounds_np}")
    else:
        bounds_np = workspace_bounds(demos, o.bounds_buffer)
    np.save(os.path.join(o.out, "bounds.npy"), bounds_np)
    cfg = policy_config(o, demos.image_size, demos.instructions.shape[1:], bounds_np)
    bounds = torch.tensor(bounds_np)
    pos_ac, rot_ac = schedule_tensors(schedules(cfg))

    sd = init_state_dict(cfg, o.seed)
    start_iter = 0
    opt_state = None
    if o.resume:
        fresh = sd
        sd, opt_state, start_iter = load_checkpoint(o.resume)
        if cfg.vector_token and not any(k.startswith(VECTOR_TOKEN) for k in sd):
            # An official-token policy continued as the vector-token variant.
            sd, opt_state = add_vector_token(sd, fresh, opt_state)
        if cfg.goal_anchor and not any(k.startswith(GOAL_ANCHOR) for k in sd):
            # A vector-token policy continued with goal anchors.
            sd, opt_state = add_goal_anchor(sd, fresh, opt_state)
    params = make_parameters(sd)
    optimizer = make_optimizer(params, o.lr, o.vector_lr)
    if opt_state:
        optimizer.load_state_dict(opt_state)
        for i, g in enumerate(optimizer.param_groups):   # the official resume resets the lr
            g["lr"] = o.lr if i < 2 or o.vector_lr is None else o.vector_lr
    torch.manual_seed(o.seed + start_iter)
    sampler = ChunkSampler(demos, cfg.nhist, o.chunks, o.seed + start_iter,
                           o.scale_range if o.augment else None, o.history_noise)

    history: Dict[str, List[float]] = {"step": []}
    progress = Progress(o.steps, o.progress, start=start_iter)
    ck_path = os.path.join(o.out, "checkpoint.pth")
    step = start_iter
    t_train0 = time.monotonic()
    step_times: List[float] = []
    stopped_by = "steps"
    while step < o.steps:
        if o.max_minutes is not None and (time.monotonic() - t_train0) / 60.0 >= o.max_minutes:
            stopped_by = "time budget"
            break
        t0 = time.monotonic()
        batch = sampler.batch()
        optimizer.zero_grad()
        total, terms = training_step(params, cfg, batch, bounds, pos_ac, rot_ac, o)
        if not math.isfinite(terms["total"]):
            raise FloatingPointError(f"step {step}: loss is {terms['total']} (terms {terms})")
        total.backward()
        optimizer.step()
        step += 1
        step_times.append(time.monotonic() - t0)
        history["step"].append(step)
        for k, v in terms.items():
            history.setdefault(k, []).append(v)
        progress.update(step, terms["total"], f"soft {terms.get('soft', 0):.3f}")
        if o.checkpoint_every and step % o.checkpoint_every == 0:
            save_checkpoint(ck_path, params, optimizer, step)
            _write_json(os.path.join(o.out, "history.json"), history)
        if o.snapshot_every and step % o.snapshot_every == 0:
            # Kept copies (the official ckpt_N.pth): ablations compare at equal steps.
            save_checkpoint(os.path.join(o.out, f"ckpt_{step}.pth"), params, optimizer, step)
    progress.update(step, history["total"][-1] if history["total"] else float("nan"), force=True)
    progress.close()
    save_checkpoint(ck_path, params, optimizer, step)
    _write_json(os.path.join(o.out, "history.json"), history)
    train_seconds = time.monotonic() - t_train0

    def tail_mean(k: str, n: int = 100) -> Optional[float]:
        v = history.get(k, [])
        return float(np.mean(v[-n:])) if v else None

    report = {
        "format": "i2a-training-report 1",
        "command": command,
        "config": config_to_dict(cfg),
        "training": {k: (list(v) if isinstance(v, tuple) else v)
                     for k, v in dataclasses.asdict(o).items()},
        "parameters": count_parameters(params),
        "data": dataset_summary(demos),
        "iterations": step, "start_iteration": start_iter, "stopped_by": stopped_by,
        "wall_seconds_training": train_seconds,
        "wall_seconds_total": None,
        "step_seconds": {"median": float(np.median(step_times)) if step_times else None,
                         "mean": float(np.mean(step_times)) if step_times else None,
                         "first": step_times[0] if step_times else None},
        "samples_per_step_mean": tail_mean("samples", len(history["step"]) or 1),
        "final_losses_mean_last_100_steps": {k: tail_mean(k) for k in
                                             ("total", "diffusion", "position", "rotation",
                                              "openness", "soft")},
        "environment": {"torch": torch.__version__, "numpy": np.__version__,
                        "threads": o.threads, "python": platform.python_version(),
                        "deterministic_algorithms": True},
        "checkpoint": "checkpoint.pth",
    }
    if history["step"]:
        report["loss_plot_backend"] = plot_losses(os.path.join(o.out, "loss.png"), history,
                                                  f"{cfg.architecture} F={cfg.embedding_dim} "
                                                  f"{demos.image_size}px, {step} steps")
    if o.eval_data:
        held = load_demonstrations(o.eval_data, o.eval_episodes, o.canonical_yaw)
        t0 = time.monotonic()
        report["held_out"] = evaluate(params, cfg, held, o.eval_seed)
        report["held_out"]["data"] = dataset_summary(held)
        report["held_out"]["seconds"] = time.monotonic() - t0
    report["wall_seconds_total"] = time.time() - wall0
    _write_json(os.path.join(o.out, "training_report.json"), report)
    return report
