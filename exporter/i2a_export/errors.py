"""The exporter's one error type: a one-line message naming the problem.

The command prints it as `i2a-export: MESSAGE` on stderr and exits 1.
"""


class ExportError(Exception):
    pass
