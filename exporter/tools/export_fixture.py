#!/usr/bin/python3
"""Exports the policy of one fixture folder (fixtures/tiny, fixtures/tiny/ncam1,
fixtures/tiny/diffuser_actor, ...) with the options its manifest.json
records under "export_args", so tests get the policy file a fixture's
golden data belongs to without committing it.

Usage: export_fixture.py FIXTURE_DIR -o POLICY [extra i2a-export options]
Exit codes and messages are i2a-export's.
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from i2a_export.cli import main as export_main  # noqa: E402


def main(argv):
    if len(argv) < 3 or argv[1] != "-o":
        print("usage: export_fixture.py FIXTURE_DIR -o POLICY [i2a-export options]", file=sys.stderr)
        return 1
    d, out, extra = argv[0], argv[2], argv[3:]
    try:
        with open(os.path.join(d, "manifest.json")) as f:
            manifest = json.load(f)
        args = list(manifest["export_args"])
        ck = os.path.normpath(os.path.join(d, manifest["checkpoint"]))
    except (OSError, ValueError, KeyError) as e:
        print(f"i2a-export: fixture '{d}': no usable manifest.json ({e})", file=sys.stderr)
        return 1
    args = [os.path.join(d, a) if a.endswith(".npy") else a for a in args]
    return export_main([ck, "-o", out] + args + extra)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
