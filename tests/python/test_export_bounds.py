"""Workspace bounds: the official JSON (union over tasks, or --task), .npy,
six numbers; the buffer; and what ends up in the policy file's metadata."""

import json
import os
import tempfile
import unittest

import numpy as np

import i2a_test_support as sup
from i2a_export.bounds import parse_bounds
from i2a_export.errors import ExportError
from i2a_export.policy_file import read_policy

TASKS = {"close_jar": [[-0.3, -0.2, 0.8], [0.2, 0.4, 1.1]],
         "stack_cups": [[-0.1, -0.5, 0.75], [0.6, 0.1, 1.4]]}


class Bounds(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="i2a-bounds-")
        cls.json = os.path.join(cls.tmp.name, "bounds.json")
        with open(cls.json, "w") as f:
            json.dump(TASKS, f)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_json_union_like_the_official_evaluation(self):
        b, src = parse_bounds([self.json], None, 0.04)
        lo = np.min([TASKS[t][0] for t in TASKS], axis=0) - 0.04
        hi = np.max([TASKS[t][1] for t in TASKS], axis=0) + 0.04
        np.testing.assert_array_equal(b, np.stack([lo, hi]))
        self.assertIn("union of 2 tasks", src)

    def test_json_one_task(self):
        b, src = parse_bounds([self.json], "close_jar", 0.0)
        np.testing.assert_array_equal(b, np.array(TASKS["close_jar"]))
        self.assertIn("task close_jar", src)

    def test_npy_and_numbers(self):
        p = os.path.join(self.tmp.name, "b.npy")
        box = np.array([[-1.0, -2, 0.5], [1, 2, 1.5]])
        np.save(p, box)
        np.testing.assert_array_equal(parse_bounds([p], None, 0.0)[0], box)
        nums = [str(v) for v in box.reshape(-1)]
        got, src = parse_bounds(nums, None, 0.1)
        np.testing.assert_array_equal(got, box + np.array([[-0.1], [0.1]]))
        self.assertIn("command line", src)

    def test_errors(self):
        for args, task, phrase in (([], None, "missing"), (["nope.json"], None, "no such file"),
                                   (["a", "b"], None, "one file or six"),
                                   (["0", "0", "0", "1", "1", "x"], None, "six numbers")):
            with self.assertRaisesRegex(ExportError, phrase):
                parse_bounds(args, task, 0.0)
        with self.assertRaisesRegex(ExportError, "buffer"):
            parse_bounds([self.json], None, -1.0)
        with self.assertRaisesRegex(ExportError, "must be finite"):
            parse_bounds(["0", "0", "0", "1", "1", "nan"], None, 0.0)

    def test_json_bounds_reach_the_metadata(self):
        ck, args, _ = sup.fixture_export_args(sup.TINY)
        i = args.index("--bounds")
        args = args[:i] + args[i + 4:]          # drop --bounds X --bounds-buffer 0
        out = os.path.join(self.tmp.name, "p.i2a")
        rc, _, err = sup.run_export([ck, "-o", out, "--bounds", self.json, "--task", "stack_cups"] + args)
        self.assertEqual(rc, 0, err)
        meta, _ = read_policy(out)
        want = np.array(TASKS["stack_cups"]) + np.array([[-0.04], [0.04]])
        np.testing.assert_array_equal(np.array(meta["workspace.bounds"]).reshape(2, 3), want)
        self.assertEqual(meta["workspace.bounds_buffer"], 0.04)
        self.assertEqual(meta["workspace.bounds_source"], "bounds.json task stack_cups, buffer 0.04")


if __name__ == "__main__":
    unittest.main()
