"""Attention building blocks of the policy (policy doc section 6), eval mode.

Sequences are sequence-first, (n, B, F), as the reference computes them, so
that every matrix product sees the same shapes and strides and the results
are bit-exact. `w` is a Weights view; `p` a key prefix ending in '.'.

- mha: in_proj -> q*head_dim^-0.5 -> optional rotary on q and k -> heads ->
  softmax(q k^T) v -> out_proj. Like the reference it projects with one
  matrix product when query, key and value are equal, with two when only key
  and value are, else with three.
- adaln(x, t): x * (1 + scale) + shift, (scale, shift) = Linear(SiLU(t)).
- relative_cross_attention: LayerNorm(query + MHA(AdaLN?(query), value)).
- feedforward: x = AdaLN?(x); LayerNorm(x + Linear2(ReLU(Linear1(x)))).
- parallel_attention: post-norm language cross-attention (+ optional 4F FFN).
  Its dropout (official training: 0.1 on the attention probabilities, the
  attention residual, after the FFN's ReLU and after its second Linear) runs
  only when the weights view sets `dropout_p`; relative attention and
  feed-forward layers have none.
"""

from __future__ import annotations

from typing import Optional, Tuple

import torch
import torch.nn.functional as F

from .position_encodings import embed_rotary

LN_EPS = 1e-5


def layer_norm(x: torch.Tensor, w, p: str) -> torch.Tensor:
    return F.layer_norm(x, (x.shape[-1],), w(p + "weight"), w(p + "bias"), LN_EPS)


def linear(x: torch.Tensor, w, p: str) -> torch.Tensor:
    return F.linear(x, w(p + "weight"), w(p + "bias"))


def _dropout(x: torch.Tensor, w) -> torch.Tensor:
    """Dropout of the ParallelAttention layers: only a training view sets
    `dropout_p` (inference never drops)."""
    p = float(getattr(w, "dropout_p", 0.0))
    return F.dropout(x, p, True) if p > 0.0 else x


def mha(query: torch.Tensor, key: torch.Tensor, value: torch.Tensor, w, p: str,
        num_heads: int, rotary: Optional[Tuple[torch.Tensor, torch.Tensor]] = None,
        attn_dropout: bool = False) -> torch.Tensor:
    tgt_len, bsz, embed = query.shape
    head_dim = embed // num_heads
    in_w, in_b = w(p + "in_proj_weight"), w(p + "in_proj_bias")
    if torch.equal(query, key) and torch.equal(key, value):
        q, k, v = F.linear(query, in_w, in_b).chunk(3, dim=-1)
    elif torch.equal(key, value):
        q = F.linear(query, in_w[:embed, :], in_b[:embed])
        k, v = F.linear(key, in_w[embed:, :], in_b[embed:]).chunk(2, dim=-1)
    else:
        q = F.linear(query, in_w[:embed, :], in_b[:embed])
        k = F.linear(key, in_w[embed:2 * embed, :], in_b[embed:2 * embed])
        v = F.linear(value, in_w[2 * embed:, :], in_b[2 * embed:])
    q = q * (float(head_dim) ** -0.5)
    if rotary is not None:
        qp, kp = rotary
        q = embed_rotary(q.transpose(0, 1), qp[..., 0], qp[..., 1]).transpose(0, 1)
        k = embed_rotary(k.transpose(0, 1), kp[..., 0], kp[..., 1]).transpose(0, 1)
    q = q.contiguous().view(tgt_len, bsz * num_heads, head_dim).transpose(0, 1)
    k = k.contiguous().view(-1, bsz * num_heads, head_dim).transpose(0, 1)
    v = v.contiguous().view(-1, bsz * num_heads, head_dim).transpose(0, 1)
    weights = F.softmax(torch.bmm(q, k.transpose(1, 2)), dim=-1)
    if attn_dropout:
        weights = _dropout(weights, w)
    out = torch.bmm(weights, v)
    out = out.transpose(0, 1).contiguous().view(tgt_len, bsz, embed)
    return F.linear(out, w(p + "out_proj.weight"), w(p + "out_proj.bias"))


def adaln(x: torch.Tensor, t: torch.Tensor, w, p: str) -> torch.Tensor:
    """x (n, B, F), t (B, F)."""
    scale, shift = F.linear(F.silu(t), w(p + "modulation.1.weight"),
                            w(p + "modulation.1.bias")).chunk(2, dim=-1)
    return x * (1 + scale.unsqueeze(0)) + shift.unsqueeze(0)


def relative_cross_attention(query, value, w, p: str, num_heads: int, t=None,
                             query_pos=None, value_pos=None) -> torch.Tensor:
    q_in = adaln(query, t, w, p + "adaln.") if t is not None else query
    rotary = None if query_pos is None else (query_pos, value_pos)
    out = mha(q_in, value, value, w, p + "multihead_attn.", num_heads, rotary)
    return layer_norm(query + out, w, p + "norm.")


def feedforward(x, w, p: str, t=None) -> torch.Tensor:
    if t is not None:
        x = adaln(x, t, w, p + "adaln.")
    out = linear(F.relu(linear(x, w, p + "linear1.")), w, p + "linear2.")
    return layer_norm(x + out, w, p + "norm.")


def cross_attention_module(query, value, w, p: str, layers: int, num_heads: int, t=None,
                           query_pos=None, value_pos=None) -> torch.Tensor:
    """FFWRelativeCrossAttentionModule; returns the last layer's output."""
    for i in range(layers):
        query = relative_cross_attention(query, value, w, f"{p}attn_layers.{i}.", num_heads,
                                         t, query_pos, value_pos)
        query = feedforward(query, w, f"{p}ffw_layers.{i}.", t)
    return query


def self_attention_module(query, w, p: str, layers: int, num_heads: int, t=None,
                          query_pos=None) -> torch.Tensor:
    """FFWRelativeSelfAttentionModule: keys/values are the un-modulated query."""
    for i in range(layers):
        query = relative_cross_attention(query, query, w, f"{p}attn_layers.{i}.", num_heads,
                                         t, query_pos, query_pos)
        query = feedforward(query, w, f"{p}ffw_layers.{i}.", t)
    return query


def parallel_attention(seq1, seq2, w, p: str, num_heads: int, apply_ffn: bool,
                       seq1_sem_pos=None) -> torch.Tensor:
    """One ParallelAttention layer, cross-attention seq1 -> seq2 only.

    seq1 (B, S1, F), seq2 (B, S2, F), batch-first like the reference's API;
    sem_pos is added to the query only (keys are seq2, which has none).
    """
    q1 = seq1 if seq1_sem_pos is None else seq1 + seq1_sem_pos
    out = mha(q1.transpose(0, 1), seq2.transpose(0, 1), seq2.transpose(0, 1), w,
              p + "cross_12.", num_heads, attn_dropout=True).transpose(0, 1)
    seq1 = layer_norm(seq1 + _dropout(out, w), w, p + "norm_12.")
    if apply_ffn:
        ffn = linear(_dropout(F.relu(linear(seq1, w, p + "ffn_12.0.")), w), w, p + "ffn_12.3.")
        seq1 = layer_norm(seq1 + _dropout(ffn, w), w, p + "norm_122.")
    return seq1
