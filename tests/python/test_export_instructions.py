"""`i2a-export --instructions PKL -o DIR`: the official pickle layout and the
accepted variants, byte-determinism, the output a runtime reads, and the
failures (bad file, bad shapes, code in the pickle refused, not run)."""

import filecmp
import json
import os
import pickle
import tempfile
import unittest

import numpy as np
import torch

import i2a_test_support as sup


class _Evil:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


class Instructions(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="i2a-instr-")
        gen = torch.Generator().manual_seed(9)
        self.data = {"stack_cups": {0: torch.randn(2, 53, 512, generator=gen),
                                    3: torch.randn(1, 53, 512, generator=gen)},
                     "place_cups": {1: torch.randn(3, 53, 512, generator=gen)}}
        self.pkl = self.write("instructions.pkl", self.data)

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, obj):
        p = os.path.join(self.tmp.name, name)
        with open(p, "wb") as f:
            pickle.dump(obj, f)
        return p

    def convert(self, pkl, out):
        return sup.run_export(["--instructions", pkl, "-o", out])

    def test_official_layout(self):
        out = os.path.join(self.tmp.name, "instr")
        rc, stdout, err = self.convert(self.pkl, out)
        self.assertEqual(rc, 0, err)
        with open(os.path.join(out, "index.json")) as f:
            index = json.load(f)
        self.assertEqual(index["format"], "i2a-instructions 1")
        self.assertEqual((index["tokens"], index["dim"]), (53, 512))
        self.assertEqual([(e["task"], e["variation"], e["count"]) for e in index["entries"]],
                         [("place_cups", 1, 3), ("stack_cups", 0, 2), ("stack_cups", 3, 1)])
        for e in index["entries"]:
            a = np.load(os.path.join(out, e["file"]))
            self.assertEqual(a.dtype, np.float32)
            np.testing.assert_array_equal(a, self.data[e["task"]][e["variation"]].numpy())

    def test_deterministic_and_rewritable(self):
        a, b = os.path.join(self.tmp.name, "a"), os.path.join(self.tmp.name, "b")
        self.assertEqual(self.convert(self.pkl, a)[0], 0)
        self.assertEqual(self.convert(self.pkl, b)[0], 0)
        self.assertEqual(self.convert(self.pkl, a)[0], 0)      # overwrite its own output
        cmp = filecmp.dircmp(a, b)
        self.assertEqual((cmp.left_only, cmp.right_only, cmp.diff_files), ([], [], []))
        for sub in cmp.subdirs.values():
            self.assertEqual(sub.diff_files, [])

    def test_other_accepted_layouts(self):
        arr = np.random.default_rng(1).normal(size=(53, 512)).astype(np.float32)
        for obj in ({"t": torch.from_numpy(arr)}, {"t": [arr, arr]}, {"t": arr[None]}):
            out = os.path.join(self.tmp.name, "x")
            rc, _, err = self.convert(self.write("x.pkl", obj), out)
            self.assertEqual(rc, 0, err)
            a = np.load(os.path.join(out, "t", "var0.npy"))
            self.assertEqual(a.shape[1:], (53, 512))
            np.testing.assert_array_equal(a[0], arr)

    def expect_error(self, pkl, phrase, out_name="bad"):
        out = os.path.join(self.tmp.name, out_name)
        rc, _, err = self.convert(pkl, out)
        self.assertEqual(rc, 1)
        self.assertEqual(len(err.splitlines()), 1, err)
        self.assertIn(phrase, err)
        self.assertFalse(os.path.exists(out))
        self.assertEqual([n for n in os.listdir(self.tmp.name) if n.startswith(".i2a-instructions-")], [])

    def test_errors(self):
        junk = os.path.join(self.tmp.name, "junk.pkl")
        with open(junk, "wb") as f:
            f.write(b"not a pickle at all")
        self.expect_error(junk, "is not an instructions pickle")
        self.expect_error(self.write("list.pkl", [1, 2]), "expected a dict task -> instructions")
        self.expect_error(self.write("shape.pkl", {"t": {0: torch.zeros(53)}}), "expected (n, tokens, dim)")
        self.expect_error(self.write("mixed.pkl", {"a": torch.zeros(1, 53, 512), "b": torch.zeros(1, 53, 64)}),
                          "token shapes differ")
        self.expect_error(self.write("nan.pkl", {"a": torch.full((1, 2, 3), float("nan"))}), "NaN or Inf")
        self.expect_error(self.write("name.pkl", {"../up": torch.zeros(1, 2, 3)}), "not a plain name")
        self.expect_error(os.path.join(self.tmp.name, "missing.pkl"), "no such file")

    def test_code_in_pickle_is_refused_not_run(self):
        marker = os.path.join(self.tmp.name, "pwned")
        self.expect_error(self.write("evil.pkl", {"t": _Evil(marker)}), "refers to 'posix.system'")
        self.assertFalse(os.path.exists(marker))

    def test_will_not_clobber_other_folders(self):
        other = os.path.join(self.tmp.name, "precious")
        os.makedirs(other)
        with open(os.path.join(other, "keep.txt"), "w") as f:
            f.write("x")
        rc, _, err = self.convert(self.pkl, other)
        self.assertEqual(rc, 1)
        self.assertIn("not overwriting", err)
        self.assertTrue(os.path.isfile(os.path.join(other, "keep.txt")))


if __name__ == "__main__":
    unittest.main()
