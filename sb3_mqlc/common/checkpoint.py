"""Checkpoints of a training run that a later process resumes exactly (any SB3 off-policy algorithm).

A checkpoint is a folder ``<directory>/checkpoint_<num_timesteps>/`` holding

- ``model.zip``: SB3's save (parameters, both optimisers' states, ``num_timesteps``, the update
  and episode counters, the schedules' progress, exploration state, ``_last_obs``, the episode
  info buffer);
- ``replay_buffer.pkl``: the replay buffer (SB3's ``save_replay_buffer``);
- ``state.pkl``: the RNG states of Python, NumPy (the replay sampling) and torch (the exploration),
  of the model's action space (the warm-up's random actions), the pickled VecEnv (every
  simulator mid-episode, its RNG and the Monitor's counters), the run's ``settings`` and the
  caller's ``extra`` state (e.g. the evaluation curve so far).

It is written into a hidden temporary folder and renamed into place (atomic on POSIX), so a run
killed while saving leaves the previous checkpoint intact; only the last ``keep`` are kept.

:class:`CheckpointCallback` saves at the start of a rollout (after the previous gradient steps,
before the next env step), the one point of SB3's loop where no collection or update is half
done; a resumed ``learn()`` starts exactly there. With a VecEnv that can be pickled (``DummyVecEnv``
and wrappers of it) the resumed run then repeats the uninterrupted one number for number. A
``SubprocVecEnv`` keeps its envs in other processes: their state is not saved, the resumed run
resets them (the episode in progress is cut, as at a time limit) and a warning says so; the same
holds for any VecEnv that cannot be pickled.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import random
import shutil
import signal
import threading
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import SubprocVecEnv, VecEnv, VecEnvWrapper

CHECKPOINT_DIR = "checkpoints"
"""The checkpoint folder inside a run's output folder."""
PREFIX = "checkpoint_"
MODEL_FILE = "model.zip"
BUFFER_FILE = "replay_buffer.pkl"
STATE_FILE = "state.pkl"

_STRUCTURAL = ("policy_class", "policy_kwargs", "observation_space", "action_space", "n_envs", "device")
"""Saved attributes that the rebuilt model already has (from the same command) and must keep."""


@dataclass
class Checkpoint:
    """A restored checkpoint: where it was, its step count and the caller's ``extra`` state."""

    path: Path
    num_timesteps: int
    extra: dict[str, Any] = field(default_factory=dict)


def list_checkpoints(directory: str | os.PathLike) -> list[Path]:
    """The complete checkpoints under ``directory``, oldest first (``[]`` if there is none)."""
    root = Path(directory)
    if not root.is_dir():
        return []
    found = [p for p in root.iterdir() if p.is_dir() and p.name.startswith(PREFIX) and (p / STATE_FILE).exists()]
    return sorted(found, key=lambda p: int(p.name[len(PREFIX) :]))


def latest_checkpoint(directory: str | os.PathLike) -> Path | None:
    """The newest complete checkpoint under ``directory``, or ``None``."""
    found = list_checkpoints(directory)
    return found[-1] if found else None


def _innermost(venv: VecEnv) -> VecEnv:
    while isinstance(venv, VecEnvWrapper):
        venv = venv.venv
    return venv


def _env_state(model: BaseAlgorithm) -> bytes | None:
    """The pickled VecEnv, or ``None`` where its envs live in other processes or do not pickle."""
    env = model.get_env()
    if env is None or isinstance(_innermost(env), SubprocVecEnv):
        return None
    try:
        return cloudpickle.dumps(env)
    except (pickle.PicklingError, TypeError, AttributeError):  # e.g. an env holding a handle or a lock
        return None


def _rng_states(model: BaseAlgorithm) -> dict[str, Any]:
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),  # noqa: NPY002 - SB3's replay sampling uses the global RNG
        "torch": th.get_rng_state(),
        "action_space": model.action_space.np_random.bit_generator.state,
    }


def save_checkpoint(
    model: BaseAlgorithm,
    directory: str | os.PathLike,
    settings: dict[str, Any] | None = None,
    extra: dict[str, Any] | None = None,
    keep: int = 2,
) -> Path:
    """Write a checkpoint of ``model`` under ``directory`` atomically; delete all but the last ``keep``.

    :param model: the model being trained (an off-policy SB3 algorithm: its replay buffer is saved)
    :param directory: the run's checkpoint folder
    :param settings: what the run was made with (a resume with other settings is refused)
    :param extra: picklable caller state restored with the checkpoint (e.g. the evaluation curve)
    :param keep: checkpoints kept (1 or more)
    :return: the new checkpoint's folder
    """
    if keep < 1:
        raise ValueError(f"keep must be >= 1 checkpoint, got {keep!r}")
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    final = root / f"{PREFIX}{model.num_timesteps}"
    tmp = root / f".tmp-{PREFIX}{model.num_timesteps}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    model.save(tmp / MODEL_FILE)
    if isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
        model.save_replay_buffer(tmp / BUFFER_FILE)
    env_state = _env_state(model)
    if env_state is None and model.get_env() is not None:
        warnings.warn(
            f"the envs of {type(model.get_env()).__name__} run in other processes or cannot be pickled: their "
            "state is not checkpointed, a resumed run resets them and will not repeat the uninterrupted run exactly",
            stacklevel=2,
        )
    state = {
        "num_timesteps": model.num_timesteps,
        "settings": settings,
        "rng": _rng_states(model),
        "env": env_state,
        "extra": dict(extra or {}),
    }
    with open(tmp / STATE_FILE, "wb") as fh:
        pickle.dump(state, fh)
        fh.flush()
        os.fsync(fh.fileno())
    if final.exists():  # the same step saved again (e.g. a resumed run's first rollout): replace it
        shutil.rmtree(final)
    os.replace(tmp, final)
    for old in list_checkpoints(root)[:-keep]:
        shutil.rmtree(old, ignore_errors=True)
    return final


def restore_checkpoint(
    model: BaseAlgorithm, path: str | os.PathLike, settings: dict[str, Any] | None = None
) -> Checkpoint:
    """Put ``model`` (built as for the run, with its env) into the state saved at ``path``.

    Then ``model.learn(total - checkpoint.num_timesteps, reset_num_timesteps=False)`` continues
    the run (the schedules read ``num_timesteps / total``, as in the uninterrupted run).

    :param model: a model built by the same command (same class, spaces, hyperparameters)
    :param path: a checkpoint folder (:func:`latest_checkpoint`)
    :param settings: the run's settings; ``ValueError`` if the checkpoint was made with others
    :return: the checkpoint's step count and ``extra`` state
    """
    path = Path(path)
    with open(path / STATE_FILE, "rb") as fh:
        state = pickle.load(fh)  # noqa: S301 - the run's own file
    if settings is not None and state["settings"] is not None and state["settings"] != settings:
        raise ValueError(
            f"checkpoint {path} was made with other settings ({state['settings']}) than this run ({settings}); "
            "use another output folder or delete the checkpoints"
        )
    data, params, pytorch_variables = load_from_zip_file(path / MODEL_FILE, device=model.device)
    if data is None or params is None:
        raise ValueError(f"checkpoint {path} has no model data in {MODEL_FILE}")
    if data.get("policy_class") is not None and data["policy_class"] is not type(model.policy):
        raise ValueError(
            f"checkpoint {path} holds a {data['policy_class'].__name__} policy, this run builds "
            f"{type(model.policy).__name__}; use another output folder"
        )
    model.__dict__.update({key: value for key, value in data.items() if key not in _STRUCTURAL})
    model.set_parameters(params, exact_match=True, device=model.device)
    restored_hook = getattr(model, "_on_checkpoint_restored", None)
    if callable(restored_hook):  # state derived from the saved attributes (e.g. the policy's epsilon)
        restored_hook()
    for name, value in (pytorch_variables or {}).items():
        getattr(model, name).data = value.data
    if isinstance(model, OffPolicyAlgorithm) and (path / BUFFER_FILE).exists():
        model.load_replay_buffer(path / BUFFER_FILE)
    if state["env"] is not None:
        env = model.get_env()
        restored = pickle.loads(state["env"])  # noqa: S301 - the run's own file
        env.__dict__.update(restored.__dict__)
    else:
        model._last_obs = None  # learn() resets the envs
    rng = state["rng"]
    random.setstate(rng["python"])
    np.random.set_state(rng["numpy"])  # noqa: NPY002
    th.set_rng_state(rng["torch"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    return Checkpoint(path, int(state["num_timesteps"]), state["extra"])


class Preempted(SystemExit):
    """Raised by :func:`learn_with_checkpoints` after SIGTERM once the checkpoint is written: the
    process exits with status 143 (as SIGTERM's default would), and the same command resumes.

    A ``SystemExit``, not an ``Exception``: a runner that records failed runs must not record it."""

    def __init__(self, path: Path) -> None:
        super().__init__(143)
        self.path = path


class CheckpointCallback(BaseCallback):
    """Save a checkpoint every ``every`` timesteps (at the first rollout start past each multiple).

    :param directory: the run's checkpoint folder
    :param every: timesteps (the model's own count) between checkpoints
    :param settings: the run's settings (stored, checked on resume)
    :param extra: called at each save; returns the caller's state to store (e.g. the curve)
    :param keep: checkpoints kept
    """

    def __init__(
        self,
        directory: str | os.PathLike,
        every: int,
        settings: dict[str, Any] | None = None,
        extra: Any = None,
        keep: int = 2,
    ) -> None:
        super().__init__()
        if int(every) < 1:
            raise ValueError(f"checkpoint every must be >= 1 step, got {every!r}")
        self.directory = Path(directory)
        self.every = int(every)
        self.settings = settings
        self.extra = extra
        self.keep = int(keep)
        self.next_save = self.every
        self.saved: list[Path] = []
        self.stop_requested = False  # set by SIGTERM (learn_with_checkpoints)
        self.stopped_at: Path | None = None

    def _on_training_start(self) -> None:
        self.next_save = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps >= self.next_save or (self.stop_requested and self.stopped_at is None):
            extra = self.extra() if callable(self.extra) else self.extra
            self.saved.append(save_checkpoint(self.model, self.directory, self.settings, extra, self.keep))
            self.next_save = (self.model.num_timesteps // self.every + 1) * self.every
            if self.stop_requested:  # the one consistent point of SB3's loop: stop right after it
                self.stopped_at = self.saved[-1]

    def _on_step(self) -> bool:
        return self.stopped_at is None


def resume_latest(
    model: BaseAlgorithm, directory: str | os.PathLike | None, settings: dict[str, Any] | None = None
) -> Checkpoint | None:
    """Restore ``model`` from the newest checkpoint under ``directory`` (``None`` if there is none)."""
    path = latest_checkpoint(directory) if directory is not None else None
    return restore_checkpoint(model, path, settings) if path is not None else None


def learn_with_checkpoints(
    model: BaseAlgorithm,
    total_timesteps: int,
    directory: str | os.PathLike | None = None,
    every: int | None = None,
    resumed: Checkpoint | None = None,
    settings: dict[str, Any] | None = None,
    callback: BaseCallback | None = None,
    extra: Any = None,
    keep: int = 2,
    **learn_kwargs: Any,
) -> None:
    """Train to ``total_timesteps`` in all, continuing from ``resumed`` (:func:`resume_latest`) if
    given, saving a checkpoint every ``every`` timesteps under ``directory`` (``None``: none).

    :param model: the model (restored from ``resumed`` already)
    :param total_timesteps: the run's whole budget in the model's timesteps
    :param directory: checkpoint folder
    :param every: timesteps between checkpoints
    :param resumed: the checkpoint ``model`` was restored from
    :param settings: the run's settings, stored in each checkpoint
    :param callback: the caller's callback (e.g. periodic evaluation)
    :param extra: the caller's state to store, or a callable returning it at each save
    :param keep: checkpoints kept
    :param learn_kwargs: other ``learn`` arguments (``progress_bar``, ``log_interval``)
    """
    callbacks: list[BaseCallback] = [] if callback is None else [callback]
    checkpointer = None
    if every is not None and directory is not None:
        checkpointer = CheckpointCallback(directory, every, settings, extra, keep)
        callbacks.append(checkpointer)
    remaining = total_timesteps - (resumed.num_timesteps if resumed is not None else 0)
    if remaining > 0:
        with _checkpoint_on_sigterm(checkpointer):
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(callbacks),
                reset_num_timesteps=resumed is None,
                **learn_kwargs,
            )
    if checkpointer is not None and checkpointer.stopped_at is not None:
        raise Preempted(checkpointer.stopped_at)


@contextlib.contextmanager
def _checkpoint_on_sigterm(checkpointer: CheckpointCallback | None) -> Iterator[None]:
    """While training with checkpoints, SIGTERM (a scheduler's preemption, ``kill``, ``timeout``) asks
    for a checkpoint at the next rollout start and a clean stop instead of killing the process
    mid-step; :func:`learn_with_checkpoints` then raises :class:`Preempted` (exit status 143)."""
    if checkpointer is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def request_stop(signum: int, frame: Any) -> None:
        checkpointer.stop_requested = True

    previous = signal.signal(signal.SIGTERM, request_stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


__all__ = [
    "CHECKPOINT_DIR",
    "Checkpoint",
    "CheckpointCallback",
    "Preempted",
    "latest_checkpoint",
    "learn_with_checkpoints",
    "list_checkpoints",
    "resume_latest",
    "restore_checkpoint",
    "save_checkpoint",
]
