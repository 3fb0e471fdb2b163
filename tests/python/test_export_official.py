"""Exporting the official golden checkpoint (../shared; skipped when absent).

../shared/fixtures/official/small/checkpoint.pth is exported with the
bounds of its gripper_loc_bounds.npy (buffer already applied, so
--bounds-buffer 0). Checked: every tensor of the file against the
checkpoint after the documented transformations (kept ones bit for bit,
BatchNorm folding numerically and against an independent fold, dropped ones
absent, schedules equal to the golden sched_*.npy), the metadata, the C++
reader's verdict (`i2a inspect`, when built), and the whole policy run by
the reference on the file's folded tensors against the official outputs.
"""

import hashlib
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np
import torch

import i2a_test_support as sup
from i2a_export.metadata import config_from_metadata
from i2a_export.policy_file import read_policy
from i2a_export.verify import compare_runs, format_rows
from i2a_reference.config import infer_config
from i2a_reference.model import run_policy
from i2a_reference.weights import strip_module_prefix


class ExportOfficialSmall(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = sup.require_official_small()
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-export-official-")
        cls.ck = os.path.join(cls.dir, "checkpoint.pth")
        cls.bounds = os.path.join(cls.dir, "gripper_loc_bounds.npy")
        cls.out = os.path.join(cls.tmp.name, "small.i2a")
        rc, cls.stdout, err = sup.run_export([cls.ck, "-o", cls.out, "--bounds", cls.bounds,
                                              "--bounds-buffer", "0"])
        if rc != 0:
            raise AssertionError(f"export failed: {err}")
        cls.meta, cls.tensors = read_policy(cls.out)
        cls.sd = strip_module_prefix(torch.load(cls.ck, map_location="cpu")["weight"])
        cls.cfg = infer_config(cls.sd, workspace_bounds=np.load(cls.bounds))
        with open(os.path.join(cls.dir, "manifest.json")) as f:
            cls.manifest = json.load(f)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_every_tensor_after_transformations(self):
        counts = sup.check_policy_tensors(self, self.sd, self.cfg, self.tensors)
        print(f"\nofficial small: {counts}")
        self.assertEqual(counts["folded"], 3 + 16 * 3 + 4)   # stem + bottlenecks + downsamples
        self.assertEqual(len(self.tensors), 383)

    def test_schedules_equal_golden(self):
        for name, golden in (("diffusion.position.betas", "sched_pos_betas"),
                             ("diffusion.position.alphas_cumprod", "sched_pos_alphas_cumprod"),
                             ("diffusion.rotation.betas", "sched_rot_betas"),
                             ("diffusion.rotation.alphas_cumprod", "sched_rot_alphas_cumprod")):
            np.testing.assert_array_equal(self.tensors[name], np.load(os.path.join(self.dir, golden + ".npy")))

    def test_metadata(self):
        m = self.meta
        c = self.manifest["config"]
        self.assertEqual(m["general.architecture"], "imagine2act")
        self.assertTrue(m["model.transformation_token"])
        self.assertEqual(m["model.embedding_dim"], c["embedding_dim"])
        self.assertEqual(m["model.num_heads"], c["num_attn_heads"])
        self.assertEqual(m["model.nhist"], c["nhist"])
        self.assertEqual(m["model.image_size"], tuple(c["image_size"]))
        self.assertEqual(m["model.fps_factor"], c["fps_subsampling_factor"])
        self.assertEqual(m["model.quaternion_order"], c["quaternion_format"])
        self.assertEqual(m["backbone.width"], c["width"])
        self.assertEqual(m["backbone.layers"], (3, 4, 6, 3))
        self.assertEqual(m["diffusion.train_timesteps"], c["diffusion_timesteps"])
        np.testing.assert_array_equal(np.array(m["workspace.bounds"]).reshape(2, 3), np.load(self.bounds))
        with open(self.ck, "rb") as f:
            self.assertEqual(m["general.source_sha256"], hashlib.sha256(f.read()).hexdigest())
        self.assertEqual(m["general.source_name"], "checkpoint.pth")
        self.assertEqual(config_from_metadata(m).num_fps_tokens, 409)

    def test_cpp_reader_accepts(self):
        i2a = sup.find_i2a()
        if i2a is None:
            self.skipTest("the C++ i2a tool is not built (I2A_BUILD_DIR/bin/i2a)")
        proc = subprocess.run([i2a, "inspect", self.out, "--summary"], capture_output=True, text=True)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("all checks passed", proc.stdout)

    def test_file_runs_like_the_official_code(self):
        d = self.dir
        inputs = {k: np.load(os.path.join(d, k + ".npy")) for k in
                  ("rgb_obs", "pcd_obs", "instruction", "curr_gripper", "gt_matrix", "trajectory_mask")}
        noise = {k: np.load(os.path.join(d, k + ".npy")) for k in
                 ("noise_init", "noise_pos_steps", "noise_rot_steps")}
        cfg = config_from_metadata(self.meta)
        _, rec = run_policy({k: np.array(v) for k, v in self.tensors.items()}, cfg, inputs,
                            noise=noise, record=True)
        golden = {k: np.load(os.path.join(d, k + ".npy")) for k in rec
                  if os.path.isfile(os.path.join(d, k + ".npy"))}
        rows, failures = compare_runs(rec, golden)
        print("\n" + format_rows("reference on the exported (BN-folded) file vs official small:", rows))
        self.assertEqual(failures, [])


if __name__ == "__main__":
    unittest.main()
