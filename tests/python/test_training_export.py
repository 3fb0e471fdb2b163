"""A checkpoint written by the training code goes through i2a-export
unchanged, and training is deterministic given the seed.

A few steps of a tiny configuration on a synthetic demonstration folder in
the i2a-world format (training/i2a_training/synthetic.py; no world build and
no ../shared needed): the checkpoint has the official format; i2a-export
(in process, with the options the training CLI uses) writes a policy file
whose tensors are the checkpoint's after the documented transformations and
whose metadata is the training configuration; the reference run on the file
agrees with the run on the raw checkpoint. Two runs with the same seed give
bit-identical checkpoints, another seed does not; the training changed the
parameters it should and left the dead ones alone.
"""

import os
import sys
import tempfile
import unittest

import numpy as np
import torch

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_export.metadata import config_from_metadata  # noqa: E402
from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.config import config_from_dict  # noqa: E402
from i2a_reference.model import run_policy  # noqa: E402
from i2a_training.checkpoint import load_checkpoint  # noqa: E402
from i2a_training.cli import export_command  # noqa: E402
from i2a_training.data import all_frames, load_demonstrations  # noqa: E402
from i2a_training.model import dead_tensor_names, init_state_dict  # noqa: E402
from i2a_training.synthetic import write_synthetic_demos  # noqa: E402
from i2a_training.train import TrainOptions, train  # noqa: E402

TINY = dict(embedding_dim=12, num_heads=2, nhist=3, backbone_width=2, backbone_layers=(1, 1, 1, 1),
            vl_attention_layers=1, gripper_context_layers=1, cross_attn_layers=1,
            self_attn_layers=1, rotation_self_attn_layers=1, position_self_attn_layers=1,
            lang_attention_layers=1, chunks=2, steps=3, threads=1, progress=False,
            checkpoint_every=0, lr=1e-3)


def run(data, out, seed, **kw):
    o = TrainOptions(data=data, out=out, seed=seed, **{**TINY, **kw})
    report = train(o, ["test"])
    torch.set_num_threads(1)
    return report


class TrainedCheckpoint(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-train-test-")
        cls.data = write_synthetic_demos(os.path.join(cls.tmp.name, "demos"), episodes=3, size=32)
        cls.a = os.path.join(cls.tmp.name, "a")
        cls.report = run(cls.data, cls.a, seed=7)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_official_format(self):
        ck = torch.load(os.path.join(self.a, "checkpoint.pth"))
        self.assertEqual(sorted(ck), ["best_loss", "iter", "optimizer", "weight"])
        self.assertEqual(ck["iter"], 3)
        self.assertIsNone(ck["best_loss"])
        self.assertTrue(all(k.startswith("module.") for k in ck["weight"]))
        self.assertEqual(len(ck["optimizer"]["param_groups"]), 2)
        self.assertEqual(self.report["iterations"], 3)
        self.assertTrue(os.path.isfile(os.path.join(self.a, "loss.png")))

    def test_exports_unchanged(self):
        ck = os.path.join(self.a, "checkpoint.pth")
        out = os.path.join(self.tmp.name, "policy.i2a")
        cmd = export_command(ck, self.a, out, self.report["config"])
        rc, _, err = sup.run_export(cmd[2:])
        self.assertEqual(rc, 0, err)
        meta, tensors = read_policy(out)
        cfg = config_from_metadata(meta)
        want = config_from_dict(self.report["config"])
        for field in ("architecture", "embedding_dim", "num_heads", "nhist", "image_size",
                      "backbone_layers", "backbone_width", "instruction_dim", "fps_factor",
                      "quaternion_order", "self_attn_layers", "gripper_context_layers"):
            self.assertEqual(getattr(cfg, field), getattr(want, field), field)
        np.testing.assert_allclose(cfg.workspace_bounds, want.workspace_bounds, rtol=0, atol=1e-12)
        sd, _, _ = load_checkpoint(ck)
        counts = sup.check_policy_tensors(self, sd, cfg, tensors)
        self.assertGreater(counts["folded"], 0)
        # The reference on the file (BatchNorm folded) against the raw checkpoint.
        demos = load_demonstrations(self.data)
        f = all_frames(demos, want.nhist)
        inputs = {"rgb_obs": f["rgb"][:2], "pcd_obs": f["pcd"][:2], "curr_gripper": f["history"][:2],
                  "instruction": f["instruction"][:2], "gt_matrix": f["gt_matrix"][:2],
                  "trajectory_mask": torch.zeros((2, 1), dtype=torch.bool)}
        raw, _ = run_policy(sd, want, inputs, seed=1)
        filed, _ = run_policy({k: torch.from_numpy(np.array(v)) for k, v in tensors.items()}, cfg, inputs, seed=1)
        np.testing.assert_allclose(filed, raw, atol=2e-4)

    def test_trained_and_dead_tensors(self):
        sd, _, _ = load_checkpoint(os.path.join(self.a, "checkpoint.pth"))
        cfg = config_from_dict(self.report["config"])
        init = init_state_dict(cfg, 7)
        for name in dead_tensor_names(cfg):
            self.assertTrue(torch.equal(sd[name], init[name]), f"dead tensor {name} changed")
        for name in ("encoder.backbone.conv1.weight", "prediction_head.traj_encoder.weight",
                     "encoder.transform_len_agg.weight",
                     "prediction_head.self_attn.attn_layers.0.adaln.modulation.1.weight"):
            self.assertFalse(torch.equal(sd[name], init[name]), f"{name} did not train")
        self.assertFalse(torch.equal(sd["encoder.backbone.bn1.running_mean"],
                                     init["encoder.backbone.bn1.running_mean"]))

    def test_same_seed_same_bits(self):
        b = os.path.join(self.tmp.name, "b")
        c = os.path.join(self.tmp.name, "c")
        run(self.data, b, seed=7)
        run(self.data, c, seed=8)
        sa, _, _ = load_checkpoint(os.path.join(self.a, "checkpoint.pth"))
        sb, _, _ = load_checkpoint(os.path.join(b, "checkpoint.pth"))
        sc, _, _ = load_checkpoint(os.path.join(c, "checkpoint.pth"))
        same = [k for k in sa if not torch.equal(sa[k], sb[k])]
        self.assertEqual(same, [], "same seed, different tensors")
        self.assertFalse(torch.equal(sa["prediction_head.traj_encoder.weight"],
                                     sc["prediction_head.traj_encoder.weight"]))


if __name__ == "__main__":
    unittest.main()
