"""Env steps per second: stock highway-v0 vs our env's reference and compiled simulations.

For each scenario the variants step side by side in rounds, each with random joint actions (an
episode that ends is reset in place, and the reset is timed as part of the run), so that a slower
or faster moment of a shared machine hits all of them alike; a round is 1 env step of the slow
variants and 20 of ``compiled`` / ``staged`` (``REPEATS``):

- ``stock``: highway-env's own ``highway-v0`` (``HighwayEnv``) with the scenario's counts on
  6 lanes, multi-agent ``DiscreteMetaAction`` and ``Kinematics`` observations (pandas), every
  human driver highway-env's ``IDMVehicle`` (the parameters of our ``ConservativeVehicle``; one
  highway-v0 config can name only one driver class);
- ``reference`` / ``compiled``: ``MultiAgentHighway-v0`` with that ``simulation`` (highway-env's
  own code / ``sb3_mqlc.envs.compiled``), with the same conservative drivers
  (``aggressive_ratio=0``), and again with the default B-GAP driver mix (``*_bgap``);
- ``staged``: ``compiled`` on its staged path (NumPy's transcendental calls between compiled
  stages: what an AVX-512 CPU runs, where NumPy's results differ from libm's).

``--batched`` measures ``BatchedHighwayVecEnv(K)`` (env steps of all K envs per second) next to
stock highway-v0 in the same run (``--staged`` on the staged path); ``--mqlc`` MQLC's training
speed on the compiled and batched envs; ``--vec`` ``DummyVecEnv(n)`` vs ``SubprocVecEnv(n)``.
The CPU kind (its vector extensions) and which path the compiled core takes are printed first.

    python benchmarks/env_speed.py --rounds 40
    python benchmarks/env_speed.py --batched --scenarios normal dense --rounds 30
    python benchmarks/env_speed.py --mqlc --scenarios normal --joint-steps 400 --n-envs 8

Steps/s are reported by this process's CPU time (what one core delivers, robust to other load on
a shared machine) and by the wall clock.
"""

from __future__ import annotations

import argparse
import os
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


class StagedEnv:
    """A compiled env that runs the staged path after every reset (same numbers, AVX-512's path)."""

    def __init__(self, env) -> None:
        self.env, self.config = env, env.config

    def reset(self, **kwargs):
        out = self.env.reset(**kwargs)
        self.env.road.simulation.use_staged_path()
        return out

    def step(self, action):
        return self.env.step(action)


def our_env(scenario: str, simulation: str, bgap: bool):
    from sb3_mqlc.envs import MultiAgentHighwayEnv

    config = {"simulation": "compiled" if simulation == "staged" else simulation}
    if not bgap:
        config["aggressive_ratio"] = 0.0
    env = MultiAgentHighwayEnv(scenario, config=config)
    return StagedEnv(env) if simulation == "staged" else env


def cpu_kind() -> str:
    """``AVX-512`` / ``AVX2`` (from /proc/cpuinfo's flags), the model name, and the compiled core's path."""
    from sb3_mqlc.envs.compiled import libm_exact

    flags, model = set(), platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags") and not flags:
                    flags = set(line.split(":", 1)[1].split())
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    kind = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    path = "one call per policy step (libm = NumPy)" if libm_exact() else "staged (NumPy differs from libm)"
    return f"{model}, {kind}; compiled core: {path}"


VARIANTS = ("stock", "reference", "compiled", "staged", "reference_bgap", "compiled_bgap", "staged_bgap")
REPEATS = {"stock": 1, "reference": 1, "compiled": 20, "staged": 20}
"""Env steps per round of each simulation (so that every variant runs long enough to be timed)."""
RATIOS = (
    ("compiled", "stock"),
    ("staged", "stock"),
    ("compiled", "reference"),
    ("compiled", "staged"),
    ("compiled_bgap", "stock"),
    ("staged_bgap", "stock"),
)


def make_variant(name: str, scenario: str):
    if name == "stock":
        return stock_env(scenario), True
    simulation, _, bgap = name.partition("_")
    return our_env(scenario, simulation, bool(bgap)), False


def bench_scenario(
    scenario: str, rounds: int, seed: int, variants: tuple[str, ...]
) -> tuple[dict[str, float], dict[str, float]]:
    """Steps per second of each variant, by this process's CPU time and by the wall clock.

    In each round every variant makes ``REPEATS[simulation]`` env steps with its own random
    joint actions (same generator seed for all); an episode that ends is reset (timed too).
    """
    envs = {name: make_variant(name, scenario) for name in variants}
    n = next(iter(envs.values()))[0].config["controlled_vehicles"]
    elapsed = dict.fromkeys(envs, 0.0)
    cpu = dict.fromkeys(envs, 0.0)
    steps = dict.fromkeys(envs, 0)
    episodes = dict.fromkeys(envs, 0)
    rngs = {name: np.random.default_rng(seed) for name in envs}
    for env, stock_ in envs.values():
        env.reset(seed=seed)
        if not stock_:
            env.step(np.ones(n, dtype=np.int64))  # first-use costs (the JIT cache load) out of the timing
            env.reset(seed=seed)
    for _ in range(rounds):
        for name, (env, stock) in envs.items():
            repeat = REPEATS[name.partition("_")[0]]
            joints = rngs[name].integers(0, 5, (repeat, n))
            start, start_cpu = time.perf_counter(), time.process_time()
            for joint in joints:
                _, _, terminated, truncated, _ = env.step(tuple(int(a) for a in joint) if stock else joint)
                if terminated or truncated:
                    episodes[name] += 1
                    env.reset(seed=seed + episodes[name])
            elapsed[name] += time.perf_counter() - start
            cpu[name] += time.process_time() - start_cpu
            steps[name] += repeat
    return {name: steps[name] / cpu[name] for name in envs}, {name: steps[name] / elapsed[name] for name in envs}


def bench_batched(
    scenario: str, rounds: int, seed: int, sizes: tuple[int, ...], staged: bool = False
) -> tuple[dict[str, float], dict[str, float]]:
    """Env steps per second (all envs together) of stock highway-v0 and ``BatchedHighwayVecEnv(K)``.

    Each round: one stock env step, then ``max(1, 32 // K)`` steps of each batched VecEnv (random
    joint actions, SB3's auto-reset inside). Returns (CPU time, wall clock) steps/s keyed
    ``"stock"`` and ``"K"``.
    """
    from sb3_mqlc.envs.batched import BatchedHighwayVecEnv

    stock = stock_env(scenario)
    venvs = {k: BatchedHighwayVecEnv(scenario, k, seed=seed) for k in sizes}
    n = stock.config["controlled_vehicles"]
    rng = np.random.default_rng(seed)
    elapsed = {key: 0.0 for key in ["stock", *map(str, sizes)]}
    cpu = dict(elapsed)
    steps = dict.fromkeys(elapsed, 0)
    stock.reset(seed=seed)
    for venv in venvs.values():
        venv.reset()
        if staged:
            venv.simulation.use_staged_path()  # stays on it: resets only refresh its parameters
        venv.step(np.ones((venv.num_envs, n), dtype=np.int64))  # JIT cache load out of the timing
    episodes = 0
    for _ in range(rounds):
        start, start_cpu = time.perf_counter(), time.process_time()
        _, _, terminated, truncated, _ = stock.step(tuple(int(a) for a in rng.integers(0, 5, n)))
        if terminated or truncated:
            episodes += 1
            stock.reset(seed=seed + episodes)
        elapsed["stock"] += time.perf_counter() - start
        cpu["stock"] += time.process_time() - start_cpu
        steps["stock"] += 1
        for k, venv in venvs.items():
            repeat = max(1, 32 // k)
            actions = rng.integers(0, 5, (repeat, k, n))
            start, start_cpu = time.perf_counter(), time.process_time()
            for a in actions:
                venv.step(a)
            elapsed[str(k)] += time.perf_counter() - start
            cpu[str(k)] += time.process_time() - start_cpu
            steps[str(k)] += repeat * k
    return {key: steps[key] / cpu[key] for key in cpu}, {key: steps[key] / elapsed[key] for key in elapsed}


def bench_mqlc(scenario: str, joint_steps: int, rounds: int, seed: int, n_batched: int) -> dict[str, float]:
    """Joint env steps per second of MQLC training (Table 3 defaults, no intention) on two envs.

    ``compiled``: one default env; ``batched``: ``BatchedHighwayVecEnv(n_batched)`` (a joint step
    counts all of its envs). Interleaved in ``rounds``; CPU time of this process.
    """
    import torch as th

    from sb3_mqlc import MQLC
    from sb3_mqlc.envs import make_joint_vec_env

    th.set_num_threads(1)
    models = {
        "compiled": MQLC("MultiAgentHighway", make_joint_vec_env(scenario, seed=seed), seed=seed),
        f"batched({n_batched})": MQLC(
            "MultiAgentHighway", make_joint_vec_env(scenario, n_batched, seed=seed, vec_env_cls="batched"), seed=seed
        ),
    }
    cpu = dict.fromkeys(models, 0.0)
    done = dict.fromkeys(models, 0)
    per_round = max(1, joint_steps // rounds)
    for r in range(rounds):
        for name, model in models.items():
            start = time.process_time()
            model.learn(per_round * model.n_envs, reset_num_timesteps=r == 0)
            cpu[name] += time.process_time() - start
            done[name] += per_round * model.n_envs
    return {name: done[name] / cpu[name] for name in models}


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
    parser.add_argument("--rounds", type=int, default=40, help="rounds per scenario (one stock step per round)")
    parser.add_argument("--scenarios", nargs="+", default=["sparse", "normal", "dense"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batched", action="store_true", help="stock vs BatchedHighwayVecEnv(K) per env step")
    parser.add_argument("--sizes", nargs="+", type=int, default=[1, 8, 32, 128], help="K for --batched")
    parser.add_argument("--staged", action="store_true", help="--batched on the compiled core's staged path")
    parser.add_argument("--mqlc", action="store_true", help="MQLC training speed on compiled / batched envs")
    parser.add_argument("--joint-steps", type=int, default=400, help="MQLC joint steps per env (--mqlc)")
    parser.add_argument("--vec", action="store_true", help="DummyVecEnv vs SubprocVecEnv of the default env")
    parser.add_argument("--n-envs", type=int, default=2, help="envs per VecEnv (--vec, --mqlc)")
    args = parser.parse_args(argv)

    print(
        f"# {cpu_kind()}; Python {platform.python_version()}, "
        f"rounds={args.rounds}, seed={args.seed}, load average {os.getloadavg()}"
    )
    if args.vec:
        print(f"wall clock, {args.n_envs} envs (env steps/s = joint env steps of all envs together)\n")
        print(f"| scenario | DummyVecEnv({args.n_envs}) steps/s | SubprocVecEnv({args.n_envs}) steps/s | speed-up |")
        print("|---|---|---|---|")
        for scenario in args.scenarios:
            r = bench_vec(scenario, args.rounds, args.n_envs, args.seed)
            print(
                f"| {scenario} | {r['DummyVecEnv']:.1f} | {r['SubprocVecEnv']:.1f} | "
                f"{r['SubprocVecEnv'] / r['DummyVecEnv']:.2f}x |",
                flush=True,
            )
        return
    if args.mqlc:
        print("\nMQLC training, joint env steps/s (CPU time of this process, one torch thread):\n")
        for scenario in args.scenarios:
            r = bench_mqlc(scenario, args.joint_steps, 4, args.seed, args.n_envs)
            print(
                f"| {scenario} | " + " | ".join(f"{name} {value:.1f}" for name, value in r.items()) + " |", flush=True
            )
        return
    if args.batched:
        sizes = tuple(args.sizes)
        for index, clock in enumerate(("CPU time of this process (one core)", "wall clock")):
            print(f"\n{clock}, env steps/s (a batched step of K envs counts K):\n")
            print("| scenario | stock | " + " | ".join(f"batched K={k}" for k in sizes) + " | "
                  + " | ".join(f"K={k} / stock" for k in sizes) + " |")  # fmt: skip
            print("|---|---|" + "---|" * (2 * len(sizes)))
            for scenario in args.scenarios:
                if index == 0:
                    bench_batched.cache[scenario] = bench_batched(scenario, args.rounds, args.seed, sizes, args.staged)
                r = bench_batched.cache[scenario][index]
                cells = " | ".join(f"{r[str(k)]:.0f}" for k in sizes)
                ratios = " | ".join(f"{r[str(k)] / r['stock']:.0f}x" for k in sizes)
                print(f"| {scenario} | {r['stock']:.1f} | {cells} | {ratios} |", flush=True)
        return
    variants = tuple(args.variants)
    header = " | ".join(f"{v} steps/s" for v in variants)
    ratios = [(a, b) for a, b in RATIOS if a in variants and b in variants]
    ratio_header = " | ".join(f"{a} / {b}" for a, b in ratios)
    results = {}
    for clock in ("CPU time", "wall clock"):
        print(f"\n{clock}:\n" if clock != "CPU time" else "\nCPU time of this process (one core):\n")
        print(f"| scenario | {header} | {ratio_header} |")
        print("|---|" + "---|" * (len(variants) + len(ratios)))
        for scenario in args.scenarios:
            if scenario not in results:
                results[scenario] = bench_scenario(scenario, args.rounds, args.seed, variants)
            r = results[scenario][0 if clock == "CPU time" else 1]
            cells = " | ".join(f"{r[v]:.1f}" for v in variants)
            ratio_cells = " | ".join(f"{r[a] / r[b]:.1f}x" for a, b in ratios)
            print(f"| {scenario} | {cells} | {ratio_cells} |", flush=True)
    print(f"\n# load average after the run {os.getloadavg()}")


bench_batched.cache = {}  # type: ignore[attr-defined]


if __name__ == "__main__":
    main()
