"""The results of a study: best hyperparameters (YAML), trials CSV, plots, the JSON report."""

from __future__ import annotations

import contextlib
import copy
import csv
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import optuna
import yaml
from optuna.trial import TrialState


# --- results ---------------------------------------------------------------------------------------
def best_hyperparams(study: optuna.Study) -> dict[str, Any]:
    """The keyword arguments of the best complete trial (``ValueError`` if none completed)."""
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        raise ValueError(f"study {study.study_name!r} has no complete trial yet")
    best = study.best_trial
    return copy.deepcopy(best.user_attrs["hyperparams"])


def write_best_hyperparams(study: optuna.Study, path: str | os.PathLike, algo: str) -> Path:
    """Write the best trial's keyword arguments as YAML, keyed by the row name ``algo``: the file
    ``sb3-mqlc train --hyperparams`` and ``compare --hyperparams`` both take."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    best = study.best_trial
    header = (
        f"# best of Optuna study {study.study_name!r}: trial {best.number}, mean Reward {best.value:.3f}\n"
        f"# sb3-mqlc train --algo {algo} --hyperparams {path.name} ...; compare --algos {algo} ... --hyperparams ...\n"
    )
    path.write_text(header + yaml.safe_dump({algo: best_hyperparams(study)}, sort_keys=True))
    return path


def write_trials_csv(study: optuna.Study, path: str | os.PathLike) -> Path:
    """One row per trial: number, state, value, duration, params, error (stdlib csv, no pandas)."""
    path = Path(path)
    trials = study.get_trials(deepcopy=False)
    names = sorted({name for t in trials for name in t.params})
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["number", "state", "value", "duration_s", *names, "note"])
        for t in trials:
            duration = t.duration.total_seconds() if t.duration is not None else ""
            note = t.user_attrs.get("error") or t.user_attrs.get("pruned_reason") or ""
            writer.writerow(
                [
                    t.number,
                    t.state.name,
                    "" if t.value is None else t.value,
                    duration,
                    *[t.params.get(n, "") for n in names],
                    note,
                ]
            )
    return path


def save_plots(study: optuna.Study, out: str | os.PathLike) -> dict[str, str]:
    """Optuna's optimisation history and parameter importances as PNGs (matplotlib, Agg).

    :return: ``{name: path or the reason it was not drawn}``
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, str] = {}
    plots: dict[str, Callable[[optuna.Study], Any]] = {
        "optimization_history": ovm.plot_optimization_history,
        "param_importances": ovm.plot_param_importances,
    }
    for name, plot in plots.items():
        try:
            with optuna_experimental_quiet():
                ax = plot(study)
            if name == "optimization_history" and hasattr(ax, "set_ylabel"):
                ax.set_ylabel("mean Reward (validation episodes)")
            fig = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
            fig.set_size_inches(8, 5)
            fig.tight_layout()
            fig.savefig(out / f"{name}.png", dpi=100)
            plt.close(fig)
            results[name] = str(out / f"{name}.png")
        except Exception as error:  # noqa: BLE001 - e.g. too few complete trials for importances
            results[name] = f"not drawn: {type(error).__name__}: {error}"
            plt.close("all")
    return results


@contextlib.contextmanager
def optuna_experimental_quiet() -> Iterator[None]:
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        yield


def study_summary(study: optuna.Study) -> dict[str, Any]:
    """Counts by state, and the best trial's number, value and hyperparameters."""
    trials = study.get_trials(deepcopy=False)
    counts = {state.name.lower(): sum(t.state == state for t in trials) for state in TrialState}
    summary: dict[str, Any] = {"study_name": study.study_name, "n_trials": len(trials), **counts}
    # the study's own compute, whichever processes and sessions ran it (a report's wall_time_s is
    # that of the command that wrote it, 0 for a rerun on a finished study); complete and pruned
    # trials only: an interrupted trial is marked FAIL when the next command starts, so its span
    # holds the time nothing ran
    ran = (TrialState.COMPLETE, TrialState.PRUNED)
    durations = [t.duration.total_seconds() for t in trials if t.state in ran and t.duration is not None]
    summary["trials_duration_s"] = round(sum(durations), 1)
    if counts["complete"]:
        best = study.best_trial
        summary.update(
            best_trial=best.number, best_value=best.value, best_hyperparams=best.user_attrs.get("hyperparams", {})
        )
    return summary


def write_report(summary: dict[str, Any], path: str | os.PathLike) -> Path:
    path = Path(path)
    path.write_text(json.dumps(summary, indent=2, sort_keys=True, default=str) + "\n")
    return path
