"""The tuning tests use the shared fixtures of ``tests/conftest.py`` and the helpers of ``tests/helpers.py``."""

from __future__ import annotations

# re-exported for tests written before tests/helpers.py; import from tests.helpers
from tests.helpers import TINY, TINY_JSON, TINY_TUNE_ARGS

__all__ = ["TINY", "TINY_JSON", "TINY_TUNE_ARGS"]
