"""i2a_reference: the project's own PyTorch re-implementation of the
Imagine2Act / 3D Diffuser Actor policy, written from the policy document
(docs: ../shared/docs/imagine2act-policy.md) and checked against the official
golden data. Entry points: config.infer_config, model.run_policy.
"""

from .config import PolicyConfig, ConfigError, infer_config
from .model import InputError, run_policy

__all__ = ["PolicyConfig", "ConfigError", "infer_config", "InputError", "run_policy"]
