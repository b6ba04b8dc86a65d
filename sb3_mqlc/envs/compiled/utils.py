"""``highway_env.utils`` in compiled form: the scalar helpers every kernel uses, same operations.

Numba is a core dependency; :mod:`sb3_mqlc.envs.compiled.checks` decides at first use which of
NumPy's transcendental functions these kernels may replace by libm on this machine.
"""

from __future__ import annotations

import math
from typing import Any

from numba import njit
from numba.core import types
from numba.extending import intrinsic

jit = njit(cache=True, nogil=True)
"""Every kernel: compiled once per machine and cached on disk (``scripts/setup.sh`` warms the cache)."""


@intrinsic
def _fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.fma(*args)

    return sig, codegen


@jit
def dot_fma(a0: float, a1: float, b0: float, b1: float) -> float:
    return _fma(a1, b1, a0 * b0)  # type: ignore[call-arg]  # an intrinsic: typed by Numba


@jit
def dot_plain(a0: float, a1: float, b0: float, b1: float) -> float:
    return a0 * b0 + a1 * b1


@jit
def dot(a0: float, a1: float, b0: float, b1: float, fma_dot: bool) -> float:
    """``np.dot`` of two 2-vectors as NumPy computes it here (``fma_dot``: :func:`checks.compiled_primitives`)."""
    return dot_fma(a0, a1, b0, b1) if fma_dot else dot_plain(a0, a1, b0, b1)


@jit
def not_zero(x: float) -> float:
    """``utils.not_zero(x, eps=1e-2)``."""
    if abs(x) > 1e-2:
        return x
    elif x >= 0:
        return 1e-2
    return -1e-2


@jit
def clip(x: float, low: float, high: float) -> float:
    """``np.clip`` of a scalar: ``min(max(x, low), high)``, ties keeping ``x`` as NumPy's clip does."""
    x = low if low > x else x
    return high if high < x else x


@jit
def wrap_to_pi(x: float) -> float:
    """``utils.wrap_to_pi`` (Numba's float ``%`` is NumPy's ``remainder``, as Python's)."""
    return ((x + math.pi) % (2 * math.pi)) - math.pi
