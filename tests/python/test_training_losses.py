"""The training objective against hand-computed values on tiny batches.

Diffusion term: 30 * L1(position noise) + 10 * L1(rotation noise) + BCE.
Soft pose consistency term (lambda 2.0, k 10, tau_r 0.1 rad, tau_t 0.01 m):
pairs built in world units through the same conversions the training step
uses (keypose -> normalised 6D target -> add_noise -> the x0 estimate from a
perfect noise prediction), with a known deviation from T_obj: at, below and
above each threshold the loss is the sigmoid of the hand-computed value.
The paper-intent default scores an exact object-consistent pair as zero
deviation; the official quaternion order does not.
"""

import math
import os
import sys
import unittest

import numpy as np
import torch

import i2a_test_support as sup  # noqa: F401  (paths, one thread)

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_reference.config import PolicyConfig  # noqa: E402
from i2a_reference.schedules import schedules  # noqa: E402
from i2a_training.losses import (COS_EPS, add_noise, diffusion_loss, predict_x0,  # noqa: E402
                                 schedule_tensors, soft_pose_loss)
from i2a_training.model import target_internal  # noqa: E402

BOUNDS = np.array([[-0.3, -0.6, 0.6], [0.7, 0.6, 1.5]])


def sig(x):
    return 1.0 / (1.0 + math.exp(-x))


def rot(axis, angle):
    a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def quat_xyzw(m):
    """Rotation matrix -> unit quaternion x y z w (Shepperd, float64)."""
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2
    y = math.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2
    z = math.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2
    x = math.copysign(x, m[2, 1] - m[1, 2])
    y = math.copysign(y, m[0, 2] - m[2, 0])
    z = math.copysign(z, m[1, 0] - m[0, 1])
    return np.array([x, y, z, w])


def pose8(p, r, open_=1.0):
    return np.concatenate([p, quat_xyzw(r), [open_]])


class Case:
    """Start/end keypose pairs as one batch of 2-frame chunks, with a perfect
    noise prediction so that the x0 estimate is the target itself."""

    def __init__(self, pairs, t_obj, t_values, self_pairs=()):
        self.cfg = PolicyConfig(workspace_bounds=BOUNDS)
        self.bounds = torch.tensor(BOUNDS)
        self.pos_ac, self.rot_ac = schedule_tensors(schedules(self.cfg))
        poses, edges, targets = [], [], []
        for start, end in pairs:
            poses += [start, end]
            edges += [1.0, 2.0]
            targets += [t_obj, t_obj]
        for one in self_pairs:
            poses.append(one)
            edges.append(3.0)
            targets.append(t_obj)
        self.target = torch.tensor(np.stack(poses)[:, None], dtype=torch.float32)
        self.edge = torch.tensor(edges)
        self.t_obj = torch.tensor(np.stack(targets), dtype=torch.float32)
        x0 = target_internal(self.target, self.cfg, self.bounds)
        gen = torch.Generator().manual_seed(5)
        self.noise = torch.randn(x0.shape, generator=gen)
        self.t = torch.tensor([t_values[i % len(t_values)] for i in range(len(poses))])
        self.x_t = add_noise(x0, self.noise, self.t, self.pos_ac, self.rot_ac)
        self.pred = torch.cat([self.noise, torch.zeros(x0.shape[:2] + (1,))], -1)

    def soft(self, mode="intent", gt=None):
        gt = self.t_obj if gt is None else gt
        return soft_pose_loss(self.x_t, self.pred, self.t, self.pos_ac, self.rot_ac, self.edge,
                              gt, self.t_obj, self.bounds, mode)


def t_matrix(r, p):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, p
    return m


START_P = np.array([0.12, -0.08, 0.95])
START_R = rot([1, 0.2, 0], 3.0)            # roughly top-down, as the world's grasps
R_OBJ = rot([0.1, -0.2, 1.0], 0.7)
P_OBJ = np.array([0.15, 0.1, 0.01])
T_OBJ = t_matrix(R_OBJ, P_OBJ)
THETA_FLOOR = math.acos(1 - COS_EPS)


def consistent_end(r_dev=np.eye(3), p_dev=np.zeros(3)):
    """End pose with R_hat = r_dev R_obj and p_hat = p_obj + p_dev."""
    r_hat = r_dev @ R_OBJ
    return r_hat @ START_R, r_hat @ START_P + P_OBJ + p_dev


class DiffusionLoss(unittest.TestCase):
    def test_hand_computed(self):
        pred = torch.zeros(2, 1, 10)
        noise = torch.zeros(2, 1, 9)
        pred[0, 0, :3] = torch.tensor([0.3, -0.3, 0.0])   # |.| mean = 0.6 / 6 = 0.1
        pred[1, 0, 3:9] = 0.5                             # mean = 3.0 / 12 = 0.25
        pred[:, 0, 9] = torch.tensor([2.0, -1.0])
        openness = torch.tensor([[[1.0]], [[1.0]]])
        bce = (math.log(1 + math.exp(-2.0)) + math.log(1 + math.exp(1.0))) / 2
        d = diffusion_loss(pred, noise, openness)
        self.assertAlmostEqual(float(d.position), 0.1, places=6)
        self.assertAlmostEqual(float(d.rotation), 0.25, places=6)
        self.assertAlmostEqual(float(d.openness), bce, places=6)
        self.assertAlmostEqual(float(d.total), 30 * 0.1 + 10 * 0.25 + bce, places=5)

    def test_x0_estimate_inverts_add_noise(self):
        c = Case([(pose8(START_P, START_R), pose8(*reversed(consistent_end())))], T_OBJ, [0, 50, 99])
        x0 = target_internal(c.target, c.cfg, c.bounds)
        back = torch.cat([predict_x0(c.x_t[..., :3], c.noise[..., :3], c.t, c.pos_ac),
                          predict_x0(c.x_t[..., 3:], c.noise[..., 3:], c.t, c.rot_ac)], -1)
        np.testing.assert_allclose(back.numpy(), x0.numpy(), atol=2e-5)


class SoftPoseLoss(unittest.TestCase):
    def _case(self, r_dev=np.eye(3), p_dev=np.zeros(3), t_values=(3, 40)):
        r_e, p_e = consistent_end(r_dev, p_dev)
        return Case([(pose8(START_P, START_R, 1.0), pose8(p_e, r_e, 0.0))], T_OBJ, list(t_values))

    def test_exact_pair_is_zero_deviation_by_default(self):
        s = self._case().soft("intent")
        self.assertEqual(s.pairs, 1)
        self.assertAlmostEqual(float(s.theta[0]), THETA_FLOOR, delta=2e-3)
        self.assertLess(float(s.distance[0]), 2e-4)
        want = sig(10 * (THETA_FLOOR - 0.1)) + sig(10 * (0 - 0.01))   # 0.2717 + 0.4750
        self.assertAlmostEqual(float(s.total), want, places=3)

    def test_official_quaternion_order_is_not_zero(self):
        s = self._case().soft("official")
        self.assertGreater(float(s.theta[0]), 0.3)
        self.assertGreater(float(s.distance[0]), 0.05)
        self.assertGreater(float(s.total), 0.2717 + 0.4750 + 0.3)

    def test_official_equals_intent_when_start_and_end_rotations_agree(self):
        # Doc §4.2: the two agree only when R_e = R_s (then both R_hat = I).
        c = Case([(pose8(START_P, START_R), pose8(START_P + [0.1, 0, 0], START_R))],
                 t_matrix(np.eye(3), [0.1, 0, 0]), [7])
        a, b = c.soft("intent"), c.soft("official")
        self.assertAlmostEqual(float(a.theta[0]), float(b.theta[0]), delta=2e-3)
        self.assertAlmostEqual(float(a.distance[0]), float(b.distance[0]), delta=2e-4)

    def test_rotation_at_below_above_threshold(self):
        for angle in (0.05, 0.1, 0.2):
            with self.subTest(theta=angle):
                s = self._case(r_dev=rot([0.3, 1, -0.2], angle)).soft()
                self.assertAlmostEqual(float(s.theta[0]), angle, delta=2e-3)
                want = sig(10 * (angle - 0.1)) + sig(10 * (0 - 0.01))
                self.assertAlmostEqual(float(s.total), want, delta=5e-3)
        self.assertAlmostEqual(sig(10 * (0.1 - 0.1)), 0.5)

    def test_translation_at_below_above_threshold(self):
        for dist in (0.005, 0.01, 0.03):
            with self.subTest(d=dist):
                s = self._case(p_dev=np.array([0.6, -0.8, 0.0]) * dist).soft()
                self.assertAlmostEqual(float(s.distance[0]), dist, delta=3e-4)
                want = sig(10 * (THETA_FLOOR - 0.1)) + sig(10 * (dist - 0.01))
                self.assertAlmostEqual(float(s.total), want, delta=3e-3)

    def test_pairs_follow_edge_mask_and_self_pairs(self):
        # Two 2-frame chunks and one 1-frame chunk: pairs (0,1), (2,3), (4,4).
        r_e, p_e = consistent_end()
        far_r, far_p = consistent_end(rot([0, 0, 1], 0.2), np.array([0.03, 0, 0]))
        c = Case([(pose8(START_P, START_R), pose8(p_e, r_e)),
                  (pose8(START_P, START_R), pose8(far_p, far_r))], T_OBJ, [10, 20, 30],
                 self_pairs=[pose8(START_P, START_R)])
        s = c.soft()
        self.assertEqual(s.pairs, 3)
        self.assertLess(float(s.distance[0]), 3e-4)
        self.assertAlmostEqual(float(s.theta[1]), 0.2, delta=2e-3)
        # A self-pair has T_hat = I: theta = angle of R_obj, d = |p_obj|.
        self.assertAlmostEqual(float(s.theta[2]), 0.7, delta=2e-3)
        self.assertAlmostEqual(float(s.distance[2]), float(np.linalg.norm(P_OBJ)), delta=3e-4)
        per = [sig(10 * (float(a) - 0.1)) + sig(10 * (float(b) - 0.01))
               for a, b in zip(s.theta, s.distance)]
        self.assertAlmostEqual(float(s.total), sum(per) / 3, places=5)

    def test_unequal_starts_and_ends_is_an_error(self):
        c = self._case()
        c.edge = torch.tensor([1.0, 0.0])
        with self.assertRaisesRegex(ValueError, "1 chunk starts but 0 ends"):
            c.soft()

    def test_gradient_reaches_the_prediction(self):
        c = self._case(p_dev=np.array([0.02, 0, 0]))
        c.pred.requires_grad_(True)
        s = c.soft()
        s.total.backward()
        g = c.pred.grad
        self.assertGreater(float(g[..., :9].abs().sum()), 0.0)
        self.assertEqual(float(g[..., 9].abs().sum()), 0.0)   # openness takes no part


if __name__ == "__main__":
    unittest.main()
