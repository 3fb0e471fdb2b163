"""Every named failure of i2a-export: exit 1, exactly one stderr line
`i2a-export: ...` naming the problem, and no output file left behind.

Corrupt checkpoints are made from the tiny fixture's checkpoint in a temp
folder (fresh clone; no ../shared needed). A few cases also run the real
executable in a fresh interpreter.
"""

import os
import subprocess
import tempfile
import unittest

import torch

import i2a_test_support as sup
from i2a_export.checkpoint import load_checkpoint



class _Evil:
    """Pickles as a call of os.system: loading must refuse, not run it."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


class ExportErrors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-export-errors-")
        ck, cls.args, _ = sup.fixture_export_args(sup.TINY)
        cls.sd, _ = load_checkpoint(ck)
        cls.good = ck

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def save_sd(self, name, edit, official=True):
        sd = {k: v.clone() for k, v in self.sd.items()}
        edit(sd)
        p = self.path(name + ".pth")
        obj = {"weight": {"module." + k: v for k, v in sd.items()}, "optimizer": {}, "iter": 0,
               "best_loss": None} if official else sd
        torch.save(obj, p)
        return p

    def expect_error(self, ck, phrase, args=None, out_name="out.i2a"):
        out = self.path(out_name)
        if os.path.exists(out):
            os.remove(out)
        argv = ([ck] if ck else []) + ["-o", out] + (self.args if args is None else args)
        rc, stdout, stderr = sup.run_export(argv)
        lines = stderr.splitlines()
        self.assertEqual(rc, 1, f"expected failure for {phrase!r}; stdout {stdout!r}")
        self.assertEqual(len(lines), 1, f"stderr must be one line, got {stderr!r}")
        self.assertTrue(lines[0].startswith("i2a-export: "), lines[0])
        self.assertIn(phrase, lines[0])
        self.assertFalse(os.path.exists(out), "a failed export left an output file")
        self.assertFalse(os.path.exists(out + ".tmp"), "a failed export left a temporary file")
        return lines[0]

    # -- not a checkpoint -------------------------------------------------
    def test_random_bytes(self):
        p = self.path("noise.pth")
        with open(p, "wb") as f:
            f.write(os.urandom(4096))
        self.expect_error(p, "is not a PyTorch checkpoint")

    def test_text_file(self):
        p = self.path("text.pth")
        with open(p, "w") as f:
            f.write('{"weight": 1}\n')
        self.expect_error(p, "is not a PyTorch checkpoint")

    def test_truncated_checkpoint(self):
        with open(self.good, "rb") as f:
            data = f.read()
        p = self.path("truncated.pth")
        with open(p, "wb") as f:
            f.write(data[: len(data) // 2])
        self.expect_error(p, "is not a PyTorch checkpoint")

    def test_pickled_list(self):
        p = self.path("list.pth")
        torch.save([1, 2, 3], p)
        self.expect_error(p, "is not a checkpoint: expected")

    def test_weight_not_a_dict(self):
        p = self.path("weight5.pth")
        torch.save({"weight": 5, "iter": 0}, p)
        self.expect_error(p, "checkpoint['weight'] is a int")

    def test_non_tensor_entry(self):
        p = self.path("nontensor.pth")
        torch.save({"weight": {"module.a": 1}}, p)
        self.expect_error(p, "'module.a' is a int, not a tensor")

    def test_missing_file(self):
        self.expect_error(self.path("nope.pth"), "no such file")

    def test_code_in_pickle_is_refused_not_run(self):
        marker = self.path("pwned")
        p = self.path("evil.pth")
        torch.save({"weight": {"module.x": torch.zeros(1)}, "optimizer": _Evil(marker)}, p)
        self.expect_error(p, "refers to 'posix.system'")
        self.assertFalse(os.path.exists(marker), "loading the checkpoint ran code")

    # -- keys and shapes ----------------------------------------------------
    def test_missing_key(self):
        p = self.save_sd("missing", lambda sd: sd.pop("prediction_head.position_predictor.2.bias"))
        self.expect_error(p, "missing key 'prediction_head.position_predictor.2.bias'")

    def test_missing_batchnorm_statistic(self):
        p = self.save_sd("missing_bn", lambda sd: sd.pop("encoder.backbone.layer1.0.bn2.running_var"))
        self.expect_error(p, "missing key 'encoder.backbone.layer1.0.bn2.running_var'")

    def test_missing_core_key(self):
        p = self.save_sd("missing_core", lambda sd: sd.pop("prediction_head.traj_encoder.weight"))
        self.expect_error(p, "missing key 'prediction_head.traj_encoder.weight'")

    def test_unexpected_key(self):
        p = self.save_sd("unexpected", lambda sd: sd.__setitem__("prediction_head.extra.weight", torch.zeros(2)))
        self.expect_error(p, "unexpected key 'prediction_head.extra.weight'")

    def test_shape_fits_no_architecture(self):
        p = self.save_sd("traj7", lambda sd: sd.__setitem__("prediction_head.traj_encoder.weight", torch.zeros(24, 7)))
        self.expect_error(p, "'prediction_head.traj_encoder.weight': expected (F, 9)")

    def test_shape_mismatch_deep_inside(self):
        name = "prediction_head.cross_attn.attn_layers.1.multihead_attn.in_proj_weight"
        p = self.save_sd("inproj", lambda sd: sd.__setitem__(name, torch.zeros(72, 23)))
        self.expect_error(p, f"tensor '{name}': expected shape (72, 24), got (72, 23)")

    def test_gripper_embedding_fits_neither_architecture(self):
        p = self.save_sd("grip", lambda sd: sd.__setitem__("prediction_head.curr_gripper_emb.0.weight",
                                                           torch.zeros(24, 24 * 5)))
        self.expect_error(p, "'prediction_head.curr_gripper_emb.0.weight': expected (24, 96)")

    def test_quaternion_head_not_supported(self):
        def edit(sd):
            sd["prediction_head.rotation_predictor.2.weight"] = torch.zeros(4, 24)
            sd["prediction_head.rotation_predictor.2.bias"] = torch.zeros(4)
        self.expect_error(self.save_sd("quat", edit), "only the 6D rotation")

    def test_wrong_dtype(self):
        p = self.save_sd("f64", lambda sd: sd.__setitem__(
            "prediction_head.traj_encoder.bias", sd["prediction_head.traj_encoder.bias"].double()))
        self.expect_error(p, "'prediction_head.traj_encoder.bias': expected dtype float32, got float64")

    def test_duplicate_after_prefix_strip(self):
        p = self.path("dup.pth")
        torch.save({"module.a": torch.zeros(1), "a": torch.zeros(1)}, p)
        self.expect_error(p, "duplicates 'a'")

    # -- values ------------------------------------------------------------
    def test_nan_weight(self):
        name = "prediction_head.self_attn.ffw_layers.0.linear1.weight"
        def edit(sd):
            sd[name][3, 4] = float("nan")
        self.expect_error(self.save_sd("nan", edit), f"tensor '{name}' holds 1 non-finite value(s) (first at index (3, 4)")

    def test_inf_batchnorm_variance(self):
        name = "encoder.backbone.layer3.2.bn1.running_var"
        def edit(sd):
            sd[name][0] = float("inf")
        self.expect_error(self.save_sd("inf", edit), f"tensor '{name}' holds 1 non-finite")

    def test_negative_batchnorm_variance(self):
        name = "encoder.backbone.bn2.running_var"
        def edit(sd):
            sd[name][0] = -1.0
        self.expect_error(self.save_sd("negvar", edit), f"tensor '{name}' has negative variances")

    # -- options -----------------------------------------------------------
    def opts(self, **replace):
        a = list(self.args)
        i = a.index("--bounds")
        a[i:i + 2] = []          # the tests give their own bounds
        return a + replace.get("extra", [])

    def test_bounds_missing(self):
        self.expect_error(self.good, "workspace bounds missing", args=self.opts())

    def test_bounds_min_not_below_max(self):
        self.expect_error(self.good, "must be < max",
                          args=self.opts(extra=["--bounds", "0", "0", "0", "1", "-1", "1"]))

    def test_bounds_wrong_count(self):
        self.expect_error(self.good, "expected one file or six numbers",
                          args=self.opts(extra=["--bounds", "0", "0", "0", "1", "1"]))

    def test_bounds_npy_shape(self):
        import numpy as np
        p = self.path("b.npy")
        np.save(p, np.zeros(6))
        self.expect_error(self.good, "expected [[min x, y, z], [max x, y, z]] (2, 3)",
                          args=self.opts(extra=["--bounds", p]))

    def test_bounds_json_unknown_task(self):
        p = self.path("b.json")
        with open(p, "w") as f:
            f.write('{"stack_cups": [[0, 0, 0], [1, 1, 1]]}')
        self.expect_error(self.good, "no task 'nope'", args=self.opts(extra=["--bounds", p, "--task", "nope"]))

    def test_bounds_json_broken(self):
        p = self.path("broken.json")
        with open(p, "w") as f:
            f.write('{"stack_cups": [[0, 0, 0], [1, 1')
        self.expect_error(self.good, "cannot read JSON", args=self.opts(extra=["--bounds", p]))

    def test_task_without_json(self):
        self.expect_error(self.good, "--task only applies",
                          args=self.opts(extra=["--bounds", *"0 0 0 1 1 1".split(), "--task", "x"]))

    def test_heads_do_not_divide(self):
        self.expect_error(self.good, "not divisible by 5 heads", args=self.args + ["--heads", "5"])

    def test_image_size_not_multiple_of_32(self):
        self.expect_error(self.good, "image_size: expected multiples of 32",
                          args=self.args + ["--image-size", "64", "48"])

    def test_unknown_option(self):
        self.expect_error(self.good, "unrecognized arguments: --frobnicate", args=self.args + ["--frobnicate"])

    def test_rotation_choice(self):
        self.expect_error(self.good, "invalid choice: 'quat'", args=self.args + ["--rotation", "quat"])

    def test_output_folder_missing(self):
        out = os.path.join(self.tmp.name, "no", "such", "dir", "p.i2a")
        rc, _, err = sup.run_export([self.good, "-o", out] + self.args)
        self.assertEqual(rc, 1)
        self.assertIn("does not exist", err)
        self.assertEqual(len(err.splitlines()), 1)

    def test_real_script_one_line(self):
        script = os.path.join(sup.EXPORTER, "i2a-export")
        p = self.path("noise2.pth")
        with open(p, "wb") as f:
            f.write(b"\x00" * 100)
        for argv, phrase in (([p, "-o", self.path("x.i2a")] + self.args, "is not a PyTorch checkpoint"),
                             ([self.good, "-o", self.path("x.i2a")], "workspace bounds missing"),
                             (["-o", self.path("x.i2a")], "missing CHECKPOINT")):
            proc = subprocess.run([script] + argv, capture_output=True, text=True)
            self.assertEqual(proc.returncode, 1, proc.stderr)
            self.assertEqual(proc.stdout, "")
            lines = proc.stderr.splitlines()
            self.assertEqual(len(lines), 1, proc.stderr)
            self.assertTrue(lines[0].startswith("i2a-export: ") and phrase in lines[0], lines[0])
            self.assertFalse(os.path.exists(self.path("x.i2a")))


if __name__ == "__main__":
    unittest.main()
