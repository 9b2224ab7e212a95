"""`python -m tr2.bench`: the vector env's steps/s on Box Pusher with 1, 8 and 64 envs, beside a
pure-Python loop over `tr2.make` envs, all measured in this run."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import tr2


def vector_sps(task: str, num_envs: int, steps: int, seed: int = 0) -> float:
    envs = tr2.make_vec(task, num_envs, seed=seed)
    envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (64, num_envs, envs.layout["act_dim"])).astype(np.float32)
    n = max(1, steps // num_envs)
    t0 = time.perf_counter()
    for i in range(n):
        envs.step(actions[i % 64])
    return n * num_envs / (time.perf_counter() - t0)


def python_loop_sps(task: str, num_envs: int, steps: int, seed: int = 0) -> float:
    envs = [tr2.make(task) for _ in range(num_envs)]
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (64, envs[0].layout["act_dim"])).astype(np.float32)
    n = max(1, steps // num_envs)
    t0 = time.perf_counter()
    for i in range(n):
        for j, e in enumerate(envs):
            _, _, terminated, truncated, _ = e.step(actions[(i + j) % 64])
            if terminated or truncated:
                e.reset(seed=seed + i * num_envs + j)
    return n * num_envs / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--task", default="box-pusher")
    p.add_argument("--steps", type=int, default=200_000, help="env steps per measurement")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    rows = []
    for n in (1, 8, 64):
        vec = vector_sps(args.task, n, args.steps)
        loop = python_loop_sps(args.task, n, args.steps // 4)
        rows.append({"num_envs": n, "vector_sps": vec, "python_loop_sps": loop, "ratio": vec / loop})
    if args.json:
        for r in rows:
            print(json.dumps({"task": args.task, **r}))
        return
    print(f"{args.task}: env steps/s, measured in this run")
    print("| envs | tr2.make_vec | Python loop over tr2.make | ratio |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['num_envs']} | {r['vector_sps']:,.0f} | {r['python_loop_sps']:,.0f} | {r['ratio']:.1f}× |")


if __name__ == "__main__":
    main()
