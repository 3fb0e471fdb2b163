"""fixtures/tiny is what its generator makes (fresh clone).

Regenerates every variant with exporter/tools/make_tiny_fixture.py into a
temp folder and compares with the committed files: the same file set, the
same manifests, bit-identical weights, inputs and noise (seeded generators),
and intermediates equal within 1e-5 relative (they may differ in the last
bits where another BLAS library does the matrix products; with the one
tools/install-deps.sh installs they are bit-identical, as reported). Also
checks the fixture size budget and the manifest's file list.
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

import i2a_test_support as sup
from i2a_export.checkpoint import load_checkpoint

SEEDED = ("rgb_obs", "pcd_obs", "instruction", "curr_gripper", "gt_matrix", "trajectory_mask",
          "gripper_loc_bounds", "noise_init", "noise_pos_steps", "noise_rot_steps")


def _files(root):
    out = []
    for d, _, names in os.walk(root):
        for n in names:
            out.append(os.path.relpath(os.path.join(d, n), root))
    return sorted(out)


class TinyFixture(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-tiny-")
        script = os.path.join(sup.EXPORTER, "tools", "make_tiny_fixture.py")
        proc = subprocess.run([sys.executable, script, "--out", cls.tmp.name], capture_output=True, text=True)
        if proc.returncode != 0:
            raise AssertionError(f"generator failed: {proc.stderr}")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_same_files_and_manifests(self):
        committed = [f for f in _files(sup.TINY) if f != "README.md"]
        self.assertEqual(committed, _files(self.tmp.name))
        for f in committed:
            if f.endswith("manifest.json"):
                with open(os.path.join(sup.TINY, f)) as a, open(os.path.join(self.tmp.name, f)) as b:
                    ma, mb = json.load(a), json.load(b)
                ma.pop("environment"), mb.pop("environment")
                self.assertEqual(ma, mb, f)
                listed = set(ma["files"])
                here = {os.path.basename(x) for x in committed
                        if os.path.dirname(x) == os.path.dirname(f) and not x.endswith(("manifest.json", "README.md"))}
                self.assertEqual(listed, here, f"{f} lists other files than its folder holds")

    def test_weights_inputs_noise_bit_identical(self):
        for f in _files(self.tmp.name):
            if f.endswith("checkpoint.pth"):
                a, _ = load_checkpoint(os.path.join(sup.TINY, f))
                b, _ = load_checkpoint(os.path.join(self.tmp.name, f))
                self.assertEqual(list(a), list(b))
                for k in a:
                    self.assertTrue(torch.equal(a[k], b[k]), f"{f}: {k}")
            elif f.endswith(".npy") and os.path.basename(f)[:-4] in SEEDED:
                np.testing.assert_array_equal(np.load(os.path.join(sup.TINY, f)),
                                              np.load(os.path.join(self.tmp.name, f)), err_msg=f)

    def test_intermediates_reproduce(self):
        exact = total = 0
        worst = (0.0, None)
        for f in _files(self.tmp.name):
            if not f.endswith(".npy") or os.path.basename(f)[:-4] in SEEDED:
                continue
            a = np.load(os.path.join(sup.TINY, f))
            b = np.load(os.path.join(self.tmp.name, f))
            self.assertEqual((a.shape, a.dtype), (b.shape, b.dtype), f)
            total += 1
            if np.array_equal(a, b):
                exact += 1
                continue
            self.assertNotIn(a.dtype.kind, "iub", f"{f}: integer tensor differs")
            rel = sup.rel_error(b, a)
            worst = max(worst, (rel, f))
            self.assertLessEqual(rel, 1e-5, f)
        print(f"\ntiny fixture regenerated: {exact} of {total} intermediates bit-identical, "
              f"worst rel {worst[0]:.2e} {worst[1] or ''}")

    def test_size_budget(self):
        size = sum(os.path.getsize(os.path.join(sup.TINY, f)) for f in _files(sup.TINY))
        self.assertLess(size, 3_000_000, f"fixtures/tiny grew to {size} bytes")


if __name__ == "__main__":
    unittest.main()
