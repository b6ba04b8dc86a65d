"""MQLC's clock: ``learn()`` joint steps/s against QCOMBO and SB3 DQN, the cost split, the gradient step.

1. The core: the rate of a 256-wide float32 matmul (``(M, 256) @ (256, 256)``, M = B·N·V of the
   gradient step's largest product), the peak the networks' products can reach on it.
2. The gradient step: ``MQLC.train`` (losses of Eq. 6-12, backward, clipping, both Adam steps)
   with the Table 3 defaults on a replay buffer of real ``normal`` transitions: wall-clock and
   thread CPU time per step, its FLOPs (``torch.utils.flop_counter``), the fraction of the peak.
3. ``learn()`` with each algorithm's defaults, for the same budget in joint env steps: MQLC
   (``"MultiAgentHighway"``), QCOMBO (``"MlpPolicy"``, individual arbitration) and SB3
   ``DQN("MlpPolicy")`` through ``AgentVecEnv`` (``sb3_mqlc.baselines.dqn.make_dqn``), with one
   env and with K envs (``DummyVecEnv``; MQLC / QCOMBO at the single-env replay ratio through
   :func:`~sb3_mqlc.common.replay_ratio.keep_replay_ratio`, DQN with SB3's counting). The budget
   runs in interleaved rounds (a chunk of each in turn) so a busier moment of a shared machine hits
   all alike. Each run's time is split into simulation (``VecEnv.step``), action selection
   (``predict`` in SB3's ``_sample_action``) and gradient steps (``train``); the rest is SB3's loop
   and the replay buffer. The grids' ``mqlc`` row (intention ``gcn_gru`` on) and ``mqlc-authors``
   (the authors' schedule) are measured as ``compare`` builds them, with the intention features
   (histories and predictor, inside the env step) split out of the simulation.
4. ``predict`` on ``dense`` (5 agents, top-2): the network time and the full ``model.predict``.

    python benchmarks/mqlc_speed.py --timesteps 1200 --rounds 3 --threads 1

Report the load average printed with the figures: on a shared machine they move with it.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch.utils.flop_counter import FlopCounterMode

import sb3_mqlc  # noqa: F401  (registers MultiAgentHighway-v0)
from sb3_mqlc import MQLC, QCOMBO
from sb3_mqlc.baselines.dqn import make_dqn
from sb3_mqlc.common.replay_ratio import keep_replay_ratio
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.algos import get_algo
from sb3_mqlc.intent.features import IntentionFeatures


def matmul_gflops(rows: int, width: int = 256, repeats: int = 200) -> float:
    """Median GFLOP/s of ``(rows, width) @ (width, width)`` plus bias on this core now."""
    a, w, b = th.rand(rows, width), th.rand(width, width), th.rand(width)
    for _ in range(10):
        th.addmm(b, a, w)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        th.addmm(b, a, w)
        times.append(time.perf_counter() - start)
    return 2 * rows * width * width / statistics.median(times) / 1e9


class TimedVecEnv(VecEnvWrapper):
    """Adds up the seconds spent in ``step`` (the simulation, with its observation and reward)."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self) -> Any:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self._start = time.perf_counter()
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        out = self.venv.step_wait()
        self.seconds += time.perf_counter() - self._start
        return out

    def __getattr__(self, name: str) -> Any:  # AgentVecEnv's n_agents etc.
        return getattr(self.venv, name)


def timed(method: Callable[..., Any], totals: dict[str, float], key: str) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - start

    return wrapper


INTENTION_SECONDS = [0.0]
"""Seconds spent in the intention features (histories + predictor) of every env, all runs together."""
_observe = IntentionFeatures.observe


def _timed_observe(self: IntentionFeatures, *args: Any, **kwargs: Any) -> Any:
    start = time.perf_counter()
    try:
        return _observe(self, *args, **kwargs)
    finally:
        INTENTION_SECONDS[0] += time.perf_counter() - start


IntentionFeatures.observe = _timed_observe  # type: ignore[method-assign]

ROWS = {"mqlc": "MQLC+intention", "mqlc-authors": "MQLC+intention, authors' schedule"}
"""The experiments' rows benchmarked as the grids run them (intention ``gcn_gru`` on)."""


def build(
    name: str, n_envs: int, seed: int, scenario: str, vec: str = "dummy"
) -> tuple[Any, TimedVecEnv, dict[str, float], int]:
    """The model on a timed VecEnv of ``n_envs`` joint envs (``vec``: ``"dummy"`` for SB3's DummyVecEnv,
    ``"batched"`` for ``BatchedHighwayVecEnv``); its time totals; timesteps per joint step."""
    row = next((key for key, label in ROWS.items() if label == name), None)
    config = get_algo(row).make_env_config() if row else None
    vec_env_cls = "batched" if vec == "batched" else None
    venv = TimedVecEnv(make_joint_vec_env(scenario, n_envs=n_envs, seed=seed, config=config, vec_env_cls=vec_env_cls))
    n_agents = int(venv.action_space.nvec.size)
    if row is not None:  # as compare builds it (the K-env replay ratio included)
        model = get_algo(row).build(venv, seed, {})
        per_joint = 1
    elif name == "DQN":
        model = make_dqn(venv, seed=seed)
        per_joint = n_agents
    else:
        cls = MQLC if name == "MQLC" else QCOMBO
        train_freq, gradient_steps = keep_replay_ratio(n_envs, 4, 1)
        policy = "MultiAgentHighway" if name == "MQLC" else "MlpPolicy"
        model = cls(policy, venv, seed=seed, train_freq=train_freq, gradient_steps=gradient_steps)
        per_joint = 1
    totals = {"train": 0.0, "predict": 0.0, "intention": 0.0}
    model.train = timed(model.train, totals, "train")  # type: ignore[method-assign]
    model.predict = timed(model.predict, totals, "predict")  # type: ignore[method-assign]
    return model, venv, totals, per_joint


def learn_speed(
    scenario: str,
    joint_steps: int,
    rounds: int,
    seed: int,
    n_envs_list: list[int],
    algos: list[str],
    vecs: tuple[str, ...] = ("dummy",),
) -> list[dict]:
    runs = [(name, k, vec) for vec in vecs for k in n_envs_list for name in algos]
    built = {run: build(run[0], run[1], seed, scenario, run[2]) for run in runs}
    seconds = dict.fromkeys(runs, 0.0)
    chunk = joint_steps // rounds
    for r in range(rounds):
        for run in runs:
            model, _, totals, per_joint = built[run]
            start, intention = time.perf_counter(), INTENTION_SECONDS[0]
            model.learn(chunk * per_joint, reset_num_timesteps=r == 0)
            seconds[run] += time.perf_counter() - start
            totals["intention"] += INTENTION_SECONDS[0] - intention
    rows = []
    for run in runs:
        model, venv, totals, per_joint = built[run]
        steps = model.num_timesteps // per_joint
        total = seconds[run]
        rows.append(
            {
                "algo": run[0],
                "n_envs": run[1],
                "vec": run[2],
                "joint_steps": steps,
                "steps_per_s": steps / total,
                "updates": model._n_updates,
                "simulation": (venv.seconds - totals["intention"]) / total,
                "intention": totals["intention"] / total,
                "predict": totals["predict"] / total,
                "train": totals["train"] / total,
                "train_ms_per_update": 1000 * totals["train"] / max(model._n_updates, 1),
            }
        )
        venv.close()
    return rows


def gradient_step(scenario: str, seed: int, steps: int = 60) -> dict:
    """``MQLC.train`` per gradient step on real transitions, its FLOPs and the matmul rows."""
    model = MQLC("MultiAgentHighway", make_joint_vec_env(scenario, seed=seed), seed=seed, learning_starts=0)
    model.set_logger(configure(None, [""]))
    model.learn(200)  # fills the buffer with real transitions (and warms up the kernels)
    for _ in range(10):
        model.train(gradient_steps=1, batch_size=model.batch_size)
    wall, cpu = [], []
    for _ in range(steps):
        start, cpu_start = time.perf_counter(), time.thread_time()
        model.train(gradient_steps=1, batch_size=model.batch_size)
        wall.append(time.perf_counter() - start)
        cpu.append(time.thread_time() - cpu_start)
    with FlopCounterMode(display=False) as counter:
        model.train(gradient_steps=1, batch_size=model.batch_size)
    n, v = model.observation_space.shape[:2]
    return {
        "wall_ms": 1000 * statistics.median(wall),
        "cpu_ms": 1000 * statistics.median(cpu),
        "gflop": counter.get_total_flops() / 1e9,
        "rows": model.batch_size * n * v,
    }


def predict_speed(scenario: str, repeats: int, seed: int) -> dict:
    env = gym.make("MultiAgentHighway-v0", scenario=scenario)
    model = MQLC("MultiAgentHighway", env, seed=seed, device="cpu")
    obs, _ = env.reset(seed=seed)
    tensor = th.as_tensor(obs[None])
    policy = model.policy
    policy.set_training_mode(False)
    network, full = [], []
    with th.no_grad():
        for _ in range(10):
            policy._predict(tensor, deterministic=True)
        for _ in range(repeats):
            start = time.perf_counter()
            policy._predict(tensor, deterministic=True)
            network.append(time.perf_counter() - start)
    for _ in range(repeats):
        start = time.perf_counter()
        model.predict(obs, deterministic=True)
        full.append(time.perf_counter() - start)
    return {"network_ms": 1000 * statistics.median(network), "predict_ms": 1000 * statistics.median(full)}


def targets(fraction: float, rows: list[dict], capability: str) -> list[tuple[str, str, bool]]:
    """The speed issue's targets against this run: ``(target, measured, met)``. The joint-steps/s
    targets are stated for an AVX-512 Xeon; on an AVX2 core (the EPYCs) they are the EPYC ones."""
    xeon = capability.startswith("AVX512")
    out = [("gradient step >= 55 % of the matmul rate (wall)", f"{100 * fraction:.0f} %", fraction >= 0.55)]

    def rate(algo: str, k: int) -> float | None:
        found = [r["steps_per_s"] for r in rows if r["algo"] == algo and r["n_envs"] == k]
        return max(found) if found else None  # the best VecEnv of the run

    wanted = [(ROWS["mqlc"], 8, 350 if xeon else 100)]
    if xeon:
        wanted += [(ROWS["mqlc"], 1, 200), (ROWS["mqlc-authors"], 8, 120)]
    for algo, k, goal in wanted:
        value = rate(algo, k)
        if value is not None:
            out.append((f"{algo} learn(), K = {k}: >= {goal} joint steps/s", f"{value:.0f}", value >= goal))
    mqlc, dqn = rate("MQLC", 1), rate("DQN", 1)  # K = 1: at K envs DQN keeps SB3's counting, not the ratio
    if mqlc and dqn:
        out.append(("MQLC / DQN cost per joint step, K = 1: <= 2.5", f"{dqn / mqlc:.2f}", dqn / mqlc <= 2.5))
    single = rate(ROWS["mqlc"], 1)
    if single:
        minutes = 100_000 / single / 60
        out.append(("a 100 000-step grid MQLC run (K = 1) <= 8 min", f"{minutes:.0f} min", minutes <= 8))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="normal")
    parser.add_argument("--predict-scenario", default="dense")
    parser.add_argument("--timesteps", type=int, default=1200, help="learn() budget per run, in joint env steps")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--n-envs", type=int, nargs="+", default=[1, 8])
    parser.add_argument("--repeats", type=int, default=300)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-learn", action="store_true")
    parser.add_argument(
        "--vec", nargs="+", default=["dummy"], choices=["dummy", "batched"],
        help="VecEnv of the learn() runs: SB3's DummyVecEnv and/or BatchedHighwayVecEnv (intention included)",
    )  # fmt: skip
    parser.add_argument(
        "--algos", nargs="+", default=["MQLC", "QCOMBO", "DQN", *ROWS.values()], help="learn() rows to measure"
    )
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, torch threads {args.threads}, "
        f"torch cpu_capability {th.backends.cpu.get_cpu_capability()}"
    )
    print(f"torch {th.__version__}, numpy {np.__version__}; load average at start {os.getloadavg()[0]:.2f}")
    step = gradient_step(args.scenario, args.seed)
    peak = matmul_gflops(step["rows"])
    print(f"matmul ({step['rows']}, 256) @ (256, 256): {peak:.0f} GFLOP/s (median)")
    rate, cpu_rate = step["gflop"] / (step["wall_ms"] / 1000), step["gflop"] / (step["cpu_ms"] / 1000)
    print(
        f"MQLC gradient step on {args.scenario!r}: {step['wall_ms']:.2f} ms wall / {step['cpu_ms']:.2f} ms CPU "
        f"(median), {step['gflop']:.3f} GFLOP -> {rate:.0f} GFLOP/s wall = {100 * rate / peak:.0f} % of the matmul "
        f"rate, "
        f"{cpu_rate:.0f} GFLOP/s of CPU time = {100 * cpu_rate / peak:.0f} %"
    )
    pred = predict_speed(args.predict_scenario, args.repeats, args.seed)
    print(
        f"predict on {args.predict_scenario!r}: network {pred['network_ms']:.3f} ms, "
        f"model.predict {pred['predict_ms']:.3f} ms (median)"
    )
    if not args.skip_learn:
        rows = learn_speed(
            args.scenario, args.timesteps, args.rounds, args.seed, args.n_envs, args.algos, tuple(args.vec)
        )
        print(f"\nlearn() on {args.scenario!r}, interleaved in {args.rounds} rounds:")
        print(
            "| algo | envs | VecEnv | joint steps | joint steps/s | updates | ms/update | simulation | intention "
            "| predict | train |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['algo']} | {r['n_envs']} | {r['vec']} | {r['joint_steps']} | {r['steps_per_s']:.0f} | "
                f"{r['updates']} | "
                f"{r['train_ms_per_update']:.2f} | {100 * r['simulation']:.0f} % | {100 * r['intention']:.0f} % | "
                f"{100 * r['predict']:.0f} % | {100 * r['train']:.0f} % |"
            )
        for k in args.n_envs:
            by = {r["algo"]: r for r in rows if r["n_envs"] == k and r["vec"] == args.vec[0]}
            for name in (n for n in by if n != "DQN" and "DQN" in by):
                ratio = by["DQN"]["steps_per_s"] / by[name]["steps_per_s"]
                print(f"K={k}: {name} cost per joint step / DQN's = {ratio:.2f}")
    capability = th.backends.cpu.get_cpu_capability()
    print(f"\ntargets ({'AVX-512 Xeon' if capability.startswith('AVX512') else 'AVX2 EPYC'} figures, {capability}):")
    print("| target | this run | met |\n|---|---|---|")
    for target, measured, met in targets(rate / peak, [] if args.skip_learn else rows, capability):
        print(f"| {target} | {measured} | {'yes' if met else 'no'} |")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
