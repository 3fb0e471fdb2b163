#!/usr/bin/python3
"""ctest entry point for one Python test module: runs it verbosely and exits
0 on success, 1 on any failure or error, and 77 (ctest's SKIP_RETURN_CODE
here) when every test skipped, e.g. without ../shared, so ctest reports the
skip instead of a pass."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def main(argv):
    if len(argv) != 1:
        print("usage: run_unittest.py MODULE", file=sys.stderr)
        return 2
    suite = unittest.defaultTestLoader.loadTestsFromName(argv[0])
    result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.testsRun == 0 or len(result.skipped) == result.testsRun:
        return 77
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
