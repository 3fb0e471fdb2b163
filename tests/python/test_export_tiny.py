"""Exporting the project's own fixtures (fixtures/tiny; runs on a fresh clone).

For each variant (imagine2act in the official checkpoint format, the same
policy with one camera, plain diffuser_actor from a bare state dict): export
with the options its manifest records, check every file tensor against the
checkpoint after the documented transformations, the metadata against the
manifest's config, the C++ reader's verdict (when built), and the
reference run on the exported (BatchNorm-folded) file against the fixture's
golden intermediates. Determinism: two exports give the same bytes, and the
executable script itself (exporter/i2a-export) gives those bytes too.
"""

import filecmp
import os
import subprocess
import tempfile
import unittest

import numpy as np

import i2a_test_support as sup
from i2a_export.checkpoint import load_checkpoint
from i2a_export.metadata import config_from_metadata
from i2a_export.policy_file import read_policy
from i2a_export.verify import compare_runs, format_rows
from i2a_reference.config import config_from_dict
from i2a_reference.model import run_policy

VARIANTS = ("", "ncam1", "diffuser_actor")
INPUTS = ("rgb_obs", "pcd_obs", "instruction", "curr_gripper", "gt_matrix", "trajectory_mask")


class ExportTinyFixtures(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-export-tiny-")
        cls.out = {}
        for v in VARIANTS:
            d = os.path.join(sup.TINY, v)
            ck, args, manifest = sup.fixture_export_args(d)
            out = os.path.join(cls.tmp.name, (v or "tiny") + ".i2a")
            rc, _, err = sup.run_export([ck, "-o", out] + args)
            if rc != 0:
                raise AssertionError(f"export of fixture '{v or 'tiny'}' failed: {err}")
            cls.out[v] = (d, ck, args, manifest, out)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_tensors_after_transformations(self):
        for v, (d, ck, _, manifest, out) in self.out.items():
            with self.subTest(variant=v or "tiny"):
                sd, info = load_checkpoint(ck)
                self.assertEqual(info["format"], "bare" if v == "diffuser_actor" else "official")
                meta, tensors = read_policy(out)
                counts = sup.check_policy_tensors(self, sd, config_from_metadata(meta), tensors)
                self.assertGreater(counts["folded"], 0)

    def test_metadata_matches_manifest(self):
        for v, (d, ck, _, manifest, out) in self.out.items():
            with self.subTest(variant=v or "tiny"):
                meta, _ = read_policy(out)
                got = config_from_metadata(meta)
                want = config_from_dict(manifest["config"])
                for f in ("architecture", "embedding_dim", "num_heads", "nhist", "num_cameras",
                          "image_size", "use_instruction", "instruction_tokens", "fps_factor",
                          "quaternion_order", "backbone_layers", "backbone_width",
                          "gripper_context_layers", "cross_attn_layers", "self_attn_layers",
                          "rotation_self_attn_layers", "position_self_attn_layers",
                          "train_timesteps", "inference_steps"):
                    self.assertEqual(getattr(got, f), getattr(want, f), f)
                if want.use_instruction:
                    self.assertEqual(got.instruction_dim, want.instruction_dim)
                    self.assertEqual(got.vl_attention_layers, want.vl_attention_layers)
                else:
                    self.assertEqual((got.vl_attention_layers, got.lang_attention_layers), (0, 0))
                np.testing.assert_array_equal(got.workspace_bounds, want.workspace_bounds)
                self.assertEqual(meta["general.source_sha256"], load_checkpoint(ck)[1]["sha256"])

    def test_exported_file_reproduces_the_fixture(self):
        for v, (d, ck, _, manifest, out) in self.out.items():
            with self.subTest(variant=v or "tiny"):
                meta, tensors = read_policy(out)
                inputs = {k: np.load(os.path.join(d, k + ".npy")) for k in INPUTS
                          if os.path.isfile(os.path.join(d, k + ".npy"))}
                noise = {k: np.load(os.path.join(d, k + ".npy")) for k in
                         ("noise_init", "noise_pos_steps", "noise_rot_steps")}
                _, rec = run_policy({k: np.array(a) for k, a in tensors.items()},
                                    config_from_metadata(meta), inputs, noise=noise, record=True)
                golden = {k: np.load(os.path.join(d, k + ".npy")) for k in rec
                          if os.path.isfile(os.path.join(d, k + ".npy"))}
                rows, failures = compare_runs(rec, golden)
                print("\n" + format_rows(f"fixture {v or 'tiny'}: reference on exported file vs golden", rows))
                self.assertEqual(failures, [])

    def test_cpp_reader_accepts(self):
        i2a = sup.find_i2a()
        if i2a is None:
            self.skipTest("the C++ i2a tool is not built (I2A_BUILD_DIR/bin/i2a)")
        for v, (*_, out) in self.out.items():
            with self.subTest(variant=v or "tiny"):
                p = subprocess.run([i2a, "inspect", out, "--summary"], capture_output=True, text=True)
                self.assertEqual(p.returncode, 0, p.stderr)

    def test_deterministic_bytes(self):
        d, ck, args, _, first = self.out[""]
        again = os.path.join(self.tmp.name, "again.i2a")
        rc, _, err = sup.run_export([ck, "-o", again] + args)
        self.assertEqual(rc, 0, err)
        self.assertTrue(filecmp.cmp(first, again, shallow=False), "two exports differ")
        # The executable script, in a fresh interpreter, writes the same bytes.
        script = os.path.join(sup.EXPORTER, "i2a-export")
        third = os.path.join(self.tmp.name, "script.i2a")
        p = subprocess.run([script, ck, "-o", third, "-q"] + args, capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(p.stdout + p.stderr, "")
        self.assertTrue(filecmp.cmp(first, third, shallow=False), "script export differs")


if __name__ == "__main__":
    unittest.main()
