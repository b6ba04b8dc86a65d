"""torch's CPU threads: one by default, so that a run never oversubscribes the machine.

MQLC's networks are small (a gradient step is a few hundred small ops), so torch's default of one
thread per core buys nothing and, as soon as anything else runs (the env, a second run, the
tests), its threads spin against each other: on a busy 2-core machine ``sb3-mqlc train`` ran 5-9x
slower with the default than with one thread. ``import sb3_mqlc`` therefore sets one thread unless
the user has said otherwise:

- ``SB3_MQLC_THREADS=n`` in the environment: ``n`` threads (``0``: leave torch's own default);
- else ``OMP_NUM_THREADS`` or ``MKL_NUM_THREADS`` set: the user chose, torch's setting stays;
- else one thread.

``sb3_mqlc.set_threads(n)`` (any time) and ``sb3-mqlc --threads n`` / ``sb3-mqlc <command>
--threads n`` set it explicitly.
"""

from __future__ import annotations

import os

ENV_VARIABLE = "SB3_MQLC_THREADS"


def default_threads() -> int | None:
    """The thread count ``import sb3_mqlc`` applies (``None``: leave torch's setting alone)."""
    given = os.environ.get(ENV_VARIABLE, "").strip()
    if given:
        try:
            value = int(given)
        except ValueError:
            raise ValueError(f"{ENV_VARIABLE} must be an integer >= 0 (0: torch's default), got {given!r}") from None
        if value < 0:
            raise ValueError(f"{ENV_VARIABLE} must be an integer >= 0 (0: torch's default), got {given!r}")
        return value or None
    if os.environ.get("OMP_NUM_THREADS") or os.environ.get("MKL_NUM_THREADS"):
        return None
    return 1


def set_threads(threads: int | None) -> None:
    """``torch.set_num_threads(threads)``; ``None`` or ``0`` leaves it as it is.

    :param threads: intra-op CPU threads of torch (>= 1), or ``None`` / ``0``
    """
    if threads is None or threads == 0:
        return
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise ValueError(f"threads must be an integer >= 1 (or 0 / None: unchanged), got {threads!r}")
    import torch

    torch.set_num_threads(threads)
