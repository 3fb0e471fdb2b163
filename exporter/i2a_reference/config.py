"""Hyper-parameters of one Imagine2Act / 3D Diffuser Actor policy.

`PolicyConfig` is the complete, explicit description the reference model and
the exporter work from. `infer_config(state_dict, **options)` fills in
everything the checkpoint's tensor shapes and key counts determine (embedding
dim F, nhist, every layer count, backbone layers and width, instruction dim,
transformation token or not, FFN presence) and takes the rest (which no
tensor reveals) as options with the paper's defaults.

Keys are state-dict names with the DistributedDataParallel prefix `module.`
already removed. Values only need a `.shape` (torch tensors or numpy arrays).
Every failure raises `ConfigError` with one line naming the key and what was
expected.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Mapping, Optional, Tuple

import numpy as np

ARCH_IMAGINE2ACT = "imagine2act"
ARCH_DIFFUSER_ACTOR = "diffuser_actor"
# This project's variant (not in the official code): the official
# transformation token plus a vector encoder of all 12 numbers at once,
# Linear(12, F) -> ReLU -> Linear(F, F), added to it (docs/training.md,
# "The vector token"). The official token's shared per-scalar encoder moves
# the token along nearly one direction for every translation component, so
# T_obj's translation reaches a small policy as about one number.
ARCH_IMAGINE2ACT_VECTOR_TOKEN = "imagine2act_vector_token"
# This project's second variant: the vector token plus goal anchors
# (docs/training.md, "Session 7: goal anchors"). Anchor i is where gripper
# state i would be after T_obj (R h + t, with this variant's gt_matrix about
# the world origin, not the official centroid convention); at every
# denoising step the noisy position's offsets to the nhist anchors go
# through one Linear(3 nhist, F), added to the trajectory token. The place
# is then a known offset from an anchor instead of a motion the policy must
# compose itself (the paper's object-action consistency, built into the
# input rather than only a loss). The Linear starts at zero, so a
# vector-token policy resumed as this variant starts as itself fed the
# origin-convention matrix (its token then sees another translation where
# the object turns: (I - R) c).
ARCH_IMAGINE2ACT_GOAL_ANCHOR = "imagine2act_goal_anchor"
ARCHITECTURES = (ARCH_IMAGINE2ACT, ARCH_DIFFUSER_ACTOR, ARCH_IMAGINE2ACT_VECTOR_TOKEN,
                 ARCH_IMAGINE2ACT_GOAL_ANCHOR)
# The vector encoder reads T_obj's translation multiplied by this (metres to
# decimetres, exact in float32): a move of 10-30 cm then spans about the
# range of R's entries.
VECTOR_TOKEN_TRANSLATION_SCALE = 10.0

# CLIP's image normalisation (openai/CLIP preprocessing), float32 at use.
CLIP_MEAN = (0.48145466, 0.4578275, 0.40821073)
CLIP_STD = (0.26862954, 0.26130258, 0.27577711)


class ConfigError(ValueError):
    """A checkpoint or option that fits no supported architecture."""


@dataclasses.dataclass
class PolicyConfig:
    architecture: str = ARCH_IMAGINE2ACT
    embedding_dim: int = 120
    num_heads: int = 8
    nhist: int = 3
    num_cameras: int = 2
    image_size: Tuple[int, int] = (256, 256)
    use_instruction: bool = True
    instruction_tokens: int = 53
    instruction_dim: int = 512
    fps_factor: int = 5
    rotation: str = "6D"
    quaternion_order: str = "xyzw"
    relative: bool = False
    backbone_layers: Tuple[int, int, int, int] = (3, 4, 6, 3)
    backbone_width: int = 64
    vl_attention_layers: int = 2
    vl_attention_ffn: bool = True
    gripper_context_layers: int = 3
    lang_attention_layers: int = 1
    cross_attn_layers: int = 2
    self_attn_layers: int = 4
    rotation_self_attn_layers: int = 2
    position_self_attn_layers: int = 2
    # (2, 3) float64 [[min xyz], [max xyz]] in metres, buffer already applied.
    workspace_bounds: Optional[np.ndarray] = None
    train_timesteps: int = 100
    inference_steps: int = 100
    prediction_type: str = "epsilon"
    variance_type: str = "fixed_small"
    clip_sample: bool = True
    clip_sample_range: float = 1.0
    position_beta_schedule: str = "scaled_linear"
    position_beta_start: float = 1e-4
    position_beta_end: float = 0.02
    rotation_beta_schedule: str = "squaredcos_cap_v2"
    rotation_beta_start: float = 1e-4
    rotation_beta_end: float = 0.02

    @property
    def transformation_token(self) -> bool:
        return self.architecture in (ARCH_IMAGINE2ACT, ARCH_IMAGINE2ACT_VECTOR_TOKEN,
                                     ARCH_IMAGINE2ACT_GOAL_ANCHOR)

    @property
    def vector_token(self) -> bool:
        """The official token plus the vector encoder (this project's variants)."""
        return self.architecture in (ARCH_IMAGINE2ACT_VECTOR_TOKEN, ARCH_IMAGINE2ACT_GOAL_ANCHOR)

    @property
    def goal_anchor(self) -> bool:
        """nhist goal-anchor tokens after the sampled context (this project's variant)."""
        return self.architecture == ARCH_IMAGINE2ACT_GOAL_ANCHOR

    @property
    def num_goal_anchor_tokens(self) -> int:
        return self.nhist if self.goal_anchor else 0

    @property
    def head_dim(self) -> int:
        return self.embedding_dim // self.num_heads

    @property
    def gripper_tokens(self) -> int:
        """Rows of adaln_gripper_feats: the history plus the transformation token."""
        return self.nhist + (1 if self.transformation_token else 0)

    @property
    def feature_size(self) -> Tuple[int, int]:
        """(h, w) of the FPN level 'res3' the policy uses: 1/8 of the image."""
        return (self.image_size[0] // 8, self.image_size[1] // 8)

    @property
    def num_context_tokens(self) -> int:
        h, w = self.feature_size
        return self.num_cameras * h * w

    @property
    def num_fps_tokens(self) -> int:
        return max(self.num_context_tokens // self.fps_factor, 1)

    def validate(self) -> None:
        """Checks every value the runtime relies on; raises ConfigError."""
        if self.architecture not in ARCHITECTURES:
            raise ConfigError("architecture: expected one of " +
                              ", ".join(f"'{a}'" for a in ARCHITECTURES) +
                              f", got '{self.architecture}'")
        f = self.embedding_dim
        if f <= 0 or f % 6 != 0:
            raise ConfigError(f"embedding_dim: expected a positive multiple of 6 "
                              f"(3D rotary code), got {f}")
        if self.num_heads <= 0 or f % self.num_heads != 0:
            raise ConfigError(f"num_heads: embedding_dim {f} is not divisible by "
                              f"{self.num_heads} heads")
        if f < 4:
            raise ConfigError(f"embedding_dim: {f} too small for the sinusoidal code")
        for name in ("nhist", "num_cameras", "instruction_tokens", "instruction_dim",
                     "fps_factor", "backbone_width", "train_timesteps",
                     "inference_steps"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name}: expected >= 1, got {getattr(self, name)}")
        if self.backbone_width % 2 != 0:
            raise ConfigError(f"backbone_width: expected an even stem width, got "
                              f"{self.backbone_width}")
        if len(self.backbone_layers) != 4 or min(self.backbone_layers) < 1:
            raise ConfigError(f"backbone_layers: expected 4 stages of >= 1 block, got "
                              f"{tuple(self.backbone_layers)}")
        h, w = self.image_size
        if h < 32 or w < 32 or h % 32 or w % 32:
            raise ConfigError(f"image_size: expected multiples of 32, got {h}x{w}")
        if self.rotation != "6D":
            raise ConfigError(f"rotation: only '6D' is supported, got '{self.rotation}'")
        if self.quaternion_order not in ("xyzw", "wxyz"):
            raise ConfigError(f"quaternion_order: expected 'xyzw' or 'wxyz', got "
                              f"'{self.quaternion_order}'")
        if self.train_timesteps % self.inference_steps != 0:
            raise ConfigError(f"inference_steps: {self.inference_steps} does not divide "
                              f"train_timesteps {self.train_timesteps}")
        for name in ("gripper_context_layers", "cross_attn_layers", "self_attn_layers",
                     "rotation_self_attn_layers", "position_self_attn_layers"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name}: expected >= 1 layer, got {getattr(self, name)}")
        # Without instruction the language layers are never run (a checkpoint
        # may still hold them; the policy file then records 0).
        for name in ("vl_attention_layers", "lang_attention_layers"):
            low = 1 if self.use_instruction else 0
            if int(getattr(self, name)) < low:
                raise ConfigError(f"{name}: expected >= {low} layer(s), got {getattr(self, name)}")
        if self.prediction_type != "epsilon" or self.variance_type != "fixed_small":
            raise ConfigError("diffusion: only epsilon prediction with fixed_small "
                              "variance is supported")
        if self.workspace_bounds is not None:
            b = np.asarray(self.workspace_bounds, dtype=np.float64)
            if b.shape != (2, 3):
                raise ConfigError(f"workspace_bounds: expected shape (2, 3), got {b.shape}")
            if not np.all(np.isfinite(b)):
                raise ConfigError("workspace_bounds: values must be finite")
            if not np.all(b[0] < b[1]):
                raise ConfigError(f"workspace_bounds: expected min < max on every axis, "
                                  f"got min {b[0].tolist()} max {b[1].tolist()}")


def _shape(state_dict: Mapping, key: str) -> Tuple[int, ...]:
    if key not in state_dict:
        raise ConfigError(f"missing key '{key}': the checkpoint is not an "
                          f"Imagine2Act / 3D Diffuser Actor policy")
    return tuple(int(d) for d in state_dict[key].shape)


def _count_indices(state_dict: Mapping, prefix: str) -> int:
    """Number of sub-modules `prefix{i}.` (i = 0..n-1); gaps are an error."""
    pat = re.compile(re.escape(prefix) + r"(\d+)\.")
    found = set()
    for k in state_dict:
        m = pat.match(k)
        if m:
            found.add(int(m.group(1)))
    if not found:
        return 0
    if found != set(range(len(found))):
        raise ConfigError(f"keys '{prefix}N.*': indices {sorted(found)} are not 0..{len(found) - 1}")
    return len(found)


def _layers(state_dict: Mapping, module: str, attn: str = "attn_layers") -> int:
    n = _count_indices(state_dict, f"{module}.{attn}.")
    m = _count_indices(state_dict, f"{module}.ffw_layers.")
    if n == 0:
        raise ConfigError(f"missing keys '{module}.{attn}.0.*'")
    if n != m:
        raise ConfigError(f"'{module}': {n} attention layers but {m} feed-forward layers")
    return n


def infer_config(state_dict: Mapping, *, num_heads: int = 8, num_cameras: int = 2,
                 image_size: Tuple[int, int] = (256, 256), use_instruction: bool = True,
                 instruction_tokens: int = 53, fps_factor: int = 5, steps: int = 100,
                 inference_steps: Optional[int] = None, rotation: str = "6D",
                 quaternion_order: str = "xyzw", relative: bool = False,
                 workspace_bounds=None, check_layout: bool = True) -> PolicyConfig:
    """Infers a PolicyConfig from a state dict (keys without `module.`)."""
    if any(k.startswith("module.") for k in state_dict):
        raise ConfigError("keys still carry the 'module.' prefix; strip it first")
    f = _shape(state_dict, "prediction_head.traj_encoder.weight")
    if len(f) != 2 or f[1] != 9:
        raise ConfigError(f"'prediction_head.traj_encoder.weight': expected (F, 9) "
                          f"(xyz + 6D rotation), got {f}")
    F = f[0]
    nh = _shape(state_dict, "encoder.curr_gripper_embed.weight")
    if len(nh) != 2 or nh[1] != F:
        raise ConfigError(f"'encoder.curr_gripper_embed.weight': expected (nhist, {F}), got {nh}")
    nhist = nh[0]

    has_token = any(k.startswith("encoder.transform_scalar_encoder.") or
                    k.startswith("encoder.transform_len_agg.") for k in state_dict)
    has_vector = any(k.startswith("encoder.transform_vector_encoder.") for k in state_dict)
    if has_vector and not has_token:
        raise ConfigError("'encoder.transform_vector_encoder.*' without the official token's "
                          "'encoder.transform_scalar_encoder.*' / 'encoder.transform_len_agg.*'")
    has_anchor = "prediction_head.goal_anchor_encoder.weight" in state_dict
    if has_anchor and not has_vector:
        raise ConfigError("'prediction_head.goal_anchor_encoder.weight' without the vector token's "
                          "'encoder.transform_vector_encoder.*'")
    arch = (ARCH_IMAGINE2ACT_GOAL_ANCHOR if has_anchor else
            ARCH_IMAGINE2ACT_VECTOR_TOKEN if has_vector else ARCH_IMAGINE2ACT) if has_token \
        else ARCH_DIFFUSER_ACTOR
    g = _shape(state_dict, "prediction_head.curr_gripper_emb.0.weight")
    tokens = nhist + (1 if has_token else 0)
    if g != (F, tokens * F):
        raise ConfigError(
            f"'prediction_head.curr_gripper_emb.0.weight': expected ({F}, {tokens * F}) "
            f"for {arch} (nhist {nhist}{' + transformation token' if has_token else ''}), got {g}")

    rot = _shape(state_dict, "prediction_head.rotation_predictor.2.weight")
    if rot[0] != 6:
        raise ConfigError(f"'prediction_head.rotation_predictor.2.weight': {rot[0]} outputs; "
                          f"only the 6D rotation parametrisation (6) is supported")
    if any(".self_attn_layers." in k or ".cross_attn_layers." in k
           for k in state_dict if k.startswith("prediction_head.")):
        raise ConfigError("the head interleaves language cross-attention (lang_enhanced); "
                          "not supported")

    width = _shape(state_dict, "encoder.backbone.conv3.weight")[0]
    stem = _shape(state_dict, "encoder.backbone.conv1.weight")
    if stem != (width // 2, 3, 3, 3):
        raise ConfigError(f"'encoder.backbone.conv1.weight': expected ({width // 2}, 3, 3, 3) "
                          f"for stem width {width}, got {stem}")
    blayers = tuple(_count_indices(state_dict, f"encoder.backbone.layer{i}.") for i in (1, 2, 3, 4))
    if min(blayers) < 1:
        raise ConfigError(f"backbone: blocks per stage {blayers}; every stage needs >= 1 block")

    # Instruction tensors are unused (and may be absent) when the policy runs
    # without instruction; the metadata then keeps the CLIP defaults.
    instr_dim, vl, lang, vl_ffn = 512, 0, 0, [True]
    if use_instruction or "encoder.instruction_encoder.weight" in state_dict:
        instr = _shape(state_dict, "encoder.instruction_encoder.weight")
        if len(instr) != 2 or instr[0] != F:
            raise ConfigError(f"'encoder.instruction_encoder.weight': expected ({F}, D), got {instr}")
        instr_dim = instr[1]
    if use_instruction or any(k.startswith("encoder.vl_attention.") for k in state_dict):
        vl = _count_indices(state_dict, "encoder.vl_attention.0.layers.")
        if vl == 0:
            raise ConfigError("missing keys 'encoder.vl_attention.0.layers.0.*'")
        vl_ffn = [f"encoder.vl_attention.0.layers.{i}.ffn_12.0.weight" in state_dict
                  for i in range(vl)]
        if any(vl_ffn) != all(vl_ffn):
            raise ConfigError("'encoder.vl_attention.0.layers.*.ffn_12': present in some layers only")
    if use_instruction or any(k.startswith("prediction_head.traj_lang_attention.") for k in state_dict):
        lang = _count_indices(state_dict, "prediction_head.traj_lang_attention.0.layers.")
        if lang == 0:
            raise ConfigError("missing keys 'prediction_head.traj_lang_attention.0.layers.0.*'")

    cfg = PolicyConfig(
        architecture=arch, embedding_dim=F, num_heads=int(num_heads), nhist=nhist,
        num_cameras=int(num_cameras), image_size=(int(image_size[0]), int(image_size[1])),
        use_instruction=bool(use_instruction), instruction_tokens=int(instruction_tokens),
        instruction_dim=instr_dim, fps_factor=int(fps_factor), rotation=rotation,
        quaternion_order=quaternion_order, relative=bool(relative),
        backbone_layers=blayers, backbone_width=width,
        vl_attention_layers=vl, vl_attention_ffn=all(vl_ffn),
        gripper_context_layers=_layers(state_dict, "encoder.gripper_context_head"),
        lang_attention_layers=lang,
        cross_attn_layers=_layers(state_dict, "prediction_head.cross_attn"),
        self_attn_layers=_layers(state_dict, "prediction_head.self_attn"),
        rotation_self_attn_layers=_layers(state_dict, "prediction_head.rotation_self_attn"),
        position_self_attn_layers=_layers(state_dict, "prediction_head.position_self_attn"),
        workspace_bounds=None if workspace_bounds is None
        else np.asarray(workspace_bounds, dtype=np.float64).reshape(2, 3),
        train_timesteps=int(steps),
        inference_steps=int(steps if inference_steps is None else inference_steps),
    )
    cfg.validate()
    if check_layout:
        from .layout import check_state_dict  # local import: layout imports config
        check_state_dict(state_dict, cfg)
    return cfg


def config_to_dict(cfg: PolicyConfig) -> dict:
    """JSON-friendly dict of every field (bounds as nested lists)."""
    d = dataclasses.asdict(cfg)
    d["image_size"] = list(cfg.image_size)
    d["backbone_layers"] = list(cfg.backbone_layers)
    if cfg.workspace_bounds is not None:
        d["workspace_bounds"] = np.asarray(cfg.workspace_bounds, dtype=np.float64).tolist()
    return d


def config_from_dict(d: Mapping) -> PolicyConfig:
    fields = {f.name for f in dataclasses.fields(PolicyConfig)}
    kw = {k: v for k, v in d.items() if k in fields}
    if "image_size" in kw:
        kw["image_size"] = tuple(int(v) for v in kw["image_size"])
    if "backbone_layers" in kw:
        kw["backbone_layers"] = tuple(int(v) for v in kw["backbone_layers"])
    if kw.get("workspace_bounds") is not None:
        kw["workspace_bounds"] = np.asarray(kw["workspace_bounds"], dtype=np.float64)
    cfg = PolicyConfig(**kw)
    cfg.validate()
    return cfg
