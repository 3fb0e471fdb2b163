"""The policy file's metadata (SPEC section 2) from a PolicyConfig, and back.

build_metadata gives every one of the 46 keys with the Python type
policy_file.write_policy expects; config_from_metadata rebuilds the
PolicyConfig a file describes (used by --verify, so the reference runs on
exactly what the runtime will read).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from i2a_reference.config import CLIP_MEAN, CLIP_STD, PolicyConfig

from . import EXPORTER_NAME, EXPORTER_VERSION


def build_metadata(cfg: PolicyConfig, source_name: str, source_sha256: str,
                   bounds_buffer: float, bounds_source: str) -> dict:
    b = np.asarray(cfg.workspace_bounds, dtype=np.float64)
    return {
        "general.architecture": cfg.architecture,
        "general.exporter_version": f"{EXPORTER_NAME} {EXPORTER_VERSION}",
        "general.source_name": source_name,
        "general.source_sha256": source_sha256,
        "model.embedding_dim": cfg.embedding_dim,
        "model.num_heads": cfg.num_heads,
        "model.nhist": cfg.nhist,
        "model.num_cameras": cfg.num_cameras,
        "model.image_size": (cfg.image_size[0], cfg.image_size[1]),
        "model.use_instruction": cfg.use_instruction,
        "model.instruction_tokens": cfg.instruction_tokens,
        "model.instruction_dim": cfg.instruction_dim,
        "model.fps_factor": cfg.fps_factor,
        "model.rotation": cfg.rotation,
        "model.quaternion_order": cfg.quaternion_order,
        "model.relative": cfg.relative,
        "model.transformation_token": cfg.transformation_token,
        "backbone.type": "clip_rn50",
        "backbone.layers": tuple(cfg.backbone_layers),
        "backbone.width": cfg.backbone_width,
        "backbone.bn_folded": True,
        "backbone.rgb_mean": CLIP_MEAN,
        "backbone.rgb_std": CLIP_STD,
        "fpn.out_level": "res3",
        # Layers the runtime runs: none without instruction (the reader insists).
        "encoder.vl_attention_layers": cfg.vl_attention_layers if cfg.use_instruction else 0,
        "encoder.gripper_context_layers": cfg.gripper_context_layers,
        "head.lang_attention_layers": cfg.lang_attention_layers if cfg.use_instruction else 0,
        "head.cross_attn_layers": cfg.cross_attn_layers,
        "head.self_attn_layers": cfg.self_attn_layers,
        "head.rotation_self_attn_layers": cfg.rotation_self_attn_layers,
        "head.position_self_attn_layers": cfg.position_self_attn_layers,
        "workspace.bounds": tuple(float(v) for v in b.reshape(-1)),
        "workspace.bounds_buffer": float(bounds_buffer),
        "workspace.bounds_source": bounds_source,
        "diffusion.train_timesteps": cfg.train_timesteps,
        "diffusion.inference_steps": cfg.inference_steps,
        "diffusion.prediction_type": cfg.prediction_type,
        "diffusion.variance_type": cfg.variance_type,
        "diffusion.clip_sample": cfg.clip_sample,
        "diffusion.clip_sample_range": float(cfg.clip_sample_range),
        "diffusion.position.beta_schedule": cfg.position_beta_schedule,
        "diffusion.position.beta_start": float(cfg.position_beta_start),
        "diffusion.position.beta_end": float(cfg.position_beta_end),
        "diffusion.rotation.beta_schedule": cfg.rotation_beta_schedule,
        "diffusion.rotation.beta_start": float(cfg.rotation_beta_start),
        "diffusion.rotation.beta_end": float(cfg.rotation_beta_end),
    }


def config_from_metadata(m: Mapping) -> PolicyConfig:
    cfg = PolicyConfig(
        architecture=m["general.architecture"], embedding_dim=int(m["model.embedding_dim"]),
        num_heads=int(m["model.num_heads"]), nhist=int(m["model.nhist"]),
        num_cameras=int(m["model.num_cameras"]),
        image_size=tuple(int(v) for v in m["model.image_size"]),
        use_instruction=bool(m["model.use_instruction"]),
        instruction_tokens=int(m["model.instruction_tokens"]),
        instruction_dim=int(m["model.instruction_dim"]), fps_factor=int(m["model.fps_factor"]),
        rotation=m["model.rotation"], quaternion_order=m["model.quaternion_order"],
        relative=bool(m["model.relative"]),
        backbone_layers=tuple(int(v) for v in m["backbone.layers"]),
        backbone_width=int(m["backbone.width"]),
        vl_attention_layers=int(m["encoder.vl_attention_layers"]),
        gripper_context_layers=int(m["encoder.gripper_context_layers"]),
        lang_attention_layers=int(m["head.lang_attention_layers"]),
        cross_attn_layers=int(m["head.cross_attn_layers"]),
        self_attn_layers=int(m["head.self_attn_layers"]),
        rotation_self_attn_layers=int(m["head.rotation_self_attn_layers"]),
        position_self_attn_layers=int(m["head.position_self_attn_layers"]),
        workspace_bounds=np.asarray(m["workspace.bounds"], dtype=np.float64).reshape(2, 3),
        train_timesteps=int(m["diffusion.train_timesteps"]),
        inference_steps=int(m["diffusion.inference_steps"]),
        prediction_type=m["diffusion.prediction_type"], variance_type=m["diffusion.variance_type"],
        clip_sample=bool(m["diffusion.clip_sample"]),
        clip_sample_range=float(m["diffusion.clip_sample_range"]),
        position_beta_schedule=m["diffusion.position.beta_schedule"],
        position_beta_start=float(m["diffusion.position.beta_start"]),
        position_beta_end=float(m["diffusion.position.beta_end"]),
        rotation_beta_schedule=m["diffusion.rotation.beta_schedule"],
        rotation_beta_start=float(m["diffusion.rotation.beta_start"]),
        rotation_beta_end=float(m["diffusion.rotation.beta_end"]),
    )
    cfg.validate()
    return cfg
