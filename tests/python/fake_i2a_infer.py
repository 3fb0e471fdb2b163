#!/usr/bin/python3
"""Stand-in for `i2a infer` in tests of --verify's runtime comparison: runs
the project's reference on the policy file with the given inputs and noise
and writes what the C++ tool writes. With env FAKE_I2A_SHIFT=x it adds x
metres to the output positions (a wrong runtime)."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "exporter"))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from i2a_export.metadata import config_from_metadata  # noqa: E402
from i2a_export.policy_file import read_policy  # noqa: E402
from i2a_reference.model import run_policy  # noqa: E402


def main(argv):
    if not argv or argv[0] != "infer":
        print("fake i2a: only 'infer'", file=sys.stderr)
        return 2
    a = dict(zip(argv[1::2], argv[2::2]))
    torch.set_num_threads(1)
    meta, tensors = read_policy(a["--policy"])
    load = lambda d: {f[:-4]: np.load(os.path.join(d, f)) for f in os.listdir(d) if f.endswith(".npy")}  # noqa: E731
    out, rec = run_policy({k: np.array(v) for k, v in tensors.items()}, config_from_metadata(meta),
                          load(a["--inputs"]), noise=load(a["--noise"]), record=True)
    rec["output_trajectory"][..., :3] += float(os.environ.get("FAKE_I2A_SHIFT", "0"))
    for k, v in rec.items():
        np.save(os.path.join(a["--out"], k + ".npy"), v)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
