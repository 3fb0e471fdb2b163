"""The i2a-export command (exporter/i2a-export runs main()).

  i2a-export CHECKPOINT -o POLICY [--bounds FILE|6 numbers] [--task NAME]
             [--bounds-buffer 0.04] [--fps-factor 5] [--steps 100]
             [--inference-steps N] [--rotation 6D] [--quaternion xyzw|wxyz]
             [--heads 8] [--cameras 2] [--image-size H W] [--no-instruction]
             [--instruction-tokens 53] [--relative] [--verify ...]
  i2a-export --instructions instructions.pkl -o DIR

Exit 0 on success; 1 with exactly one line `i2a-export: MESSAGE` on stderr
on any failure (usage errors included). Output files are written to a
temporary name and renamed, so a failed run leaves no partial file.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional

import torch

from i2a_reference.config import ConfigError, infer_config
from i2a_reference.model import InputError

from . import EXPORTER_NAME, EXPORTER_VERSION
from .bounds import parse_bounds
from .checkpoint import load_checkpoint
from .convert import policy_tensors
from .errors import ExportError
from .instructions import convert_instructions
from .metadata import build_metadata
from .policy_file import PolicyFileError, write_policy


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 1 (not argparse's usage + exit 2)
        raise ExportError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=EXPORTER_NAME,
                description="Freeze an Imagine2Act / 3D Diffuser Actor checkpoint into an i2a "
                            "policy file (model_format/SPEC.md).")
    p.add_argument("checkpoint", nargs="?", help="official best.pth / last.pth, or a bare state dict")
    p.add_argument("-o", "--output", required=True, help="policy file to write (or folder with --instructions)")
    p.add_argument("--instructions", metavar="PKL", help="convert an official instructions.pkl instead")
    g = p.add_argument_group("workspace bounds (not in the checkpoint; required)")
    g.add_argument("--bounds", nargs="+", metavar="B",
                   help="bounds JSON (task -> [[min],[max]]), a (2,3) .npy, or MINX MINY MINZ MAXX MAXY MAXZ")
    g.add_argument("--task", help="use this task of the bounds JSON instead of the union over all tasks")
    g.add_argument("--bounds-buffer", type=float, default=0.04,
                   help="metres subtracted from min and added to max (default 0.04; 0 if already applied)")
    o = p.add_argument_group("settings the checkpoint does not hold (paper defaults)")
    o.add_argument("--fps-factor", type=int, default=5)
    o.add_argument("--steps", type=int, default=100, help="diffusion timesteps T (train and inference)")
    o.add_argument("--inference-steps", type=int, default=None, help="denoising steps (default: --steps)")
    o.add_argument("--rotation", default="6D", choices=["6D"])
    o.add_argument("--quaternion", default="xyzw", choices=["xyzw", "wxyz"])
    o.add_argument("--heads", type=int, default=8, help="attention heads (not visible in shapes)")
    o.add_argument("--cameras", type=int, default=2, help="cameras per observation")
    o.add_argument("--image-size", type=int, nargs=2, default=[256, 256], metavar=("H", "W"))
    o.add_argument("--no-instruction", action="store_true", help="the policy runs without instruction")
    o.add_argument("--instruction-tokens", type=int, default=53)
    o.add_argument("--relative", action="store_true", help="the policy was trained with relative actions")
    v = p.add_argument_group("verification")
    v.add_argument("--verify", action="store_true",
                   help="run the PyTorch reference on the checkpoint and on the written file and compare")
    v.add_argument("--verify-seed", type=int, default=0)
    v.add_argument("--verify-batch", type=int, default=1)
    v.add_argument("--verify-length", type=int, default=1)
    v.add_argument("--i2a", metavar="BINARY", help="with --verify: also compare the C++ runtime (i2a infer)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--version", action="version", version=f"{EXPORTER_NAME} {EXPORTER_VERSION}")
    return p


def _export(a) -> int:
    if not a.checkpoint:
        raise ExportError("missing CHECKPOINT (give it before --bounds, which takes one file or "
                          "six numbers; or use --instructions PKL -o DIR)")
    out = a.output
    out_dir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out_dir):
        raise ExportError(f"output folder '{out_dir}' does not exist")
    if os.path.exists(a.checkpoint) and os.path.exists(out) and os.path.samefile(a.checkpoint, out):
        raise ExportError("output would overwrite the checkpoint")
    # Bounds first: a missing option should not cost a checkpoint load.
    bounds, source = parse_bounds(a.bounds, a.task, a.bounds_buffer)
    t0 = time.monotonic()
    sd, info = load_checkpoint(a.checkpoint)
    cfg = infer_config(sd, num_heads=a.heads, num_cameras=a.cameras, image_size=tuple(a.image_size),
                       use_instruction=not a.no_instruction, instruction_tokens=a.instruction_tokens,
                       fps_factor=a.fps_factor, steps=a.steps, inference_steps=a.inference_steps,
                       rotation=a.rotation, quaternion_order=a.quaternion, relative=a.relative,
                       workspace_bounds=bounds)
    if not cfg.vl_attention_ffn:
        raise ExportError("'encoder.vl_attention' layers have no FFN (ffn_12); format 1.0 needs it")
    tensors = policy_tensors(sd, cfg)
    meta = build_metadata(cfg, info["name"], info["sha256"], a.bounds_buffer, source)
    size = write_policy(out, meta, tensors)
    elapsed = time.monotonic() - t0
    if not a.quiet:
        n = sum(t.size for _, t in tensors)
        print(f"{EXPORTER_NAME}: wrote {out}: {cfg.architecture}, F={cfg.embedding_dim}, "
              f"nhist={cfg.nhist}, backbone width {cfg.backbone_width} layers "
              f"{tuple(cfg.backbone_layers)}, {len(tensors)} tensors, {n} values, {size} bytes, "
              f"from {info['format']} checkpoint {info['name']} (sha256 {info['sha256'][:12]}...), "
              f"{elapsed:.2f} s")
    if a.verify:
        from .verify import verify_export
        failures = verify_export(sd, cfg, out, seed=a.verify_seed, batch=a.verify_batch,
                                 length=a.verify_length, i2a=a.i2a,
                                 log=(lambda s: None) if a.quiet else print)
        if failures:
            raise ExportError(f"verify failed: {failures[0]}"
                              + (f" (and {len(failures) - 1} more)" if len(failures) > 1 else ""))
        if not a.quiet:
            print(f"{EXPORTER_NAME}: verify passed")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    torch.set_num_threads(int(os.environ.get("I2A_EXPORT_THREADS", "1")))
    try:
        a = build_parser().parse_args(argv)
        if a.instructions:
            if a.checkpoint:
                raise ExportError("give either CHECKPOINT or --instructions, not both")
            index = convert_instructions(a.instructions, a.output)
            if not a.quiet:
                print(f"{EXPORTER_NAME}: wrote {a.output}: {len(index['entries'])} task variations, "
                      f"tokens {index['tokens']} x {index['dim']}")
            return 0
        return _export(a)
    except (ExportError, ConfigError, InputError, PolicyFileError) as e:
        print(f"{EXPORTER_NAME}: {str(e).splitlines()[0] if str(e) else type(e).__name__}",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{EXPORTER_NAME}: interrupted", file=sys.stderr)
        return 1
    except Exception as e:  # noqa: BLE001 - the contract is one line and exit 1
        if os.environ.get("I2A_EXPORT_DEBUG"):
            raise
        print(f"{EXPORTER_NAME}: internal error: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}",
              file=sys.stderr)
        return 1
