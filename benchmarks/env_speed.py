"""Env steps per second: stock highway-v0 vs our env's reference and fast simulations.

For each scenario the variants step side by side, one env step each in turn with the same random
joint actions (an episode that ends is reset in place, and the reset is timed as part of the
run), so that a slower or faster moment of a shared machine hits all of them alike:

- ``stock``: highway-env's own ``highway-v0`` (``HighwayEnv``) with the scenario's counts on
  6 lanes, multi-agent ``DiscreteMetaAction`` and ``Kinematics`` observations (pandas), every
  human driver highway-env's ``IDMVehicle`` (the parameters of our ``ConservativeVehicle``; one
  highway-v0 config can name only one driver class);
- ``reference`` / ``fast``: ``MultiAgentHighway-v0`` with ``simulation="reference"`` (highway-env's
  own simulation code, our NumPy observation) or ``"fast"`` (``sb3_mqlc.envs.fast_sim``),
  with the same conservative drivers (``aggressive_ratio=0``), and again with the default B-GAP
  driver mix (``*_bgap``).

``--vec`` measures rollouts of the fast env instead: ``DummyVecEnv(n)`` vs ``SubprocVecEnv(n)``
(``sb3_mqlc.envs.make_joint_vec_env``), interleaved in rounds.

    python benchmarks/env_speed.py --steps 40 --scenarios sparse normal dense

Steps/s are reported by this process's CPU time (what one core delivers, robust to other load on
a shared machine) and by the wall clock.
    python benchmarks/env_speed.py --vec --scenarios normal --steps 200
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np


def stock_env(scenario: str):
    import gymnasium as gym
    import highway_env  # noqa: F401  (registers highway-v0)

    from sb3_mqlc.envs.scenarios import scenario_config

    counts = scenario_config(scenario)
    config = {
        **counts,
        "action": {"type": "MultiAgentAction", "action_config": {"type": "DiscreteMetaAction"}},
        "observation": {
            "type": "MultiAgentObservation",
            "observation_config": {"type": "Kinematics", "vehicles_count": 5},
        },
        "other_vehicles_type": "highway_env.vehicle.behavior.IDMVehicle",
        "duration": 40,
        "simulation_frequency": 15,
        "policy_frequency": 1,
    }
    return gym.make("highway-v0", config=config).unwrapped


def our_env(scenario: str, simulation: str, bgap: bool):
    from sb3_mqlc.envs import MultiAgentHighwayEnv

    config = {"simulation": simulation}
    if not bgap:
        config["aggressive_ratio"] = 0.0
    return MultiAgentHighwayEnv(scenario, config=config)


VARIANTS = ("stock", "reference", "fast", "reference_bgap", "fast_bgap")


def make_variant(name: str, scenario: str):
    if name == "stock":
        return stock_env(scenario), True
    simulation, _, bgap = name.partition("_")
    return our_env(scenario, simulation, bool(bgap)), False


def bench_scenario(
    scenario: str, steps: int, seed: int, variants: tuple[str, ...]
) -> tuple[dict[str, float], dict[str, float]]:
    """Steps per second of each variant, by this process's CPU time and by the wall clock."""
    envs = {name: make_variant(name, scenario) for name in variants}
    n = next(iter(envs.values()))[0].config["controlled_vehicles"]
    elapsed = dict.fromkeys(envs, 0.0)
    cpu = dict.fromkeys(envs, 0.0)
    episodes = dict.fromkeys(envs, 0)
    for env, _ in envs.values():
        env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        joint = rng.integers(0, 5, n)
        for name, (env, stock) in envs.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            _, _, terminated, truncated, _ = env.step(tuple(int(a) for a in joint) if stock else joint)
            if terminated or truncated:
                episodes[name] += 1
                env.reset(seed=seed + episodes[name])
            elapsed[name] += time.perf_counter() - start
            cpu[name] += time.process_time() - start_cpu
    return {name: steps / cpu[name] for name in envs}, {name: steps / elapsed[name] for name in envs}


def bench_vec(scenario: str, steps: int, n_envs: int, seed: int, rounds: int = 4) -> dict[str, float]:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from sb3_mqlc.envs import make_joint_vec_env

    venvs = {
        "DummyVecEnv": make_joint_vec_env(scenario, n_envs, seed, vec_env_cls=DummyVecEnv),
        "SubprocVecEnv": make_joint_vec_env(scenario, n_envs, seed, vec_env_cls=SubprocVecEnv),
    }
    rng = np.random.default_rng(seed)
    elapsed = dict.fromkeys(venvs, 0.0)
    try:
        for venv in venvs.values():
            venv.reset()
        per_round = max(1, steps // rounds)
        for _ in range(rounds):
            for name, venv in venvs.items():
                actions = rng.integers(0, 5, (per_round, n_envs, len(venv.action_space.nvec)))
                start = time.perf_counter()
                for a in actions:
                    venv.step(a)
                elapsed[name] += time.perf_counter() - start
        total = per_round * rounds * n_envs
        return {name: total / elapsed[name] for name in venvs}
    finally:
        for venv in venvs.values():
            venv.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=40, help="env steps per variant and scenario")
    parser.add_argument("--scenarios", nargs="+", default=["sparse", "normal", "dense"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--vec", action="store_true", help="DummyVecEnv vs SubprocVecEnv of the fast env")
    parser.add_argument("--n-envs", type=int, default=2, help="envs per VecEnv (--vec)")
    args = parser.parse_args(argv)

    print(
        f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"steps={args.steps}, seed={args.seed}"
    )
    if args.vec:
        print(f"wall clock, {args.n_envs} envs (env steps/s = joint env steps of all envs together)\n")
        print(f"| scenario | DummyVecEnv({args.n_envs}) steps/s | SubprocVecEnv({args.n_envs}) steps/s | speed-up |")
        print("|---|---|---|---|")
        for scenario in args.scenarios:
            r = bench_vec(scenario, args.steps, args.n_envs, args.seed)
            print(
                f"| {scenario} | {r['DummyVecEnv']:.1f} | {r['SubprocVecEnv']:.1f} | "
                f"{r['SubprocVecEnv'] / r['DummyVecEnv']:.2f}x |",
                flush=True,
            )
        return
    variants = tuple(args.variants)
    header = " | ".join(f"{v} steps/s" for v in variants)
    ratios = [("fast", "stock"), ("fast", "reference"), ("fast_bgap", "stock"), ("fast_bgap", "reference_bgap")]
    ratios = [(a, b) for a, b in ratios if a in variants and b in variants]
    ratio_header = " | ".join(f"{a} / {b}" for a, b in ratios)
    results = {}
    for clock in ("CPU time", "wall clock"):
        print(f"\n{clock}:\n" if clock != "CPU time" else "\nCPU time of this process (one core):\n")
        print(f"| scenario | {header} | {ratio_header} |")
        print("|---|" + "---|" * (len(variants) + len(ratios)))
        for scenario in args.scenarios:
            if scenario not in results:
                results[scenario] = bench_scenario(scenario, args.steps, args.seed, variants)
            r = results[scenario][0 if clock == "CPU time" else 1]
            cells = " | ".join(f"{r[v]:.1f}" for v in variants)
            ratio_cells = " | ".join(f"{r[a] / r[b]:.1f}x" for a, b in ratios)
            print(f"| {scenario} | {cells} | {ratio_cells} |", flush=True)


if __name__ == "__main__":
    main()
