"""Where the runs of an experiment execute: local processes (the default) or SLURM jobs (submitit).

A backend gets the job function (the runner's ``run_one``; backends know nothing of what a run
is) and the unfinished runs, and yields ``(spec, result, error)`` for each as it ends; the
runner (:class:`~sb3_mqlc.experiments.runner.Experiment`) records results and failures and writes
the outputs. Every run writes its own ``OUT/runs/<row>/seed<k>/result.json``, whichever backend
ran it, so the ``--out`` layout is the same and finished runs are skipped on the next call: a
failed or preempted run is resubmitted by running the same command again.

- :class:`LocalBackend`: ``workers`` processes on this machine (``spawn``), or this process for 1.
- :class:`SlurmBackend`: one SLURM job per run, submitted as one job array through submitit
  (``AutoExecutor(cluster="slurm")``); job logs and pickles under ``OUT/slurm/``. The driver
  waits for the jobs; a job that fails inside the run reports its traceback, one that SLURM ends
  (time limit, preemption, node failure, ``scancel``) reports its state and its log paths.
  The jobs run ``sys.executable`` on the compute nodes: the virtual environment and ``--out``
  must be on a filesystem the nodes share (docs/experiments.md, "On a SLURM cluster").
"""

from __future__ import annotations

import contextlib
import os
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

Outcome = tuple[Any, "dict[str, Any] | None", "str | None"]
"""``(spec, result or None, error traceback or None)`` of one run."""

Job = Callable[..., "dict[str, Any]"]
"""What a backend runs on each spec: ``job(spec, out, position=, checkpoint_every=, keep_best=) -> result``."""

BACKENDS = ("local", "slurm")


def run_job(
    job: Job,
    spec: Any,
    out: str,
    position: int | None = None,
    checkpoint_every: int | None = None,
    keep_best: bool = False,
) -> Outcome:
    """Run ``job`` on one spec and catch its error: what a worker process or a SLURM job executes.

    :param job: ``job(spec, out, position=..., checkpoint_every=..., keep_best=...)`` returning the
        run's result (the runner's :func:`~sb3_mqlc.experiments.runner.run_one`); a module-level
        function, so that it pickles by reference into spawned workers and SLURM jobs
    :param checkpoint_every: joint env steps between the run's checkpoints (``None``: none); a
        resubmitted run resumes from its latest one
    :param keep_best: also evaluate the run's best curve point
    """
    try:
        result = job(spec, out, position=position, checkpoint_every=checkpoint_every, keep_best=keep_best)
        return spec, result, None
    except Exception:  # noqa: BLE001 - one failed run must not stop the others
        return spec, None, traceback.format_exc()


def run_job_in_worker(*args: Any) -> Outcome:
    """:func:`run_job` in a pool worker: a run stopped by SIGTERM after its checkpoint
    (:class:`~sb3_mqlc.common.checkpoint.Preempted`) ends the worker process, as SIGTERM would
    have, instead of leaving it waiting for the next task."""
    from sb3_mqlc.common.checkpoint import Preempted

    try:
        return run_job(*args)
    except Preempted:
        os._exit(143)


def _die_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Worker initializer: end this process once its parent is gone.

    A parent killed by SIGTERM (``kill``, ``timeout``, a scheduler's preemption) or SIGKILL cannot
    shut its pool down, and spawned workers would train on, orphaned, until their runs end. A daemon
    thread watches the parent id (the orphan is handed to init or a subreaper) and exits the worker;
    its run resumes from its last checkpoint when the command is run again.
    """
    import threading

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(143)  # as a SIGTERM would: no cleanup of a half-done run, the checkpoints stay

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


@contextlib.contextmanager
def _workers_end_with_this_process(grace_s: float = 30.0) -> Iterator[None]:
    """While active, SIGTERM / SIGINT of this process end its multiprocessing children first (the
    pool's workers: a worker busy importing or training would otherwise notice its parent's end
    only through :func:`_die_with_parent`), then take their usual course. SIGTERM is passed on and
    the workers get ``grace_s`` to write a checkpoint and exit (a run with checkpoints stops at its
    next rollout start, :func:`~sb3_mqlc.common.checkpoint.learn_with_checkpoints`); Ctrl-C and
    stragglers are killed."""
    import multiprocessing
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():  # signal handlers live in the main thread
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}

    def end_workers(signum: int, frame: Any) -> None:
        children = multiprocessing.active_children()
        if signum == signal.SIGTERM:
            for child in children:
                child.terminate()
            deadline = time.time() + grace_s
            for child in children:
                child.join(max(deadline - time.time(), 0.0))
        for child in children:
            if child.is_alive():
                child.kill()
        handler = previous[signal.Signals(signum)]
        if callable(handler):
            handler(signum, frame)
        else:  # SIG_DFL (or SIG_IGN): restore it and let the signal do what it would have done
            signal.signal(signum, handler or signal.SIG_DFL)
            if handler != signal.SIG_IGN:
                os.kill(os.getpid(), signum)

    for sig in previous:
        signal.signal(sig, end_workers)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@dataclass
class LocalBackend:
    """Runs on this machine: in this process (``workers=1``) or in ``workers`` spawned processes.

    :param workers: parallel processes (>= 1)
    """

    workers: int = 1

    def __post_init__(self) -> None:
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")

    def run(
        self,
        job: Job,
        specs: Sequence[Any],
        out: Path,
        checkpoint_every: int | None = None,
        keep_best: bool = False,
    ) -> Iterator[Outcome]:
        """Yield the outcome of ``job`` on every spec as it finishes (see :func:`run_job`)."""
        if self.workers == 1:
            for spec in specs:
                yield run_job(job, spec, str(out), None, checkpoint_every, keep_best)
            return
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")
        with (
            ProcessPoolExecutor(
                max_workers=self.workers, mp_context=ctx, initializer=_die_with_parent, initargs=(os.getpid(),)
            ) as pool,
            _workers_end_with_this_process(),
        ):
            futures = [
                pool.submit(run_job_in_worker, job, spec, str(out), 1 + i % self.workers, checkpoint_every, keep_best)
                for i, spec in enumerate(specs)
            ]
            for future in as_completed(futures):
                yield future.result()


@dataclass
class SlurmBackend:
    """One SLURM job per run, submitted as a job array with submitit.

    :param partition: SLURM partition (``None``: the cluster's default)
    :param timeout_min: time limit of each job [min]
    :param cpus_per_task: CPUs of each job (a run uses one torch thread; 1 is enough)
    :param mem_gb: memory of each job [GB]
    :param array_parallelism: at most this many jobs of the array run at once
    :param setup: shell lines run in each job before Python starts (e.g. ``module load ...``)
    :param additional: more ``#SBATCH`` options, e.g. ``{"account": "proj", "qos": "normal"}``
    :param poll_s: seconds between status checks while waiting
    """

    partition: str | None = None
    timeout_min: int = 240
    cpus_per_task: int = 1
    mem_gb: float = 4.0
    array_parallelism: int = 256
    setup: Sequence[str] = ()
    additional: dict[str, Any] = field(default_factory=dict)
    poll_s: float = 2.0
    submitted: list[str] = field(default_factory=list, init=False)
    """Job ids of every job this backend submitted (for tests and logs)."""

    def __post_init__(self) -> None:
        for name in ("timeout_min", "cpus_per_task", "array_parallelism"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not float(self.mem_gb) > 0:
            raise ValueError(f"mem_gb must be > 0, got {self.mem_gb!r}")

    def executor(self, out: Path) -> Any:
        """The submitit executor, its folder ``OUT/slurm/`` (job logs, pickled specs and results)."""
        import submitit

        executor = submitit.AutoExecutor(folder=Path(out) / "slurm" / "%j", cluster="slurm")
        params: dict[str, Any] = {
            "name": "sb3-mqlc",
            "timeout_min": self.timeout_min,
            "cpus_per_task": self.cpus_per_task,
            "mem_gb": self.mem_gb,
            "slurm_array_parallelism": self.array_parallelism,
            "slurm_setup": list(self.setup),
            "slurm_additional_parameters": dict(self.additional),
        }
        if self.partition:
            params["slurm_partition"] = self.partition
        executor.update_parameters(**params)
        return executor

    def run(
        self,
        job: Job,
        specs: Sequence[Any],
        out: Path,
        checkpoint_every: int | None = None,
        keep_best: bool = False,
    ) -> Iterator[Outcome]:
        """Submit ``job`` on every spec as one job of an array; yield each outcome as its job ends."""
        import time

        if not specs:
            return
        out_arg = str(Path(out).resolve())
        n = len(specs)
        jobs = self.executor(out).map_array(
            run_job, [job] * n, list(specs), [out_arg] * n, [None] * n, [checkpoint_every] * n, [keep_best] * n
        )
        self.submitted += [submitted.job_id for submitted in jobs]
        print(f"submitted {len(jobs)} SLURM job(s) {jobs[0].job_id.split('_')[0]}: logs under {Path(out) / 'slurm'}")
        waiting = dict(zip(jobs, specs))
        missing: dict[Any, int] = {}
        while waiting:
            queued = _queued_job_ids()
            for slurm_job in list(waiting):
                if slurm_job.done():
                    yield self._outcome(slurm_job, waiting.pop(slurm_job))
                elif queued is not None and slurm_job.job_id not in queued:
                    # gone from the queue without a result file: ended by SLURM or dead before Python
                    # ran (submitit reads states from sacct, which clusters without accounting lack)
                    missing[slurm_job] = missing.get(slurm_job, 0) + 1
                    if missing[slurm_job] >= GONE_POLLS:
                        yield self._outcome(slurm_job, waiting.pop(slurm_job), _scheduler_state(slurm_job.job_id))
            if waiting:
                time.sleep(self.poll_s)

    @staticmethod
    def _outcome(job: Any, spec: Any, state: str | None = None) -> Outcome:
        if state is None:
            try:
                return job.result()
            except Exception as error:  # noqa: BLE001 - the scheduler ended the job: report, don't stop
                state = f"{job.state}: {error}"
        message = (
            f"SLURM job {job.job_id} ended without a result (state {state})\n"
            f"stdout: {job.paths.stdout}\nstderr: {job.paths.stderr}\n"
            "rerun the same command to resubmit the runs without a result.json"
        )
        return spec, None, message


GONE_POLLS = 3
"""Polls a job may be missing from ``squeue`` without a result before it counts as ended."""


def _queued_job_ids() -> set[str] | None:
    """Ids (``123``, or ``123_4`` for array tasks) of the jobs SLURM still has pending or running; None if unknown."""
    import subprocess

    try:
        proc = subprocess.run(["squeue", "-h", "-r", "-o", "%i"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return set(proc.stdout.split()) if proc.returncode == 0 else None


def _scheduler_state(job_id: str) -> str:
    """The job's state, reason and exit code as ``scontrol show job`` reports them (kept ``MinJobAge`` s)."""
    import re
    import subprocess

    try:
        proc = subprocess.run(["scontrol", "show", "job", "-o", job_id], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    matches = [re.search(rf"{key}=\S+", proc.stdout) for key in ("JobState", "Reason", "ExitCode")]
    fields = [m.group(0) for m in matches if m]
    return ", ".join(fields) if fields else "unknown: no longer known to the scheduler"


def make_backend(name: str, workers: int = 1, **slurm: Any) -> LocalBackend | SlurmBackend:
    """The backend named ``name`` (``"local"`` or ``"slurm"``); ``ValueError`` otherwise.

    :param workers: local processes (local backend only)
    :param slurm: :class:`SlurmBackend` options (slurm backend only)
    """
    if name == "local":
        return LocalBackend(workers)
    if name == "slurm":
        return SlurmBackend(**slurm)
    raise ValueError(f"backend must be one of {list(BACKENDS)}, got {name!r}")
