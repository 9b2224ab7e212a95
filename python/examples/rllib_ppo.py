"""Ray RLlib's PPO trains the GC baseline on Box Pusher over tr2's env, with its env runners spread
over a Ray cluster: how a researcher who outgrows one machine scales sampling out (docs/python.md).

    pip install "ray[rllib]" torch
    ray start --head                                 # a local cluster (or skip: a private one starts)
    python python/examples/rllib_ppo.py --address auto --runners 2 --iters 5

On several machines: `ray start --head` on one, `ray start --address <head-ip>:6379` on the others
(each with tr2 installed), then run this script on any of them with `--address auto` and as many
`--runners` as the cluster has cores to spare; RLlib places the runners across the machines.

Each iteration samples `--batch` env steps from the runners (the paper's 20,000) and takes PPO's
steps on them (minibatch 1,024, 3 passes, lr 3e-4, γ 0.99, λ 0.97, clip 0.2, no entropy bonus, no KL
penalty, no gradient clipping, ReLU 32-128-128 on the 6-D goal + agent + box input, the reference's
training pool). One JSON line per iteration: env steps sampled, its seconds, env steps per second.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
from ray.tune.registry import register_env

import tr2


def make_env(_config):
    # RLlib's default encoder reads a flat Box: the GC input is the Dict's only key.
    return gym.wrappers.FlattenObservation(tr2.make("box-pusher", controller_obs=["gc"], k=1, pool=1000))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--address", default=None, help="Ray cluster address (`auto`: the running one); none starts a private one")
    p.add_argument("--runners", type=int, default=2, help="env runners (one process each)")
    p.add_argument("--envs-per-runner", type=int, default=10)
    p.add_argument("--batch", type=int, default=20_000)
    p.add_argument("--iters", type=int, default=5)
    a = p.parse_args()
    ray.init(address=a.address)
    register_env("tr2-box-pusher-gc", make_env)
    config = (
        PPOConfig()
        .environment("tr2-box-pusher-gc")
        .env_runners(num_env_runners=a.runners, num_envs_per_env_runner=a.envs_per_runner)
        .training(
            train_batch_size_per_learner=a.batch,
            minibatch_size=1024,
            num_epochs=3,
            lr=3e-4,
            gamma=0.99,
            lambda_=0.97,
            clip_param=0.2,
            entropy_coeff=0.0,
            use_kl_loss=False,
            vf_loss_coeff=1.0,
            grad_clip=None,
        )
        .rl_module(
            model_config=DefaultModelConfig(fcnet_hiddens=[32, 128, 128], fcnet_activation="relu", vf_share_layers=False)
        )
    )
    algo = config.build_algo()
    for i in range(a.iters):
        start = time.time()
        result = algo.train()
        wall = time.time() - start
        runners = result["env_runners"]
        sampled = int(runners["num_env_steps_sampled"])
        # PPO samples, then learns: steps per wall-clock second of the whole iteration.
        row = {
            "iteration": i + 1,
            "runners": a.runners,
            "env_steps": sampled,
            "iteration_s": round(wall, 2),
            "steps_per_s": round(sampled / wall),
            "episode_return_mean": float(runners.get("episode_return_mean", float("nan"))),
        }
        print(json.dumps(row), flush=True)
    algo.stop()


if __name__ == "__main__":
    main()
