"""--verify: the comparison rules, the PyTorch-vs-file run on the tiny
fixture, and the runtime comparison's plumbing with a stand-in `i2a infer`
(and with the real one when it is built)."""

import os
import subprocess
import tempfile
import unittest

import numpy as np

import i2a_test_support as sup
from i2a_export.verify import compare_runs

HERE = os.path.dirname(os.path.abspath(__file__))


def fake_run(seed=0, k=6, b=1):
    rng = np.random.default_rng(seed)
    idx = np.stack([rng.permutation(40)[:k] for _ in range(b)])
    feats_all = rng.normal(size=(40, b, 8)).astype(np.float32)
    pos_all = rng.normal(size=(b, 40, 8, 2)).astype(np.float32)
    out = rng.normal(size=(b, 2, 8)).astype(np.float32)
    out[..., 3:7] /= np.linalg.norm(out[..., 3:7], axis=-1, keepdims=True)
    return {"fps_indices": idx,
            "fps_feats": np.stack([feats_all[idx[i], i] for i in range(b)], 1),
            "fps_pos": np.stack([pos_all[i, idx[i]] for i in range(b)], 0),
            "context_feats": rng.normal(size=(b, 40, 8)).astype(np.float32),
            "steps_eps": rng.normal(size=(5, b, 2, 10)).astype(np.float32),
            "output_trajectory": out}, feats_all, pos_all


class CompareRules(unittest.TestCase):
    def test_identical_passes(self):
        run, _, _ = fake_run()
        rows, failures = compare_runs(run, run)
        self.assertEqual(failures, [])
        self.assertTrue(all(r[3] for r in rows))

    def test_fps_order_swap_passes_and_is_reported(self):
        ref, feats_all, pos_all = fake_run(b=2)
        got = {k: v.copy() for k, v in ref.items()}
        idx = got["fps_indices"].copy()
        idx[1, [2, 4]] = idx[1, [4, 2]]
        got["fps_indices"] = idx
        got["fps_feats"] = np.stack([feats_all[idx[i], i] for i in range(2)], 1)
        got["fps_pos"] = np.stack([pos_all[i, idx[i]] for i in range(2)], 0)
        rows, failures = compare_runs(got, ref)
        self.assertEqual(failures, [])
        self.assertIn("same set, 2 in other order", rows[0][0])

    def test_other_points_fail(self):
        ref, _, _ = fake_run()
        got = dict(ref)
        idx = ref["fps_indices"].copy()
        idx[0, 0] = next(i for i in range(40) if i not in ref["fps_indices"][0])
        got["fps_indices"] = idx
        self.assertIn("FPS picked other points", compare_runs(got, ref)[1])

    def test_output_tolerances(self):
        ref, _, _ = fake_run()
        got = {k: v.copy() for k, v in ref.items()}
        got["output_trajectory"][0, 0, 0] += 2e-4
        self.assertTrue(any("output xyz" in f for f in compare_runs(got, ref)[1]))
        got = {k: v.copy() for k, v in ref.items()}
        got["steps_eps"][3] *= 1.001
        self.assertTrue(any("steps_eps" in f and "step 3" in f for f in compare_runs(got, ref)[1]))


class VerifyCommand(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-verify-")
        cls.ck, cls.args, _ = sup.fixture_export_args(sup.TINY)
        cls.out = os.path.join(cls.tmp.name, "tiny.i2a")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_pytorch_vs_file(self):
        rc, stdout, err = sup.run_export([self.ck, "-o", self.out, "--verify", "--verify-batch", "2",
                                          "--verify-length", "2"] + self.args)
        self.assertEqual(rc, 0, err)
        self.assertIn("verify: reference on the policy file vs on the checkpoint", stdout)
        self.assertIn("i2a-export: verify passed", stdout)

    def test_runtime_plumbing_with_stand_in(self):
        fake = os.path.join(HERE, "fake_i2a_infer.py")
        rc, stdout, err = sup.run_export([self.ck, "-o", self.out, "--verify", "--i2a", fake] + self.args)
        self.assertEqual(rc, 0, err)
        self.assertIn("C++ runtime vs reference on the policy file", stdout)
        os.environ["FAKE_I2A_SHIFT"] = "0.001"
        try:
            rc, _, err = sup.run_export([self.ck, "-o", self.out, "--verify", "--i2a", fake] + self.args)
        finally:
            del os.environ["FAKE_I2A_SHIFT"]
        self.assertEqual(rc, 1)
        self.assertIn("verify failed: runtime: output xyz [m]", err)

    def test_real_runtime(self):
        i2a = sup.find_i2a()
        if i2a is None:
            self.skipTest("the C++ i2a tool is not built (I2A_BUILD_DIR/bin/i2a)")
        probe = subprocess.run([i2a, "infer", "--help"], capture_output=True, text=True)
        if "usage: i2a infer" not in probe.stdout + probe.stderr:
            self.skipTest("this i2a has no 'infer' command yet")
        rc, stdout, err = sup.run_export([self.ck, "-o", self.out, "--verify", "--verify-batch", "2",
                                          "--i2a", i2a] + self.args)
        print("\n" + stdout)
        self.assertEqual(rc, 0, err)


if __name__ == "__main__":
    unittest.main()
