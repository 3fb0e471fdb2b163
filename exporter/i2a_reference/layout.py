"""Tensor layouts: the official checkpoint's, and the policy file's.

`checkpoint_layout(cfg)` lists every tensor of the official PyTorch module's
state dict (names without `module.`, in registration order, which is the
order `state_dict()` yields) with its shape, its kind (what a random
initialiser or a checker needs to know) and its fate in the policy file:

  keep  copied bit for bit
  fold  a backbone conv followed by BatchNorm: the file holds the folded
        conv weight and a new bias (model_format/SPEC.md section 3.1)
  bn    a BatchNorm tensor consumed by the fold, not in the file
  drop  stored by training but never used by the policy (SPEC section 3.2)

`policy_layout(cfg)` is the resulting file tensor list, in file order: the
state-dict order with each folded conv's bias right after its weight, then
the four noise schedules.

Shapes of the backbone's attention pool depend on CLIP settings the policy
never uses; they are `None` (any shape) unless given.
"""

from __future__ import annotations

from typing import Iterator, List, Mapping, NamedTuple, Optional, Tuple

from .config import ConfigError, PolicyConfig

BACKBONE = "encoder.backbone."
FPN = "encoder.feature_pyramid."
FPN_LEVEL = 2  # 'res3': the only FPN output the policy reads
SCHEDULE_TENSORS = ("diffusion.position.betas", "diffusion.position.alphas_cumprod",
                    "diffusion.rotation.betas", "diffusion.rotation.alphas_cumprod")


class Spec(NamedTuple):
    name: str
    shape: Optional[Tuple[int, ...]]   # None: any shape (attnpool only)
    kind: str    # weight | bias | norm_weight | bn_mean | bn_var | bn_count
    fate: str    # keep | fold | bn | drop


def _linear(name: str, out: int, inp: int, fate: str = "keep", bias: bool = True) -> List[Spec]:
    s = [Spec(f"{name}.weight", (out, inp), "weight", fate)]
    if bias:
        s.append(Spec(f"{name}.bias", (out,), "bias", fate))
    return s


def _norm(name: str, n: int, fate: str = "keep") -> List[Spec]:
    return [Spec(f"{name}.weight", (n,), "norm_weight", fate),
            Spec(f"{name}.bias", (n,), "bias", fate)]


def _conv_bn(conv: str, bn: str, out: int, inp: int, k: int) -> List[Spec]:
    return [Spec(f"{conv}.weight", (out, inp, k, k), "weight", "fold"),
            Spec(f"{bn}.weight", (out,), "norm_weight", "bn"),
            Spec(f"{bn}.bias", (out,), "bias", "bn"),
            Spec(f"{bn}.running_mean", (out,), "bn_mean", "bn"),
            Spec(f"{bn}.running_var", (out,), "bn_var", "bn"),
            Spec(f"{bn}.num_batches_tracked", (), "bn_count", "bn")]


def _mha(name: str, f: int, fate: str) -> List[Spec]:
    return [Spec(f"{name}.in_proj_weight", (3 * f, f), "weight", fate),
            Spec(f"{name}.in_proj_bias", (3 * f,), "bias", fate),
            *_linear(f"{name}.out_proj", f, f, fate)]


def backbone_blocks(cfg: PolicyConfig) -> Iterator[Tuple[str, int, int, int, bool]]:
    """(prefix, inplanes, planes, stride, has_downsample) of every bottleneck."""
    w = cfg.backbone_width
    inplanes = w
    for stage, blocks in enumerate(cfg.backbone_layers):
        planes = w * (2 ** stage)
        for b in range(blocks):
            stride = 2 if (stage > 0 and b == 0) else 1
            down = b == 0 and (stride > 1 or inplanes != planes * 4)
            yield f"{BACKBONE}layer{stage + 1}.{b}.", inplanes, planes, stride, down
            inplanes = planes * 4


def fpn_in_channels(cfg: PolicyConfig) -> List[int]:
    w = cfg.backbone_width
    return [w, 4 * w, 8 * w, 16 * w, 32 * w]


def _backbone(cfg: PolicyConfig, attnpool: Optional[Mapping[str, Tuple[int, ...]]]) -> List[Spec]:
    w = cfg.backbone_width
    s = (_conv_bn(f"{BACKBONE}conv1", f"{BACKBONE}bn1", w // 2, 3, 3)
         + _conv_bn(f"{BACKBONE}conv2", f"{BACKBONE}bn2", w // 2, w // 2, 3)
         + _conv_bn(f"{BACKBONE}conv3", f"{BACKBONE}bn3", w, w // 2, 3))
    for p, inp, planes, _, down in backbone_blocks(cfg):
        s += _conv_bn(f"{p}conv1", f"{p}bn1", planes, inp, 1)
        s += _conv_bn(f"{p}conv2", f"{p}bn2", planes, planes, 3)
        s += _conv_bn(f"{p}conv3", f"{p}bn3", planes * 4, planes, 1)
        if down:
            s += _conv_bn(f"{p}downsample.0", f"{p}downsample.1", planes * 4, inp, 1)
    for n in ATTNPOOL_KEYS:
        shape = None if attnpool is None else tuple(attnpool[n])
        kind = "bias" if n.endswith(".bias") else "weight"
        s.append(Spec(f"{BACKBONE}attnpool.{n}", shape, kind, "drop"))
    return s


ATTNPOOL_KEYS = ("positional_embedding", "k_proj.weight", "k_proj.bias", "q_proj.weight",
                 "q_proj.bias", "v_proj.weight", "v_proj.bias", "c_proj.weight", "c_proj.bias")


def attnpool_shapes(width: int, spacial: int = 7, output_dim: int = 1024) -> dict:
    """Shapes of CLIP's AttentionPool2d for stem width w (embed dim 32w)."""
    e = 32 * width
    return {"positional_embedding": (spacial * spacial + 1, e),
            "k_proj.weight": (e, e), "k_proj.bias": (e,), "q_proj.weight": (e, e),
            "q_proj.bias": (e,), "v_proj.weight": (e, e), "v_proj.bias": (e,),
            "c_proj.weight": (output_dim, e), "c_proj.bias": (output_dim,)}


def _fpn(cfg: PolicyConfig) -> List[Spec]:
    f = cfg.embedding_dim
    s: List[Spec] = []
    for i, c in enumerate(fpn_in_channels(cfg)):
        fate = "keep" if i >= FPN_LEVEL else "drop"
        s += [Spec(f"{FPN}inner_blocks.{i}.0.weight", (f, c, 1, 1), "weight", fate),
              Spec(f"{FPN}inner_blocks.{i}.0.bias", (f,), "bias", fate)]
    for i in range(5):
        fate = "keep" if i == FPN_LEVEL else "drop"
        s += [Spec(f"{FPN}layer_blocks.{i}.0.weight", (f, f, 3, 3), "weight", fate),
              Spec(f"{FPN}layer_blocks.{i}.0.bias", (f,), "bias", fate)]
    return s


def _rel_attention_module(name: str, f: int, layers: int, adaln: bool) -> List[Spec]:
    s: List[Spec] = []
    for i in range(layers):
        p = f"{name}.attn_layers.{i}"
        s += _mha(f"{p}.multihead_attn", f, "keep") + _norm(f"{p}.norm", f)
        if adaln:
            s += _linear(f"{p}.adaln.modulation.1", 2 * f, f)
    for i in range(layers):
        p = f"{name}.ffw_layers.{i}"
        s += _linear(f"{p}.linear1", f, f) + _linear(f"{p}.linear2", f, f) + _norm(f"{p}.norm", f)
        if adaln:
            s += _linear(f"{p}.adaln.modulation.1", 2 * f, f)
    return s


def _parallel_attention(name: str, f: int, layers: int, fate: str, ffn_fate: str,
                        ffn_present: bool = True) -> List[Spec]:
    s: List[Spec] = []
    for i in range(layers):
        p = f"{name}.0.layers.{i}"
        s += _mha(f"{p}.cross_12", f, fate) + _norm(f"{p}.norm_12", f, fate)
        if ffn_present:
            s += (_linear(f"{p}.ffn_12.0", 4 * f, f, ffn_fate)
                  + _linear(f"{p}.ffn_12.3", f, 4 * f, ffn_fate)
                  + _norm(f"{p}.norm_122", f, ffn_fate))
    return s


def checkpoint_layout(cfg: PolicyConfig,
                      attnpool: Optional[Mapping[str, Tuple[int, ...]]] = None) -> List[Spec]:
    f = cfg.embedding_dim
    instr = "keep" if cfg.use_instruction else "drop"
    s = _backbone(cfg, attnpool) + _fpn(cfg)
    s += [Spec("encoder.curr_gripper_embed.weight", (cfg.nhist, f), "weight", "keep")]
    s += _rel_attention_module("encoder.gripper_context_head", f, cfg.gripper_context_layers, False)
    s += [Spec("encoder.goal_gripper_embed.weight", (1, f), "weight", "drop")]
    s += _linear("encoder.instruction_encoder", f, cfg.instruction_dim, instr)
    s += _parallel_attention("encoder.vl_attention", f, cfg.vl_attention_layers, instr, instr,
                             cfg.vl_attention_ffn)
    if cfg.transformation_token:
        s += _linear("encoder.transform_scalar_encoder.0", f, 1)
        s += _linear("encoder.transform_scalar_encoder.2", f, f)
        s += _linear("encoder.transform_len_agg", 1, 12)
    if cfg.vector_token:
        s += _linear("encoder.transform_vector_encoder.0", f, 12)
        s += _linear("encoder.transform_vector_encoder.2", f, f)
    h = "prediction_head."
    s += _linear(f"{h}traj_encoder", f, 9)
    if cfg.goal_anchor:
        s += _linear(f"{h}goal_anchor_encoder", f, 3 * cfg.nhist)
    s += _linear(f"{h}time_emb.1", f, f) + _linear(f"{h}time_emb.3", f, f)
    s += _linear(f"{h}curr_gripper_emb.0", f, cfg.gripper_tokens * f)
    s += _linear(f"{h}curr_gripper_emb.2", f, f)
    # The head's language layer is applied without FFN: its FFN is dead weight.
    s += _parallel_attention(f"{h}traj_lang_attention", f, cfg.lang_attention_layers, instr, "drop")
    s += _rel_attention_module(f"{h}cross_attn", f, cfg.cross_attn_layers, True)
    s += _rel_attention_module(f"{h}self_attn", f, cfg.self_attn_layers, True)
    s += _linear(f"{h}rotation_proj", f, f)
    s += _rel_attention_module(f"{h}rotation_self_attn", f, cfg.rotation_self_attn_layers, True)
    s += _linear(f"{h}rotation_predictor.0", f, f) + _linear(f"{h}rotation_predictor.2", 6, f)
    s += _linear(f"{h}position_proj", f, f)
    s += _rel_attention_module(f"{h}position_self_attn", f, cfg.position_self_attn_layers, True)
    s += _linear(f"{h}position_predictor.0", f, f) + _linear(f"{h}position_predictor.2", 3, f)
    s += _linear(f"{h}openess_predictor.0", f, f) + _linear(f"{h}openess_predictor.2", 1, f)
    return s


def policy_layout(cfg: PolicyConfig) -> List[Tuple[str, Tuple[int, ...]]]:
    """(name, shape) of every tensor of the policy file, in file order."""
    out: List[Tuple[str, Tuple[int, ...]]] = []
    for spec in checkpoint_layout(cfg):
        if spec.fate == "keep":
            out.append((spec.name, spec.shape))
        elif spec.fate == "fold":
            out.append((spec.name, spec.shape))
            out.append((spec.name[: -len("weight")] + "bias", (spec.shape[0],)))
    t = cfg.train_timesteps
    out += [(n, (t,)) for n in SCHEDULE_TENSORS]
    return out


def bn_prefix_for_conv(conv_weight_name: str) -> str:
    """'...conv2.weight' -> '...bn2.'; '...downsample.0.weight' -> '...downsample.1.'."""
    stem = conv_weight_name[: -len("weight")]
    if stem.endswith("downsample.0."):
        return stem[: -len("0.")] + "1."
    head, _, tail = stem[:-1].rpartition(".")
    if not tail.startswith("conv"):
        raise ValueError(f"not a backbone conv: {conv_weight_name}")
    return f"{head}.bn{tail[len('conv'):]}." if head else f"bn{tail[len('conv'):]}."


def check_state_dict(state_dict: Mapping, cfg: PolicyConfig) -> None:
    """Every key known, every needed key present, every shape and dtype right.

    Tensors the policy drops may be absent (a user may have stripped them);
    everything the policy reads must be there.
    """
    layout = checkpoint_layout(cfg)
    known = {s.name: s for s in layout}
    unexpected = [k for k in state_dict if k not in known]
    if unexpected:
        more = f" (and {len(unexpected) - 1} more)" if len(unexpected) > 1 else ""
        raise ConfigError(f"unexpected key '{unexpected[0]}'{more}: not part of the "
                          f"{cfg.architecture} policy with F={cfg.embedding_dim}, nhist={cfg.nhist}")
    missing = [s.name for s in layout if s.fate != "drop" and s.name not in state_dict]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise ConfigError(f"missing key '{missing[0]}'{more}")
    for s in layout:
        if s.name not in state_dict:
            continue
        v = state_dict[s.name]
        shape = tuple(int(d) for d in v.shape)
        if s.shape is not None and shape != s.shape:
            raise ConfigError(f"tensor '{s.name}': expected shape {s.shape}, got {shape}")
        dtype = str(getattr(v, "dtype", "")).replace("torch.", "")
        want = "int64" if s.kind == "bn_count" else "float32"
        if dtype != want:
            raise ConfigError(f"tensor '{s.name}': expected dtype {want}, got {dtype}")
