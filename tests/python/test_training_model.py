"""Initialisation, optimiser groups and the training-mode view (doc §5-§6).

- every parameter in exactly one AdamW group; weight decay 0 exactly for
  names containing 'bias' (in_proj_bias included), 5e-4 for the rest
  (LayerNorm weights and embeddings included); BatchNorm buffers in none;
- initialisation: AdaLN output Linear zero, attention in_proj Xavier-uniform
  with zero biases, feed-forward Linear weights Xavier-uniform, FPN convs
  Kaiming-uniform (a = 1) with zero bias, each bottleneck's bn3 weight zero;
  the same seed gives the same tensors;
- training mode: BatchNorm uses batch statistics and updates the running
  ones; dropout acts in the ParallelAttention layers only, and an eval view
  of the same tensors is unaffected by both.
"""

import math
import os
import sys
import unittest

import torch

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_reference.attention import parallel_attention, relative_cross_attention  # noqa: E402
from i2a_reference.backbone import conv_bn  # noqa: E402
from i2a_reference.config import PolicyConfig  # noqa: E402
from i2a_reference.layout import checkpoint_layout  # noqa: E402
from i2a_reference.weights import Weights  # noqa: E402
from i2a_training.model import (TrainingWeights, init_state_dict, is_buffer,  # noqa: E402
                                make_optimizer, make_parameters, optimizer_groups)

CFG = PolicyConfig(embedding_dim=12, num_heads=2, nhist=2, image_size=(32, 32), instruction_dim=16,
                   backbone_layers=(1, 1, 1, 1), backbone_width=2, vl_attention_layers=1,
                   gripper_context_layers=1, cross_attn_layers=1, self_attn_layers=1,
                   rotation_self_attn_layers=1, position_self_attn_layers=1)


class Initialisation(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.sd = init_state_dict(CFG, seed=3)

    def test_layout_without_attention_pool(self):
        want = [s.name for s in checkpoint_layout(CFG) if ".attnpool." not in s.name]
        self.assertEqual(list(self.sd), want)

    def test_rules(self):
        sd = self.sd
        for name, t in sd.items():
            if ".adaln.modulation.1." in name:
                self.assertEqual(float(t.abs().max()), 0.0, name)
            if name.endswith(("in_proj_bias", "out_proj.bias")):
                self.assertEqual(float(t.abs().max()), 0.0, name)
            if name.endswith(("in_proj_weight", ".linear1.weight", ".linear2.weight")):
                bound = math.sqrt(6.0 / (t.shape[0] + t.shape[1]))
                self.assertLessEqual(float(t.abs().max()), bound, name)
                self.assertGreater(float(t.abs().max()), 0.5 * bound, name)
            if name.startswith("encoder.feature_pyramid.") and name.endswith(".bias"):
                self.assertEqual(float(t.abs().max()), 0.0, name)
            if name.endswith(".bn3.weight") and ".layer" in name:
                self.assertEqual(float(t.abs().max()), 0.0, name)
            if name.endswith("running_var"):
                self.assertTrue(torch.equal(t, torch.ones_like(t)), name)
        fpn = sd["encoder.feature_pyramid.layer_blocks.2.0.weight"]
        fan_in = fpn.shape[1] * 9
        self.assertLessEqual(float(fpn.abs().max()), math.sqrt(3.0 / fan_in) + 1e-7)  # gain 1 (a = 1)
        self.assertEqual(float(sd["encoder.backbone.bn1.weight"].min()), 1.0)

    def test_same_seed_same_tensors(self):
        again = init_state_dict(CFG, seed=3)
        other = init_state_dict(CFG, seed=4)
        self.assertTrue(all(torch.equal(self.sd[k], again[k]) for k in self.sd))
        self.assertFalse(torch.equal(self.sd["prediction_head.traj_encoder.weight"],
                                     other["prediction_head.traj_encoder.weight"]))


class OptimiserGroups(unittest.TestCase):
    def test_groups(self):
        params = make_parameters(init_state_dict(CFG, seed=0))
        groups = optimizer_groups(params, 1e-4)
        ids = {id(p): n for n, p in params.items()}
        g0 = [ids[id(p)] for p in groups[0]["params"]]
        g1 = [ids[id(p)] for p in groups[1]["params"]]
        self.assertEqual(groups[0]["weight_decay"], 0.0)
        self.assertEqual(groups[1]["weight_decay"], 5e-4)
        self.assertEqual(sorted(g0 + g1), sorted(n for n in params if not is_buffer(n)))
        self.assertTrue(all("bias" in n for n in g0))
        self.assertTrue(all("bias" not in n for n in g1))
        self.assertIn("encoder.vl_attention.0.layers.0.cross_12.in_proj_bias", g0)
        self.assertIn("encoder.vl_attention.0.layers.0.norm_12.weight", g1)   # LayerNorm decayed
        self.assertIn("encoder.curr_gripper_embed.weight", g1)               # embedding decayed
        self.assertFalse(any(n.endswith("running_mean") for n in g0 + g1))
        opt = make_optimizer(params, 2e-4)
        self.assertIsInstance(opt, torch.optim.AdamW)
        self.assertEqual([g["lr"] for g in opt.param_groups], [2e-4, 2e-4])
        self.assertEqual(opt.defaults["betas"], (0.9, 0.999))
        self.assertEqual(opt.defaults["eps"], 1e-8)


class TrainingMode(unittest.TestCase):
    def setUp(self):
        self.params = make_parameters(init_state_dict(CFG, seed=1))
        torch.manual_seed(0)

    def test_batchnorm_batch_statistics(self):
        conv = "encoder.backbone.conv1."
        x = torch.randn(4, 3, 8, 8) * 3 + 2
        before = self.params["encoder.backbone.bn1.running_mean"].clone()
        y = conv_bn(x, TrainingWeights(self.params), conv, stride=2, padding=1)
        # Batch statistics: each channel has mean ~0 and variance ~1 (weight 1, bias 0).
        self.assertLess(float(y.mean((0, 2, 3)).abs().max()), 1e-5)
        self.assertLess(float((y.var((0, 2, 3), unbiased=False) - 1).abs().max()), 1e-3)
        after = self.params["encoder.backbone.bn1.running_mean"]
        self.assertFalse(torch.equal(before, after))                       # momentum update
        z = conv_bn(x, Weights(self.params), conv, stride=2, padding=1)    # eval: running stats
        self.assertGreater(float(z.mean((0, 2, 3)).abs().max()), 1e-2)
        self.assertTrue(torch.equal(after, self.params["encoder.backbone.bn1.running_mean"]))

    def test_dropout_only_in_parallel_attention(self):
        seq1, seq2 = torch.randn(3, 5, 12), torch.randn(3, 7, 12)
        p = "encoder.vl_attention.0.layers.0."
        ev = parallel_attention(seq1, seq2, Weights(self.params), p, 2, True)
        tr = TrainingWeights(self.params, dropout_p=0.1)
        a = parallel_attention(seq1, seq2, tr, p, 2, True)
        b = parallel_attention(seq1, seq2, tr, p, 2, True)
        self.assertFalse(torch.equal(a, b))
        self.assertFalse(torch.equal(a, ev))
        off = parallel_attention(seq1, seq2, TrainingWeights(self.params, 0.0), p, 2, True)
        self.assertTrue(torch.equal(off, ev))
        q, v = torch.randn(4, 3, 12), torch.randn(6, 3, 12)
        r = "encoder.gripper_context_head.attn_layers.0."
        self.assertTrue(torch.equal(relative_cross_attention(q, v, tr, r, 2),
                                    relative_cross_attention(q, v, Weights(self.params), r, 2)))


if __name__ == "__main__":
    unittest.main()
