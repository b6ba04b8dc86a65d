"""The MQLC tests use the shared fixtures of ``tests/conftest.py`` and the helpers of ``tests/helpers.py``."""

from __future__ import annotations

# re-exported for tests written before tests/helpers.py; import from tests.helpers
from tests.helpers import SMALL_NETS, TINY, SpacesEnv, joint_box, make_tiny_env

__all__ = ["SMALL_NETS", "TINY", "SpacesEnv", "joint_box", "make_tiny_env"]
