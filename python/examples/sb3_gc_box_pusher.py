"""Stable-Baselines3's PPO trains the GC baseline on Box Pusher through tr2's env: an outside PPO
on our env, as a check of the env and of tr2's own PPO (docs/python.md).

The paper's GC settings as far as SB3 allows (spec/reference.md §4.3, §5): 20 envs × 1000 steps
per rollout, minibatch 1024, 3 passes, Adam 3e-4, γ 0.99, λ 0.97, clip 0.2, no entropy bonus, no
gradient clipping, KL stop at 1.5 × 0.15, log-std −0.5, ReLU layers 32-128-128 on the 6-D
goal + agent + box input, the reference's training pool (1000 layouts × 4 plans). What SB3 does
differently: the mean is not tanh-squashed, the critic regresses on GAE returns (the reference:
reward-to-go), one optimiser over actor and critic (the reference: two), advantages normalised per
minibatch (the reference: per epoch), and rollouts carry episodes over from one epoch to the next.

    pip install stable-baselines3
    python python/examples/sb3_gc_box_pusher.py --steps 20000000 --eval-every 5000000 --out sb3-gc

Every `--eval-every` steps the deterministic policy runs 128 unseen layouts (seeds 1,000,000 +
i, stop at the first success) and one JSON line per evaluation goes to `<out>/evals.jsonl`.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

import tr2

TASK = "box-pusher"


def make_env(seed: int):
    def thunk():
        env = tr2.make(TASK, controller_obs=["gc"], k=1, pool=1000)
        env.reset(seed=seed)
        return env

    return thunk


def success_rate(model: PPO, episodes: int = 128, first_seed: int = 1_000_000, task: str = TASK) -> float:
    """Deterministic success on `episodes` unseen layouts (an episode succeeds once it reaches the goal)."""
    env = tr2.make(task, controller_obs=["gc"], k=1)
    solved = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=first_seed + i)
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if info["success"]:
                solved += 1
                break
            if terminated or truncated:
                break
    return solved / episodes


class Evaluate(BaseCallback):
    """Evaluates every `every` env steps and logs the training success of finished episodes."""

    def __init__(self, every: int, out: str):
        super().__init__()
        self.every, self.out, self.next = every, out, every
        self.successes: list[bool] = []
        self.start = time.time()

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done:
                self.successes.append(bool(info["success"]))  # success is sticky within an episode
        if self.num_timesteps >= self.next:
            self.next += self.every
            row = {
                "env_steps": self.num_timesteps,
                "wall_s": round(time.time() - self.start, 1),
                "training_success": float(np.mean(self.successes)) if self.successes else 0.0,
                "box_pusher": success_rate(self.model),
                "box_pusher_obstacles": success_rate(self.model, task="box-pusher-obstacles"),
            }
            self.successes = []
            print(json.dumps(row), flush=True)
            with open(os.path.join(self.out, "evals.jsonl"), "a") as f:
                f.write(json.dumps(row) + "\n")
            self.model.save(os.path.join(self.out, f"model_{self.num_timesteps}"))
        return True


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=20_000_000)
    p.add_argument("--eval-every", type=int, default=5_000_000)
    p.add_argument("--seed", type=int, default=1332)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", default="sb3-gc-box-pusher")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    torch.set_num_threads(a.threads)
    envs = DummyVecEnv([make_env(a.seed * 1000 + i) for i in range(20)])
    model = PPO(
        "MultiInputPolicy",
        envs,
        n_steps=1000,
        batch_size=1024,
        n_epochs=3,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.97,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=1.0,
        max_grad_norm=1e10,
        target_kl=0.15,
        policy_kwargs=dict(
            net_arch=dict(pi=[32, 128, 128], vf=[32, 128, 128]),
            activation_fn=torch.nn.ReLU,
            log_std_init=-0.5,
            ortho_init=False,
        ),
        seed=a.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=a.steps, callback=Evaluate(a.eval_every, a.out))


if __name__ == "__main__":
    main()
