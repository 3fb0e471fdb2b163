"""The tiny training configuration and run the variant tests share
(test_training_vector_token, test_training_goal_anchor)."""

import os
import sys

import torch

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_training.train import TrainOptions, train  # noqa: E402

TINY = dict(embedding_dim=12, num_heads=2, nhist=3, backbone_width=2, backbone_layers=(1, 1, 1, 1),
            vl_attention_layers=1, gripper_context_layers=1, cross_attn_layers=1,
            self_attn_layers=1, rotation_self_attn_layers=1, position_self_attn_layers=1,
            lang_attention_layers=1, chunks=2, threads=1, progress=False,
            checkpoint_every=0, lr=1e-3)


def run(data, out, **kw):
    """Trains the tiny configuration (seed 3) with `kw` overriding it."""
    o = TrainOptions(data=data, out=out, seed=3, **{**TINY, **kw})
    report = train(o, ["test"])
    torch.set_num_threads(1)
    return report
