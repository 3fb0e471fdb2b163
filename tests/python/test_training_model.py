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
  of the same tensors is unaffected by both;
- chunks (doc §2.2): frames 5c ... 5c+4, edge masks 1/0/2 and 3 alone,
  keyframe history clamped at frame 0 across chunk boundaries, and the
  scale-and-crop augmentation (doc §2.4) on a known image.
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
from i2a_training.data import (chunk_frames, crop_params, edge_mask,  # noqa: E402
                               history_indices, scale_and_crop)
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


class Chunks(unittest.TestCase):
    def test_frames_edges_history(self):
        self.assertEqual(chunk_frames(6, 0), [0, 1, 2, 3, 4])
        self.assertEqual(chunk_frames(6, 1), [5])
        self.assertEqual(edge_mask(5).tolist(), [1, 0, 0, 0, 2])
        self.assertEqual(edge_mask(2).tolist(), [1, 2])
        self.assertEqual(edge_mask(1).tolist(), [3])
        self.assertEqual(history_indices(0, 3), [0, 0, 0])
        self.assertEqual(history_indices(1, 3), [0, 0, 1])
        self.assertEqual(history_indices(5, 3), [3, 4, 5])   # crosses the chunk boundary

    def test_scale_and_crop(self):
        img = torch.arange(16.0).view(1, 1, 4, 4)
        self.assertTrue(torch.equal(scale_and_crop(img, 1.0, 0, 0), img))
        up = scale_and_crop(img, 2.0, 1, 2)               # 8x8 nearest, crop at (1, 2)
        self.assertTrue(torch.equal(up, img.repeat_interleave(2, 2).repeat_interleave(2, 3)[..., 1:5, 2:6]))
        down = scale_and_crop(img, 0.75, 0, 0)            # 3x3, reflect-padded right/bottom
        self.assertEqual(tuple(down.shape), (1, 1, 4, 4))
        self.assertTrue(torch.equal(down[..., 3, :3], down[..., 1, :3]))
        self.assertTrue(torch.equal(down[..., :3, 3], down[..., :3, 1]))
        import numpy as np
        rng = np.random.Generator(np.random.PCG64(0))
        for _ in range(50):
            scale, top, left = crop_params(rng, 96, (0.75, 1.25))
            self.assertTrue(0.75 <= scale <= 1.25)
            self.assertLessEqual(top, max(int(96 * scale), 96) - 96)
            self.assertLessEqual(left, max(int(96 * scale), 96) - 96)
        self.assertIsNone(crop_params(rng, 96, None))


if __name__ == "__main__":
    unittest.main()
