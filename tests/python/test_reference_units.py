"""Unit checks of the reference's building blocks on synthetic data (fresh
clone, no ../shared): FPS tie/NaN rules against a plain loop, rotation
conversions, schedules, the sampler's t = 0 rule, config inference errors,
input validation, and the random-policy generator against the layout."""

import dataclasses
import math
import unittest

import numpy as np
import torch

import i2a_test_support  # noqa: F401  (sys.path, torch threads)
from i2a_reference.config import ConfigError, PolicyConfig, infer_config
from i2a_reference.fps import farthest_point_sampling
from i2a_reference.layout import (attnpool_shapes, bn_prefix_for_conv, checkpoint_layout,
                                  policy_layout)
from i2a_reference.model import InputError, check_inputs
from i2a_reference.random_policy import random_inputs, random_state_dict
from i2a_reference.rotations import (matrix_to_ortho6d, matrix_to_quaternion, normalise_quat,
                                     ortho6d_to_matrix, quaternion_to_matrix)
from i2a_reference.sampler import ddpm_step
from i2a_reference.schedules import betas_for, inference_timesteps, schedules


def fps_plain(points, n):
    """dgl's CPU kernel transcribed as scalar loops (the test oracle)."""
    out = []
    for cloud in np.asarray(points, dtype=np.float64):
        npts, dim = cloud.shape
        dist = [0.0] * npts
        idx = 0
        res = [idx]
        for i in range(n - 1):
            best, best_val = 0, -1.0
            for j in range(npts):
                d = 0.0
                for k in range(dim):
                    t = cloud[j, k] - cloud[idx, k]
                    d += t * t
                if i == 0 or dist[j] > d:
                    dist[j] = d
                if dist[j] > best_val:
                    best, best_val = j, dist[j]
            idx = best
            res.append(idx)
        out.append(res)
    return np.array(out, dtype=np.int64)


TINY = PolicyConfig(embedding_dim=24, num_heads=4, nhist=2, num_cameras=2, image_size=(64, 32),
                    instruction_tokens=5, instruction_dim=16, backbone_layers=(1, 2, 1, 1),
                    backbone_width=2, workspace_bounds=np.array([[-1.0, -1, 0], [1, 1, 2]]))


class Fps(unittest.TestCase):
    def test_matches_plain_loop_on_random_points(self):
        rng = np.random.default_rng(5)
        pts = rng.normal(size=(2, 60, 7))
        np.testing.assert_array_equal(farthest_point_sampling(pts, 12), fps_plain(pts, 12))

    def test_ties_pick_lowest_index(self):
        # Four corners of a square around the start point: all tie.
        pts = np.array([[[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1]]], dtype=np.float64)
        got = farthest_point_sampling(pts, 3)
        np.testing.assert_array_equal(got, fps_plain(pts, 3))
        self.assertEqual(got[0, 1], 1)

    def test_duplicates_and_all_zero(self):
        zeros = np.zeros((1, 6, 3))
        np.testing.assert_array_equal(farthest_point_sampling(zeros, 4), [[0, 0, 0, 0]])
        dup = np.array([[[1.0], [1.0], [5.0], [5.0]]])
        np.testing.assert_array_equal(farthest_point_sampling(dup, 4), fps_plain(dup, 4))

    def test_nan_never_picked(self):
        pts = np.array([[[0.0], [np.nan], [3.0], [1.0]]])
        got = farthest_point_sampling(pts, 3)
        self.assertNotIn(1, got[0].tolist()[1:])
        np.testing.assert_array_equal(got, fps_plain(pts, 3))

    def test_bad_count(self):
        with self.assertRaises(ValueError):
            farthest_point_sampling(np.zeros((1, 3, 2)), 4)


class Rotations(unittest.TestCase):
    def test_quaternion_6d_round_trip(self):
        q = normalise_quat(torch.randn(64, 4, generator=torch.Generator().manual_seed(1)))
        m = quaternion_to_matrix(q)
        np.testing.assert_allclose((m @ m.transpose(1, 2)).numpy(), np.broadcast_to(np.eye(3), (64, 3, 3)),
                                   atol=1e-6)
        back = matrix_to_quaternion(ortho6d_to_matrix(matrix_to_ortho6d(m)))
        # Same rotation: q or -q (no sign standardisation).
        dots = torch.abs((back * q).sum(-1))
        np.testing.assert_allclose(dots.numpy(), 1.0, atol=1e-6)

    def test_6d_is_columns(self):
        m = torch.arange(9, dtype=torch.float32).reshape(1, 3, 3)
        np.testing.assert_array_equal(matrix_to_ortho6d(m).numpy(), [[0, 3, 6, 1, 4, 7]])

    def test_degenerate_6d_is_finite(self):
        self.assertTrue(torch.isfinite(ortho6d_to_matrix(torch.zeros(1, 6))).all())


class Schedules(unittest.TestCase):
    def test_tables(self):
        s = schedules(dataclasses.replace(TINY, train_timesteps=50, inference_steps=10))
        pb, rb = s["diffusion.position.betas"], s["diffusion.rotation.betas"]
        self.assertEqual(pb.dtype, torch.float32)
        self.assertAlmostEqual(float(pb[0]), 1e-4, places=9)
        self.assertAlmostEqual(float(pb[-1]), 0.02, places=8)
        self.assertEqual(float(rb.max()), float(np.float32(0.999)))  # the cap, in float32
        ac = s["diffusion.rotation.alphas_cumprod"].double().numpy()
        self.assertTrue(np.all(np.diff(ac) < 0))

    def test_leading_spacing(self):
        np.testing.assert_array_equal(inference_timesteps(50, 10), [45, 40, 35, 30, 25, 20, 15, 10, 5, 0])
        np.testing.assert_array_equal(inference_timesteps(100, 100)[:3], [99, 98, 97])

    def test_unknown_schedule(self):
        with self.assertRaises(ValueError):
            betas_for("cosine_v9", 10, 1e-4, 0.02)

    def test_no_noise_at_t0_and_clipping(self):
        ac = schedules(TINY)["diffusion.position.alphas_cumprod"]
        x = torch.full((1, 2, 3), 5.0)
        eps = torch.zeros(1, 2, 3)
        prev, x0 = ddpm_step(eps, 0, -1, x, ac, None)
        self.assertTrue(torch.all(x0 == 1.0))           # clipped to the range
        prev2, _ = ddpm_step(eps, 0, -1, x, ac, torch.full((1, 2, 3), 100.0))
        self.assertTrue(torch.equal(prev, prev2))       # noise ignored at t = 0
        with self.assertRaises(ValueError):
            ddpm_step(eps, 5, 4, x, ac, None)


class ConfigInference(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.sd = random_state_dict(TINY, torch.Generator().manual_seed(3),
                                   attnpool_shapes(TINY.backbone_width, 2, 8))

    def test_infers_everything_shapes_fix(self):
        cfg = infer_config(self.sd, num_heads=4, image_size=(64, 32), instruction_tokens=5)
        for f in ("architecture", "embedding_dim", "nhist", "backbone_layers", "backbone_width",
                  "instruction_dim", "vl_attention_layers", "gripper_context_layers",
                  "cross_attn_layers", "self_attn_layers", "rotation_self_attn_layers",
                  "position_self_attn_layers", "lang_attention_layers"):
            self.assertEqual(getattr(cfg, f), getattr(TINY, f), f)

    def test_generator_follows_layout(self):
        names = [s.name for s in checkpoint_layout(TINY, attnpool_shapes(2, 2, 8))]
        self.assertEqual(list(self.sd), names)
        self.assertEqual(len(policy_layout(TINY)), len([n for n, _ in policy_layout(TINY)]))

    def test_heads_must_divide(self):
        with self.assertRaisesRegex(ConfigError, "num_heads"):
            infer_config(self.sd, num_heads=5)

    def test_f_multiple_of_6(self):
        with self.assertRaisesRegex(ConfigError, "multiple of 6"):
            dataclasses.replace(TINY, embedding_dim=20, num_heads=4).validate()

    def test_bn_names(self):
        self.assertEqual(bn_prefix_for_conv("encoder.backbone.layer2.0.downsample.0.weight"),
                         "encoder.backbone.layer2.0.downsample.1.")
        self.assertEqual(bn_prefix_for_conv("encoder.backbone.conv3.weight"), "encoder.backbone.bn3.")


class Inputs(unittest.TestCase):
    def setUp(self):
        self.x = random_inputs(TINY, torch.Generator().manual_seed(4), 2, 1)

    def test_valid(self):
        got = check_inputs(TINY, self.x)
        self.assertEqual(got["traj_len"], 1)

    def test_errors_name_the_input(self):
        bad = dict(self.x)
        bad["pcd_obs"] = bad["pcd_obs"].copy()
        bad["pcd_obs"][0, 0, 0, 0, 0] = math.nan
        with self.assertRaisesRegex(InputError, "pcd_obs.*NaN"):
            check_inputs(TINY, bad)
        bad = dict(self.x)
        bad["rgb_obs"] = bad["rgb_obs"][:, :1]
        with self.assertRaisesRegex(InputError, "rgb_obs.*shape"):
            check_inputs(TINY, bad)
        bad = dict(self.x)
        del bad["gt_matrix"]
        with self.assertRaisesRegex(InputError, "gt_matrix"):
            check_inputs(TINY, bad)
        bad = dict(self.x)
        bad["curr_gripper"] = bad["curr_gripper"].astype(np.float64)
        with self.assertRaisesRegex(InputError, "curr_gripper.*float32"):
            check_inputs(TINY, bad)


if __name__ == "__main__":
    unittest.main()
