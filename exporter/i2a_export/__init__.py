"""i2a_export: turns official Imagine2Act / 3D Diffuser Actor checkpoints into
i2a policy files (model_format/SPEC.md). The command is exporter/i2a-export;
see docs/exporter.md.
"""

EXPORTER_NAME = "i2a-export"
EXPORTER_VERSION = "0.1.0"
