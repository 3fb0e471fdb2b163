#!/usr/bin/python3
"""Writes a paper-size Imagine2Act checkpoint with seeded random weights.

Official key names, order, shapes and save format (including CLIP's unused
attention pool and the optimizer state): F = 120, 8 heads, nhist 3, RN50
width 64, 41,983,662 parameters, 168 MB. For measuring the exporter and the
runtime at the paper's size where no trained checkpoint is at hand; never
commit its output.

Usage: make_paper_checkpoint.py OUT.pth [--seed N]
"""

import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from i2a_reference.config import PolicyConfig  # noqa: E402
from i2a_reference.layout import attnpool_shapes  # noqa: E402
from i2a_reference.random_policy import official_checkpoint, random_state_dict  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = PolicyConfig()
    gen = torch.Generator().manual_seed(args.seed)
    sd = random_state_dict(cfg, gen, attnpool=attnpool_shapes(cfg.backbone_width))
    torch.save(official_checkpoint(sd), args.out)
    print(f"wrote {args.out}: {sum(v.numel() for v in sd.values())} values, seed {args.seed}")


if __name__ == "__main__":
    main()
