"""i2a-train: train / evaluate / time a policy on the simulated world's
demonstrations, and count their hand-yaw labels (docs/training.md)."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from typing import List, Optional

import numpy as np
import torch

from .checkpoint import load_checkpoint
from .data import ChunkSampler, load_demonstrations
from .evaluate import evaluate
from .losses import ROTATION_MODES, schedule_tensors
from .model import init_state_dict, make_optimizer, make_parameters
from .train import TrainOptions, policy_config, setup_determinism, train, training_step

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXPORTER = os.path.join(REPO, "exporter", "i2a-export")


def _arch_args(p: argparse.ArgumentParser) -> None:
    d = TrainOptions()
    a = p.add_argument_group("architecture (defaults: the small configuration)")
    a.add_argument("--architecture", default=d.architecture, choices=["imagine2act", "diffuser_actor", "imagine2act_vector_token",
                                                                      "imagine2act_goal_anchor"],
                   help="diffuser_actor = without the transformation token; imagine2act_vector_token = "
                        "the official token plus a vector encoder of T_obj (this project's variant, "
                        "docs/training.md)")
    a.add_argument("--embedding-dim", type=int, default=d.embedding_dim)
    a.add_argument("--heads", type=int, default=d.num_heads)
    a.add_argument("--nhist", type=int, default=d.nhist)
    a.add_argument("--backbone-width", type=int, default=d.backbone_width)
    a.add_argument("--backbone-layers", type=int, nargs=4, default=list(d.backbone_layers))
    a.add_argument("--vl-layers", type=int, default=d.vl_attention_layers)
    a.add_argument("--gripper-layers", type=int, default=d.gripper_context_layers)
    a.add_argument("--cross-layers", type=int, default=d.cross_attn_layers)
    a.add_argument("--self-layers", type=int, default=d.self_attn_layers)
    a.add_argument("--branch-layers", type=int, default=d.rotation_self_attn_layers,
                   help="rotation and position self-attention layers each")
    a.add_argument("--lang-layers", type=int, default=d.lang_attention_layers)
    a.add_argument("--fps-factor", type=int, default=d.fps_factor)


def _train_args(p: argparse.ArgumentParser) -> None:
    d = TrainOptions()
    p.add_argument("--data", required=True, help="folder written by i2a-world demos")
    p.add_argument("--chunks", type=int, default=d.chunks, help="chunks per batch (official 16)")
    p.add_argument("--lr", type=float, default=d.lr, help="AdamW learning rate (official 1e-4)")
    p.add_argument("--vector-lr", type=float, default=None,
                   help="learning rate of the vector token's tensors (default: --lr)")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--threads", type=int, default=d.threads)
    p.add_argument("--soft-weight", type=float, default=d.soft_weight,
                   help="lambda of the soft pose loss (0 = the ablation without it)")
    p.add_argument("--soft-rotation", default=d.soft_rotation, choices=ROTATION_MODES,
                   help="intent: the paper's relative rotation (default); official: xyzw fed "
                        "to the real-part-first conversion, gt_matrix as target")
    p.add_argument("--dropout", type=float, default=d.dropout)
    p.add_argument("--no-augment", action="store_true", help="no scale-and-crop augmentation")
    p.add_argument("--limit-episodes", type=int, default=None)
    p.add_argument("--history-noise", type=float, default=0.0, metavar="M",
                   help="std (m) of Gaussian noise on the history's reached positions (closed-loop errors)")
    p.add_argument("--canonical-yaw", action="store_true",
                   help="hand yaw labels reduced by the fingers' and the object's symmetry "
                        "(training/i2a_training/canonical.py)")
    _arch_args(p)


def _options(a, **extra) -> TrainOptions:
    return TrainOptions(
        data=a.data, chunks=a.chunks, lr=a.lr, vector_lr=a.vector_lr, seed=a.seed, threads=a.threads,
        soft_weight=a.soft_weight, soft_rotation=a.soft_rotation, dropout=a.dropout,
        augment=not a.no_augment, limit_episodes=a.limit_episodes,
        canonical_yaw=a.canonical_yaw, history_noise=a.history_noise,
        architecture=a.architecture, embedding_dim=a.embedding_dim, num_heads=a.heads,
        nhist=a.nhist, backbone_width=a.backbone_width, backbone_layers=tuple(a.backbone_layers),
        vl_attention_layers=a.vl_layers, gripper_context_layers=a.gripper_layers,
        cross_attn_layers=a.cross_layers, self_attn_layers=a.self_layers,
        rotation_self_attn_layers=a.branch_layers, position_self_attn_layers=a.branch_layers,
        lang_attention_layers=a.lang_layers, fps_factor=a.fps_factor, **extra)


def export_command(checkpoint: str, out_dir: str, policy: str, cfg_dict: dict) -> List[str]:
    """The i2a-export call that freezes a checkpoint of this package."""
    h, w = cfg_dict["image_size"]
    return [sys.executable, EXPORTER, checkpoint, "-o", policy,
            "--bounds", os.path.join(out_dir, "bounds.npy"), "--bounds-buffer", "0",
            "--heads", str(cfg_dict["num_heads"]), "--cameras", str(cfg_dict["num_cameras"]),
            "--image-size", str(h), str(w), "--fps-factor", str(cfg_dict["fps_factor"]),
            "--steps", str(cfg_dict["train_timesteps"]), "--quaternion", cfg_dict["quaternion_order"],
            "--instruction-tokens", str(cfg_dict["instruction_tokens"]), "-q"]


def cmd_train(a, argv) -> int:
    o = _options(a, out=a.out, steps=a.steps, bounds_file=a.bounds, max_minutes=a.max_minutes,
                 checkpoint_every=a.checkpoint_every, snapshot_every=a.snapshot_every,
                 eval_data=a.eval_data,
                 eval_episodes=a.eval_episodes, eval_seed=a.eval_seed, resume=a.resume,
                 progress=not a.no_progress)
    command = ["training/i2a-train"] + list(argv)
    report = train(o, command)
    if a.export:
        cmd = export_command(os.path.join(a.out, "checkpoint.pth"), a.out, a.export, report["config"])
        subprocess.run(cmd, check=True)
        report["export_command"] = ["exporter/i2a-export"] + cmd[2:]
        report["policy_file"] = {"path": a.export, "bytes": os.path.getsize(a.export)}
        with open(os.path.join(a.out, "training_report.json"), "w") as f:
            json.dump(report, f, indent=1)
            f.write("\n")
    summary = {k: report[k] for k in ("iterations", "wall_seconds_training")}
    summary["final_losses"] = report["final_losses_mean_last_100_steps"]
    if "held_out" in report:
        h = report["held_out"]
        summary["held_out"] = {"position_m_median": h["position_m"]["median"],
                               "rotation_rad_median": h["rotation_rad"]["median"],
                               "openness_accuracy": h["openness_accuracy"]}
    print(json.dumps(summary, indent=1))
    return 0


def cmd_eval(a) -> int:
    setup_determinism(a.threads)
    sd, _, it = load_checkpoint(a.checkpoint)
    with open(a.report) as f:
        rep = json.load(f)
    from i2a_reference.config import config_from_dict
    cfg = config_from_dict(rep["config"])
    canonical = bool(rep.get("training", {}).get("canonical_yaw", False)) or a.canonical_yaw
    held = load_demonstrations(a.data, a.episodes, canonical)
    res = evaluate(sd, cfg, held, a.seed)
    res["iteration"] = it
    print(json.dumps(res, indent=1))
    return 0


def cmd_diagnose(a) -> int:
    """The place diagnosis of a checkpoint (diagnose.py), as JSON."""
    from . import diagnose
    setup_determinism(a.threads)
    sd, _, it = load_checkpoint(a.checkpoint)
    with open(a.report) as f:
        rep = json.load(f)
    from i2a_reference.config import config_from_dict
    cfg = config_from_dict(rep["config"])
    canonical = bool(rep.get("training", {}).get("canonical_yaw", False))
    held = load_demonstrations(a.data, a.episodes, canonical)
    train_demos = load_demonstrations(a.train_data, None, canonical) if a.train_data else held
    mean_pre = np.mean([e.action[diagnose.PRE_PLACE, :3] for e in train_demos.episodes], axis=0)
    res = {"iteration": it, "place_fit_train": diagnose.place_fit(train_demos),
           "place_fit_held_out": diagnose.place_fit(held)}
    if cfg.transformation_token:
        res["token"] = diagnose.collinearity(diagnose.token_jacobian(
            sd, np.stack([e.t_obj for e in held.episodes])))
        res["pre_place"] = diagnose.token_response(sd, cfg, held, mean_pre, seed=a.seed)
    print(json.dumps(res, indent=1))
    return 0


def cmd_bench(a) -> int:
    """Median seconds per training step of a configuration (warm steps only)."""
    setup_determinism(a.threads)
    o = _options(a)
    demos = load_demonstrations(a.data, a.limit_episodes or 20)
    from .data import workspace_bounds
    from i2a_reference.schedules import schedules
    b = workspace_bounds(demos)
    cfg = policy_config(o, demos.image_size, demos.instructions.shape[1:], b)
    params = make_parameters(init_state_dict(cfg, o.seed))
    opt = make_optimizer(params, o.lr)
    pos_ac, rot_ac = schedule_tensors(schedules(cfg))
    sampler = ChunkSampler(demos, cfg.nhist, o.chunks, o.seed, (0.75, 1.25) if o.augment else None)
    bounds = torch.tensor(b)
    times, samples = [], []
    torch.manual_seed(0)
    for i in range(a.warmup + a.repeat):
        t0 = time.monotonic()
        batch = sampler.batch()
        opt.zero_grad()
        loss, terms = training_step(params, cfg, batch, bounds, pos_ac, rot_ac, o)
        loss.backward()
        opt.step()
        if i >= a.warmup:
            times.append(time.monotonic() - t0)
            samples.append(terms["samples"])
    n = sum(v.numel() for k, v in params.items() if not k.endswith(("running_mean", "running_var", "num_batches_tracked")))
    print(json.dumps({"median_step_s": float(np.median(times)), "samples_mean": float(np.mean(samples)),
                      "median_s_per_sample": float(np.median(np.array(times) / np.array(samples))),
                      "parameters": int(n), "image_size": demos.image_size,
                      "config": {k: v for k, v in vars(a).items() if k not in ("func",)}}))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="i2a-train", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train a policy")
    _train_args(t)
    t.add_argument("--out", required=True, help="folder for checkpoint, report, curves")
    t.add_argument("--steps", type=int, default=1000)
    t.add_argument("--max-minutes", type=float, default=None, help="stop earlier at this wall time")
    t.add_argument("--checkpoint-every", type=int, default=250)
    t.add_argument("--snapshot-every", type=int, default=0, help="also keep ckpt_N.pth every N steps")
    t.add_argument("--eval-data", help="held-out demonstrations evaluated at the end")
    t.add_argument("--eval-episodes", type=int, default=None)
    t.add_argument("--eval-seed", type=int, default=0)
    t.add_argument("--resume", help="official checkpoint to continue from")
    t.add_argument("--bounds", help="workspace bounds .npy to use instead of the data's (a resumed "
                                    "run's own bounds.npy)")
    t.add_argument("--export", metavar="POLICY", help="also write this policy file with i2a-export")
    t.add_argument("--no-progress", action="store_true")
    e = sub.add_parser("eval", help="held-out errors of a checkpoint")
    e.add_argument("checkpoint")
    e.add_argument("--report", required=True, help="its training_report.json (for the config)")
    e.add_argument("--data", required=True)
    e.add_argument("--episodes", type=int, default=None)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--canonical-yaw", action="store_true",
                   help="score against canonical yaw labels (implied when the report's run used them)")
    e.add_argument("--threads", type=int, default=2)
    dg = sub.add_parser("diagnose", help="why a checkpoint does not place: the pre-place label against "
                                         "T_obj, what the transformation token carries (diagnose.py)")
    dg.add_argument("checkpoint")
    dg.add_argument("--report", required=True, help="its training_report.json (for the config)")
    dg.add_argument("--data", required=True, help="held-out demonstrations")
    dg.add_argument("--train-data", help="training demonstrations (the mean pre-place, the label fit)")
    dg.add_argument("--episodes", type=int, default=None)
    dg.add_argument("--seed", type=int, default=0)
    dg.add_argument("--threads", type=int, default=1)
    lb = sub.add_parser("labels", help="the expert's hand yaws against the canonical ones (canonical.py)")
    lb.add_argument("--data", required=True)
    b = sub.add_parser("bench", help="seconds per training step of a configuration")
    _train_args(b)
    b.add_argument("--warmup", type=int, default=3)
    b.add_argument("--repeat", type=int, default=8)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    a = build_parser().parse_args(argv)
    if a.command == "train":
        return cmd_train(a, argv)
    if a.command == "eval":
        return cmd_eval(a)
    if a.command == "diagnose":
        return cmd_diagnose(a)
    if a.command == "labels":
        from .canonical import label_statistics
        print(json.dumps(label_statistics(a.data), indent=1))
        return 0
    return cmd_bench(a)
