"""Would several seeds' runs in one process, their networks batched, make MQLC's gradient step cheaper?

Issue 29's optional lever, measured before building it: forward + backward of the individual and
the global Q network (MQLC's defaults, ``normal``, B = 32 joint transitions of real data) for K
models, once as K calls in a row and once as one call over the K models' stacked parameters
(``torch.func.stack_module_state`` + ``vmap(grad(functional_call))``, PyTorch's model-ensembling
recipe). CPU time per model, median over repeats, printed with the CPU kind and the load.

    python benchmarks/seed_batching.py --models 1 5 --repeats 30
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import time
from collections.abc import Callable

import torch as th
from stable_baselines3.common.logger import configure
from torch.func import functional_call, grad, stack_module_state, vmap

from sb3_mqlc import MQLC
from sb3_mqlc.envs import make_joint_vec_env


def cpu_ms(fn: Callable[[], object], repeats: int) -> float:
    for _ in range(3):
        fn()
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        fn()
        times.append(time.thread_time() - start)
    return 1000 * statistics.median(times)


def measure(model: MQLC, obs: th.Tensor, k: int, repeats: int) -> tuple[float, float]:
    """CPU ms of the K models' forward + backward: in a row, and batched over stacked parameters."""
    agents = obs.reshape(-1, *obs.shape[2:])  # (B N, V, F)
    inds = [copy.deepcopy(model.policy.individual_q) for _ in range(k)]
    glos = [copy.deepcopy(model.policy.global_q) for _ in range(k)]

    def in_a_row() -> None:
        for ind, glo in zip(inds, glos):
            (ind(agents).pow(2).mean() + glo(obs).pow(2).mean()).backward()

    params_i, buffers_i = stack_module_state(inds)  # type: ignore[arg-type]
    params_g, buffers_g = stack_module_state(glos)  # type: ignore[arg-type]
    base_i, base_g = copy.deepcopy(inds[0]).to("meta"), copy.deepcopy(glos[0]).to("meta")

    def loss(pi: dict, bi: dict, pg: dict, bg: dict) -> th.Tensor:
        q_ind = functional_call(base_i, (pi, bi), (agents,))
        q_glo = functional_call(base_g, (pg, bg), (obs,))
        return q_ind.pow(2).mean() + q_glo.pow(2).mean()

    batched_grad = vmap(grad(loss, argnums=(0, 2)))
    return cpu_ms(in_a_row, repeats), cpu_ms(lambda: batched_grad(params_i, buffers_i, params_g, buffers_g), repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--models", type=int, nargs="+", default=[1, 5], help="K, models batched together")
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    th.set_num_threads(1)
    print(f"torch cpu_capability {th.backends.cpu.get_cpu_capability()}, load average {os.getloadavg()[0]:.2f}")
    model = MQLC("MultiAgentHighway", make_joint_vec_env("normal", seed=0), seed=0, learning_starts=0)
    model.set_logger(configure(None, [""]))
    model.learn(300)  # real transitions in the buffer
    obs = model.replay_buffer.sample(32).observations  # (B, N, V, F)
    for k in args.models:
        row, batched = measure(model, obs, k, args.repeats)
        print(
            f"K={k}: per model {row / k:.1f} ms in a row, {batched / k:.1f} ms batched "
            f"(batched / in a row = {batched / row:.2f})"
        )


if __name__ == "__main__":
    main()
