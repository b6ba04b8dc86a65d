"""Where a study lives and how workers share it: storages, the claim lock, sampler, pruner, study.

One study lives in one Optuna storage. The default is a local journal file (no server); a
``postgresql://`` (or any SQLAlchemy) URL is passed through to Optuna's RDB storage, and every
process, on any machine, that runs ``sb3-mqlc tune`` with the same ``--storage`` and
``--study-name`` works on the same study. :class:`ClaimLock` is held in the storage's own medium
(a PostgreSQL advisory lock, or an ``flock`` beside a journal / SQLite file).
"""

from __future__ import annotations

import contextlib
import threading
import zlib
from collections.abc import Iterator
from pathlib import Path

import optuna
from optuna.pruners import BasePruner, MedianPruner, NopPruner, SuccessiveHalvingPruner
from optuna.samplers import BaseSampler, RandomSampler, TPESampler


# --- storage ---------------------------------------------------------------------------------------
def is_url(storage: str) -> bool:
    return "://" in storage


def safe_storage_name(storage: str) -> str:
    """``storage`` with any password hidden (for logs and reports)."""
    if not is_url(storage):
        return storage
    try:
        from sqlalchemy.engine import make_url

        return make_url(storage).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - a name for a log line only
        return storage.split("@")[-1]


def resolve_storage(storage: str) -> optuna.storages.BaseStorage | str:
    """An Optuna storage from ``--storage``.

    - a path ending in ``.log`` (or any path without a scheme): Optuna's journal file
      (``JournalStorage(JournalFileBackend(path))``), rl-zoo3's convention; its folder is created;
    - a path ending in ``.db`` / ``.sqlite`` / ``.sqlite3``: SQLite at that path;
    - a URL (``sqlite:///...``, ``postgresql://user:pw@host:port/db``, ``mysql://...``): passed
      through to Optuna's RDB storage.
    """
    if is_url(storage):
        return storage
    path = Path(storage)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix in (".db", ".sqlite", ".sqlite3"):
        return f"sqlite:///{path}"
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str(path)))


class ClaimLock:
    """Serialises "count the study's trials, then create one" across threads, processes and machines.

    PostgreSQL: a transaction-scoped advisory lock keyed by the study name. Journal and SQLite
    files: ``flock`` on ``<file>.claim.lock``. Other databases: threads of this process only.
    """

    def __init__(self, storage: str, study_name: str) -> None:
        self._thread_lock = threading.Lock()
        self._key = zlib.crc32(f"sb3_mqlc-tune:{study_name}".encode()) & 0x7FFFFFFF
        self._engine = None
        self._lock_path: Path | None = None
        if storage.startswith(("postgresql", "postgres://")):
            import sqlalchemy

            self._engine = sqlalchemy.create_engine(storage, poolclass=sqlalchemy.pool.NullPool)
        elif storage.startswith("sqlite:///"):
            self._lock_path = Path(storage[len("sqlite:///") :] + ".claim.lock")
        elif not is_url(storage):
            self._lock_path = Path(storage + ".claim.lock")

    @contextlib.contextmanager
    def hold(self) -> Iterator[None]:
        with self._thread_lock:
            if self._engine is not None:
                import sqlalchemy

                with self._engine.begin() as conn:  # the lock goes with the commit
                    conn.execute(sqlalchemy.text("SELECT pg_advisory_xact_lock(:k)"), {"k": self._key})
                    yield
            elif self._lock_path is not None:
                try:
                    import fcntl
                except ImportError:  # not POSIX: threads only
                    yield
                    return
                with open(self._lock_path, "a") as fh:
                    fcntl.flock(fh, fcntl.LOCK_EX)
                    try:
                        yield
                    finally:
                        fcntl.flock(fh, fcntl.LOCK_UN)
            else:
                yield

    def close(self) -> None:
        if self._engine is not None:
            self._engine.dispose()


# --- sampler, pruner, study ------------------------------------------------------------------------
def create_sampler(name: str, seed: int | None = None, n_startup_trials: int = 5) -> BaseSampler:
    """``"tpe"`` (multivariate TPE, rl-zoo3's default) or ``"random"``."""
    if name == "tpe":
        return TPESampler(n_startup_trials=n_startup_trials, seed=seed, multivariate=True)
    if name == "random":
        return RandomSampler(seed=seed)
    raise ValueError(f"unknown sampler {name!r}; choose tpe or random")


def create_pruner(name: str, n_evaluations: int = 4, n_startup_trials: int = 5) -> BasePruner:
    """``"median"`` (warm-up: a third of the evaluations), ``"halving"`` or ``"none"`` (rl-zoo3's)."""
    if name == "median":
        return MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_evaluations // 3)
    if name == "halving":
        return SuccessiveHalvingPruner(min_resource=1, reduction_factor=4, min_early_stopping_rate=0)
    if name == "none":
        return NopPruner()
    raise ValueError(f"unknown pruner {name!r}; choose median, halving or none")


def create_study(
    storage: str,
    study_name: str,
    sampler: BaseSampler | None = None,
    pruner: BasePruner | None = None,
) -> optuna.Study:
    """Create the study, or load it if it exists (``load_if_exists=True``), maximising Reward.

    Workers that start together on a fresh database would race to create Optuna's tables; the
    storage is therefore opened under a database-wide :class:`ClaimLock`.
    """
    schema_lock = ClaimLock(storage, "__optuna_schema__")
    try:
        with schema_lock.hold():
            return optuna.create_study(
                storage=resolve_storage(storage),
                study_name=study_name,
                sampler=sampler,
                pruner=pruner,
                direction="maximize",
                load_if_exists=True,
            )
    finally:
        schema_lock.close()
