"""The vector-token variant (imagine2act_vector_token, docs/training.md).

This project's departure from the official architecture: the official
transformation token plus Linear(12, F) -> ReLU -> Linear(F, F) of the 12
numbers of T_obj (translation x 10), added to it. Checked here:
- the reference computes exactly that (against a hand computation);
- the translation reaches the token as a vector: the token's derivatives
  with respect to t_x and t_y are not collinear, where the official token's
  are (|cos| = 1 where no ReLU switches, test_training_diagnose);
- a fresh vector encoder has a zero output layer, so an official-token
  checkpoint resumed as the variant starts as exactly that policy;
- resuming an official checkpoint keeps its optimizer state for the old
  tensors and trains the new ones in their own groups;
- config inference and the exporter: the file says imagine2act_vector_token,
  format 1.1, and holds the two new Linear layers.
"""

import os
import struct
import sys
import tempfile
import unittest

import numpy as np
import torch
import torch.nn.functional as F

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.config import (ARCH_IMAGINE2ACT, ARCH_IMAGINE2ACT_VECTOR_TOKEN,  # noqa: E402
                                  infer_config)
from i2a_reference.weights import Weights  # noqa: E402
from i2a_training import diagnose as dg  # noqa: E402
from i2a_training.checkpoint import load_checkpoint  # noqa: E402
from i2a_training.cli import export_command  # noqa: E402
from i2a_training.data import all_frames, load_demonstrations  # noqa: E402
from i2a_training.model import VECTOR_TOKEN, encode_batch, init_state_dict  # noqa: E402
from i2a_training.synthetic import write_synthetic_demos  # noqa: E402
from i2a_training.train import TrainOptions, policy_config  # noqa: E402
from training_tiny import TINY, run  # noqa: E402


class VectorToken(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-vector-token-test-")
        cls.data = write_synthetic_demos(os.path.join(cls.tmp.name, "demos"), episodes=3, size=32)
        cls.official = os.path.join(cls.tmp.name, "official")
        run(cls.data, cls.official, steps=2)
        cls.resumed = os.path.join(cls.tmp.name, "resumed")
        cls.report = run(cls.data, cls.resumed, steps=4, architecture=ARCH_IMAGINE2ACT_VECTOR_TOKEN,
                         resume=os.path.join(cls.official, "checkpoint.pth"), vector_lr=3e-3,
                         bounds_file=os.path.join(cls.official, "bounds.npy"))
        cls.demos = load_demonstrations(cls.data)
        cls.bounds = torch.tensor(np.load(os.path.join(cls.official, "bounds.npy")))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def cfg(self, arch):
        o = TrainOptions(data=self.data, **{**TINY, "architecture": arch})
        return policy_config(o, self.demos.image_size, self.demos.instructions.shape[1:],
                             self.bounds.numpy())

    def batch(self):
        return all_frames(self.demos, 3)

    def test_fresh_vector_encoder_starts_as_the_official_token(self):
        sd_vec = init_state_dict(self.cfg(ARCH_IMAGINE2ACT_VECTOR_TOKEN), 5)
        sd_off = init_state_dict(self.cfg(ARCH_IMAGINE2ACT), 5)
        self.assertTrue(torch.all(sd_vec[VECTOR_TOKEN + "2.weight"] == 0))
        self.assertTrue(torch.all(sd_vec[VECTOR_TOKEN + "2.bias"] == 0))
        self.assertFalse(torch.all(sd_vec[VECTOR_TOKEN + "0.weight"] == 0))
        self.assertEqual(set(sd_vec) - set(sd_off),
                         {VECTOR_TOKEN + s for s in ("0.weight", "0.bias", "2.weight", "2.bias")})
        for k, v in sd_off.items():
            sd_vec[k] = v
        b = self.batch()
        a = encode_batch(Weights(sd_off), self.cfg(ARCH_IMAGINE2ACT), b, self.bounds)
        c = encode_batch(Weights(sd_vec), self.cfg(ARCH_IMAGINE2ACT_VECTOR_TOKEN), b, self.bounds)
        self.assertTrue(torch.equal(a.adaln_gripper_feats, c.adaln_gripper_feats))

    def test_token_is_the_official_one_plus_the_vector_mlp(self):
        cfg = self.cfg(ARCH_IMAGINE2ACT_VECTOR_TOKEN)
        sd = init_state_dict(cfg, 9)
        g = torch.Generator().manual_seed(4)
        for k in (VECTOR_TOKEN + "2.weight", VECTOR_TOKEN + "2.bias"):
            sd[k] = torch.randn(sd[k].shape, generator=g)
        b = self.batch()
        got = encode_batch(Weights(sd), cfg, b, self.bounds).adaln_gripper_feats[:, -1]
        off = encode_batch(Weights(sd), self.cfg(ARCH_IMAGINE2ACT), b, self.bounds).adaln_gripper_feats[:, -1]
        m = b["gt_matrix"].double()
        vec = torch.cat([m[:, :3, :3].reshape(-1, 9), 10.0 * m[:, :3, 3]], dim=-1)
        w0, b0 = sd[VECTOR_TOKEN + "0.weight"].double(), sd[VECTOR_TOKEN + "0.bias"].double()
        w2, b2 = sd[VECTOR_TOKEN + "2.weight"].double(), sd[VECTOR_TOKEN + "2.bias"].double()
        want = off.double() + F.linear(torch.relu(F.linear(vec, w0, b0)), w2, b2)
        self.assertLess(float((got.double() - want).abs().max()), 1e-5)
        # The diagnosis tool's token is the same function.
        v12 = torch.cat([m[:, :3, :3].reshape(-1, 9), m[:, :3, 3]], dim=-1).float()
        self.assertLess(float((dg.transformation_token(sd, v12).double() - want).abs().max()), 1e-5)

    def test_translation_reaches_the_token_as_a_vector(self):
        cfg = self.cfg(ARCH_IMAGINE2ACT_VECTOR_TOKEN)
        sd = init_state_dict(cfg, 9)
        g = torch.Generator().manual_seed(4)
        sd[VECTOR_TOKEN + "2.weight"] = torch.randn(sd[VECTOR_TOKEN + "2.weight"].shape, generator=g)
        b = self.batch()
        b1 = {k: v[:1] for k, v in b.items()}

        def token(gt):
            bb = dict(b1)
            bb["gt_matrix"] = gt
            return encode_batch(Weights(sd), cfg, bb, self.bounds).adaln_gripper_feats[0, -1].double()

        gt = b1["gt_matrix"].clone()
        eps = 1e-3
        grads = []
        for axis in (0, 1):
            p, m = gt.clone(), gt.clone()
            p[0, axis, 3] += eps
            m[0, axis, 3] -= eps
            grads.append((token(p) - token(m)) / (2 * eps))
        cos = float(torch.dot(grads[0], grads[1]) / (grads[0].norm() * grads[1].norm()))
        self.assertLess(abs(cos), 0.9, f"d token / d t_x and d t_y nearly collinear: cos {cos}")

    def test_resume_keeps_the_old_optimizer_state_and_trains_the_new_tensors(self):
        sd0, opt0, it0 = load_checkpoint(os.path.join(self.official, "checkpoint.pth"))
        sd1, opt1, it1 = load_checkpoint(os.path.join(self.resumed, "checkpoint.pth"))
        self.assertEqual((it0, it1), (2, 4))
        self.assertEqual(len(opt0["param_groups"]), 2)
        self.assertEqual(len(opt1["param_groups"]), 4)
        self.assertEqual([g["lr"] for g in opt1["param_groups"]], [1e-3, 1e-3, 3e-3, 3e-3])
        self.assertEqual(set(sd1) - set(sd0),
                         {VECTOR_TOKEN + s for s in ("0.weight", "0.bias", "2.weight", "2.bias")})
        self.assertFalse(torch.all(sd1[VECTOR_TOKEN + "2.weight"] == 0), "the output layer never trained")
        changed = [k for k in sd0 if not torch.equal(sd0[k], sd1[k])]
        self.assertIn("prediction_head.traj_encoder.weight", changed)

    def test_config_and_export_of_the_variant(self):
        sd, _, _ = load_checkpoint(os.path.join(self.resumed, "checkpoint.pth"))
        cfg = infer_config(sd, num_heads=2, image_size=(32, 32), instruction_tokens=self.demos.instructions.shape[1])
        self.assertEqual(cfg.architecture, ARCH_IMAGINE2ACT_VECTOR_TOKEN)
        out = os.path.join(self.tmp.name, "policy.i2a")
        cmd = export_command(os.path.join(self.resumed, "checkpoint.pth"), self.resumed, out, self.report["config"])
        rc, _, err = sup.run_export(cmd[2:])
        self.assertEqual(rc, 0, err)
        meta, tensors = read_policy(out)
        self.assertEqual(meta["general.architecture"], ARCH_IMAGINE2ACT_VECTOR_TOKEN)
        names = set(tensors)
        self.assertIn(VECTOR_TOKEN + "0.weight", names)
        self.assertIn("encoder.transform_len_agg.weight", names)
        with open(out, "rb") as f:
            self.assertEqual(struct.unpack("<HH", f.read(12)[8:12]), (1, 1))
        # An official policy of the same run stays format 1.0.
        out0 = os.path.join(self.tmp.name, "official.i2a")
        cmd0 = export_command(os.path.join(self.official, "checkpoint.pth"), self.official, out0,
                              self.report["config"] | {"architecture": ARCH_IMAGINE2ACT})
        rc, _, err = sup.run_export(cmd0[2:])
        self.assertEqual(rc, 0, err)
        with open(out0, "rb") as f:
            self.assertEqual(struct.unpack("<HH", f.read(12)[8:12]), (1, 0))


if __name__ == "__main__":
    unittest.main()
