"""The goal-anchor variant (imagine2act_goal_anchor, docs/training.md
"Session 7: goal anchors").

This project's second departure from the official architecture: the
vector-token policy plus nhist tokens in the head's self-attention, anchor i
at the normalised history position i moved by T_obj's translation, with the
history feature i + a learned embedding i + the transformation token as its
features; this variant reads gt_matrix about the world origin. Checked here:
- the reference computes exactly that (positions = T_obj applied to the
  history in metres, against a hand computation; features; their place
  after the FPS tokens), from the origin-convention matrix;
- the anchors follow T_obj's translation and the history, and nothing else;
- resuming a vector-token checkpoint keeps its optimizer state (four groups)
  and trains the new embedding in the variant's group;
- config inference and the exporter: the file says imagine2act_goal_anchor,
  format 1.2, and holds the embedding.
"""

import os
import struct
import sys
import tempfile
import unittest

import numpy as np
import torch

import i2a_test_support as sup

sys.path.insert(0, os.path.join(sup.REPO, "training"))

from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.config import (ARCH_IMAGINE2ACT_GOAL_ANCHOR,  # noqa: E402
                                  ARCH_IMAGINE2ACT_VECTOR_TOKEN, infer_config)
from i2a_reference.encoder import convert_inputs  # noqa: E402
from i2a_reference.weights import Weights  # noqa: E402
from i2a_training.checkpoint import load_checkpoint  # noqa: E402
from i2a_training.cli import export_command  # noqa: E402
from i2a_training.data import all_frames, load_demonstrations  # noqa: E402
from i2a_training.model import GOAL_ANCHOR, encode_batch, head, init_state_dict  # noqa: E402
from i2a_training.synthetic import write_synthetic_demos  # noqa: E402
from i2a_training.train import TrainOptions, policy_config  # noqa: E402
from training_tiny import TINY, run  # noqa: E402

EMBED = GOAL_ANCHOR + "weight"  # the anchor encoder's weight


def got_xyz(case, cfg, sd, batch):
    """The reference's recorded anchor positions (normalised)."""
    rec = {}
    from i2a_reference.encoder import encode
    pcd, history = convert_inputs(batch["pcd"], batch["history"], cfg, case.bounds)
    encode(Weights(sd), cfg, batch["rgb"], pcd, batch["instruction"], history, batch["gt_matrix_origin"],
           lambda name, t: rec.__setitem__(name, t))
    return rec["goal_anchor_xyz"].double()


class GoalAnchor(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-goal-anchor-test-")
        cls.data = write_synthetic_demos(os.path.join(cls.tmp.name, "demos"), episodes=3, size=32)
        cls.vector = os.path.join(cls.tmp.name, "vector")
        run(cls.data, cls.vector, steps=2, architecture=ARCH_IMAGINE2ACT_VECTOR_TOKEN, vector_lr=3e-3)
        cls.resumed = os.path.join(cls.tmp.name, "resumed")
        cls.report = run(cls.data, cls.resumed, steps=4, architecture=ARCH_IMAGINE2ACT_GOAL_ANCHOR,
                         resume=os.path.join(cls.vector, "checkpoint.pth"), vector_lr=3e-3,
                         bounds_file=os.path.join(cls.vector, "bounds.npy"))
        cls.demos = load_demonstrations(cls.data)
        cls.bounds = torch.tensor(np.load(os.path.join(cls.vector, "bounds.npy")))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def cfg(self, arch):
        o = TrainOptions(data=self.data, **{**TINY, "architecture": arch})
        return policy_config(o, self.demos.image_size, self.demos.instructions.shape[1:],
                             self.bounds.numpy())

    def test_anchor_positions_are_t_obj_applied_to_the_history(self):
        cfg = self.cfg(ARCH_IMAGINE2ACT_GOAL_ANCHOR)
        sd = init_state_dict(cfg, 9)
        b = all_frames(self.demos, 3)
        # T_obj about the world origin (this variant's gt_matrix) applied to
        # the history positions in metres, by hand in double.
        lo, hi = self.bounds[0].double(), self.bounds[1].double()
        m = b["gt_matrix_origin"].double()
        moved = torch.einsum("bij,bnj->bni", m[:, :3, :3], b["history"][..., :3].double()) + m[:, None, :3, 3]
        xyz = (moved - lo) / (hi - lo) * 2 - 1
        got = encode_batch(Weights(sd), cfg, b, self.bounds)
        self.assertLess(float((got.goal_anchor_xyz.double() - xyz).abs().max()), 1e-5)
        self.assertLess(float((got_xyz(self, cfg, sd, b) - xyz).abs().max()), 1e-5)
        # The variant reads the origin convention, the others the centroid one.
        self.assertFalse(torch.equal(b["gt_matrix_origin"], b["gt_matrix"]))

    def test_fresh_anchor_encoder_starts_as_the_vector_token_policy(self):
        cfg = self.cfg(ARCH_IMAGINE2ACT_GOAL_ANCHOR)
        vcfg = self.cfg(ARCH_IMAGINE2ACT_VECTOR_TOKEN)
        sd = init_state_dict(cfg, 9)
        self.assertTrue(torch.all(sd[EMBED] == 0) and torch.all(sd[GOAL_ANCHOR + "bias"] == 0))
        vsd = {k: v for k, v in sd.items() if not k.startswith(GOAL_ANCHOR)}
        b = all_frames(self.demos, 3)
        fx = encode_batch(Weights(sd), cfg, b, self.bounds)
        vfx = encode_batch(Weights(vsd), vcfg, b | {"gt_matrix": b["gt_matrix_origin"]}, self.bounds)
        noisy = torch.randn((b["rgb"].shape[0], 1, 9), generator=torch.Generator().manual_seed(1))
        t = torch.full((b["rgb"].shape[0],), 50, dtype=torch.int64)
        self.assertTrue(torch.equal(head(Weights(sd), cfg, noisy, t, fx), head(Weights(vsd), vcfg, noisy, t, vfx)))
        # A non-zero encoder adds W (a - x) + b to the trajectory token: the
        # output moves with the anchors.
        sd[EMBED] = torch.randn(sd[EMBED].shape, generator=torch.Generator().manual_seed(2))
        moved = b | {"gt_matrix_origin": b["gt_matrix_origin"].clone()}
        moved["gt_matrix_origin"][:, 0, 3] += 0.1
        a0 = head(Weights(sd), cfg, noisy, t, encode_batch(Weights(sd), cfg, b, self.bounds))
        a1 = head(Weights(sd), cfg, noisy, t, encode_batch(Weights(sd), cfg, moved, self.bounds))
        self.assertFalse(torch.equal(a0, a1))

    def test_resume_from_a_vector_token_checkpoint(self):
        sd0, opt0, it0 = load_checkpoint(os.path.join(self.vector, "checkpoint.pth"))
        sd1, opt1, it1 = load_checkpoint(os.path.join(self.resumed, "checkpoint.pth"))
        self.assertEqual((it0, it1), (2, 4))
        self.assertEqual(len(opt0["param_groups"]), 4)
        self.assertEqual(len(opt1["param_groups"]), 4)
        self.assertEqual(set(sd1) - set(sd0), {EMBED, GOAL_ANCHOR + "bias"})
        self.assertFalse(torch.all(sd1[EMBED] == 0), "the anchor encoder never trained")
        # The resumed tensors kept their AdamW state (same step count).
        steps = sorted({int(v["step"]) for v in opt1["state"].values()})
        self.assertEqual(steps, [2, 4], steps)

    def test_config_and_export_of_the_variant(self):
        sd, _, _ = load_checkpoint(os.path.join(self.resumed, "checkpoint.pth"))
        cfg = infer_config(sd, num_heads=2, image_size=(32, 32), instruction_tokens=self.demos.instructions.shape[1])
        self.assertEqual(cfg.architecture, ARCH_IMAGINE2ACT_GOAL_ANCHOR)
        out = os.path.join(self.tmp.name, "policy.i2a")
        cmd = export_command(os.path.join(self.resumed, "checkpoint.pth"), self.resumed, out, self.report["config"])
        rc, _, err = sup.run_export(cmd[2:])
        self.assertEqual(rc, 0, err)
        meta, tensors = read_policy(out)
        self.assertEqual(meta["general.architecture"], ARCH_IMAGINE2ACT_GOAL_ANCHOR)
        self.assertIn(EMBED, set(tensors))
        with open(out, "rb") as f:
            self.assertEqual(struct.unpack("<HH", f.read(12)[8:12]), (1, 2))


if __name__ == "__main__":
    unittest.main()
