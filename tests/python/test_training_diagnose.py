"""The place diagnosis (training/i2a_training/diagnose.py).

- transformation_token is the reference encoder's token (doc §7.5): the same
  numbers as exporter/i2a_reference/encoder.py's Linear -> ReLU -> Linear ->
  length aggregation on a random tiny state dict;
- token_jacobian agrees with central finite differences;
- collinearity: with every ReLU active the token is affine in each scalar
  along one F-vector, so t_x and t_y are indistinguishable (|cos| = 1); with
  the ReLUs switching between t_x's and t_y's values they are not;
- place_fit: a pre-place built as T_obj (origin) times the grasp scores a
  zero residual, and the centroid translation alone does not when the grasp
  is away from the centroid and T_obj turns.
"""

import math
import os
import sys
import unittest

import numpy as np
import torch

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_reference.attention import linear  # noqa: E402
from i2a_reference.weights import Weights  # noqa: E402
from i2a_training import diagnose as dg  # noqa: E402
from i2a_training.data import Demonstrations, Episode  # noqa: E402

F_DIM = 6


def token_tensors(seed=0, bias=None):
    g = torch.Generator().manual_seed(seed)
    p = "encoder.transform_scalar_encoder."
    sd = {p + "0.weight": torch.randn(F_DIM, 1, generator=g),
          p + "0.bias": torch.randn(F_DIM, generator=g) if bias is None else torch.full((F_DIM,), bias),
          p + "2.weight": torch.randn(F_DIM, F_DIM, generator=g),
          p + "2.bias": torch.randn(F_DIM, generator=g),
          "encoder.transform_len_agg.weight": torch.randn(1, 12, generator=g),
          "encoder.transform_len_agg.bias": torch.randn(1, generator=g)}
    return sd


def yaw_matrix(yaw, t):
    m = np.eye(4)
    m[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    m[:3, 3] = t
    return m


class TokenTest(unittest.TestCase):
    def test_matches_the_reference_encoder(self):
        sd = token_tensors()
        m = torch.from_numpy(np.stack([yaw_matrix(0.3, [0.1, -0.2, 0.01]),
                                       yaw_matrix(-1.2, [0.25, 0.05, 0.0])])).float()
        vec = torch.cat([m[:, :3, :3].reshape(2, -1), m[:, :3, 3]], -1)
        w = Weights(sd)
        tok = linear(torch.relu(linear(vec.unsqueeze(-1), w, "encoder.transform_scalar_encoder.0.")),
                     w, "encoder.transform_scalar_encoder.2.")
        ref = linear(tok.permute(0, 2, 1), w, "encoder.transform_len_agg.").permute(0, 2, 1)[:, 0]
        np.testing.assert_allclose(dg.transformation_token(sd, vec).numpy(), ref.numpy(), rtol=1e-5, atol=1e-6)

    def test_jacobian_against_finite_differences(self):
        sd = token_tensors(1)
        m = yaw_matrix(0.7, [0.12, -0.08, 0.02])
        jac = dg.token_jacobian(sd, m[None])[0]
        vec = np.concatenate([m[:3, :3].reshape(-1), m[:3, 3]])
        h = 1e-3
        for i in (0, 4, 9, 10):
            up, dn = vec.copy(), vec.copy()
            up[i] += h
            dn[i] -= h
            fd = (dg.transformation_token(sd, torch.tensor(up[None]).float())
                  - dg.transformation_token(sd, torch.tensor(dn[None]).float()))[0].numpy() / (2 * h)
            np.testing.assert_allclose(jac[:, i], fd, rtol=2e-2, atol=2e-3)

    def test_translations_collapse_where_no_relu_switches(self):
        sd = token_tensors(2, bias=50.0)   # every unit active for |v| <= 1: the token is affine
        mats = np.stack([yaw_matrix(0.4 * k, [0.1 * k, -0.05 * k, 0.0]) for k in range(1, 4)])
        c = dg.collinearity(dg.token_jacobian(sd, mats))
        self.assertAlmostEqual(c["abs_cos_tx_ty_median"], 1.0, places=5)

    def test_switching_relus_separate_them(self):
        sd = token_tensors(3)
        p = "encoder.transform_scalar_encoder."
        # Kinks between t_x = 0.3 and t_y = -0.3: different units are active.
        sd[p + "0.weight"] = torch.tensor([[1.0], [-1.0], [1.0], [-1.0], [2.0], [-2.0]])
        sd[p + "0.bias"] = torch.zeros(F_DIM)
        c = dg.collinearity(dg.token_jacobian(sd, yaw_matrix(0.2, [0.3, -0.3, 0.0])[None]))
        self.assertLess(c["abs_cos_tx_ty_median"], 0.99)


def episode(grasp, t_origin, centroid):
    action = np.zeros((6, 8), np.float32)
    action[:, 6] = 1.0
    action[1, :3] = grasp
    action[3, :3] = (t_origin[:3, :3] @ grasp + t_origin[:3, 3]) + [0, 0, 0.1]
    t_centroid = t_origin.copy()
    t_centroid[:3, 3] = t_origin[:3, :3] @ centroid + t_origin[:3, 3] - centroid
    z = np.zeros((6, 3, 2, 2), np.float32)
    return Episode("e", z.astype(np.uint8), z, action, action.copy(), z[0], z[0],
                   t_centroid.astype(np.float32), t_origin.astype(np.float32), t_origin.astype(np.float32), 0)


class PlaceFitTest(unittest.TestCase):
    def test_origin_convention_is_exact(self):
        eps = [episode(np.array([0.1, 0.02, 0.8]), yaw_matrix(1.0, [0.05, 0.2, 0.0]), np.array([0.1, 0.0, 0.78])),
               episode(np.array([0.2, -0.1, 0.8]), yaw_matrix(-0.5, [-0.1, 0.1, 0.0]), np.array([0.18, -0.1, 0.78]))]
        demos = Demonstrations("mem", eps, np.zeros((1, 1, 1), np.float32), 2)
        r = dg.place_fit(demos)
        self.assertLess(r["origin_T_times_grasp_xy_residual_m_median"], 1e-6)
        # The grasp 2 cm from the centroid turned by 1.0 rad / 0.5 rad moves by
        # 2 |sin(yaw / 2)| * 2 cm: the centroid translation alone misses that.
        self.assertGreater(r["grasp_plus_centroid_t_xy_residual_m_median"], 0.005)


if __name__ == "__main__":
    unittest.main()
