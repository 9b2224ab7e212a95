"""tr2 for Python: TR² trajectory-translation tasks (Rust, rapier physics) as Gymnasium envs.

    import tr2
    envs = tr2.make_vec("box-pusher", 64, seed=0)      # a gymnasium.vector.VectorEnv
    obs, info = envs.reset(seed=0)
    obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())

    env = tr2.make("stack-tower-4")                    # a gymnasium.Env
    policy = tr2.Policy.load("static/models/.../best_return.safetensors")
    action = policy.act(env.reset(seed=0)[0])

Observations are dicts of what tr2's own models read: the abstract plan's tokens (`plan`,
`plan_mask`), the last k low-level frames (`frames`, `frame_mask`), and the inputs of the GC and
SGC baselines (`gc`: observation + task goal; `sgc`: observation + the plan's sub-goal). The steps
run in Rust, across cores, with the GIL released.
"""

from __future__ import annotations

import json
from typing import Any, Iterable, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _tr2

__all__ = ["make", "make_vec", "plan", "task_ids", "Policy", "TrajectoryVectorEnv", "TrajectoryEnv", "OBS_KEYS"]

#: Every observation key, in order.
OBS_KEYS = ("plan", "plan_mask", "frames", "frame_mask", "gc", "sgc")


def task_ids() -> list[str]:
    """The registered task ids (custom Block Stacking layouts are `stack-custom:[[x,y,z],...]`)."""
    return list(_tr2.task_ids())


def _single_space(layout: dict[str, int], keys: Sequence[str]) -> spaces.Dict:
    f32, inf = np.float32, np.inf
    all_spaces = {
        "plan": spaces.Box(-inf, inf, (layout["max_len"], layout["plan_dim"]), f32),
        "plan_mask": spaces.Box(0, 1, (layout["max_len"],), np.uint8),
        "frames": spaces.Box(-inf, inf, (layout["k"], layout["frame_dim"]), f32),
        "frame_mask": spaces.Box(0, 1, (layout["k"],), np.uint8),
        "gc": spaces.Box(-inf, inf, (layout["gc_dim"],), f32),
        "sgc": spaces.Box(-inf, inf, (layout["sgc_dim"],), f32),
    }
    return spaces.Dict({k: all_spaces[k] for k in keys})


def _check_keys(controller_obs: Iterable[str] | None) -> tuple[str, ...]:
    keys = tuple(OBS_KEYS if controller_obs is None else controller_obs)
    unknown = [k for k in keys if k not in OBS_KEYS]
    if unknown or not keys:
        raise ValueError(f"controller_obs must name some of {OBS_KEYS}, got {keys}")
    return keys


class TrajectoryVectorEnv(VectorEnv):
    """`num_envs` envs of one tr2 task, stepped together in Rust with next-step autoreset."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str,
        num_envs: int,
        seed: int | None = None,
        controller_obs: Iterable[str] | None = None,
        k: int = 2,
        prev_action: bool = False,
        pool: int = 0,
        pool_variants: int = 0,
    ):
        self._keys = _check_keys(controller_obs)
        self._native = _tr2.VecEnv(
            task, int(num_envs), k=k, prev_action=prev_action, pool=int(pool), pool_variants=int(pool_variants)
        )
        self.layout: dict[str, int] = dict(self._native.layout())
        self.task = task
        self.num_envs = int(num_envs)
        self.single_observation_space = _single_space(self.layout, self._keys)
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.layout["act_dim"],), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._seed = seed
        self._started = False

    def _obs(self, d: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {k: d[k] for k in self._keys}

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, (list, tuple)):
            # One base seed names the batch: env i runs seed + i.
            seed = seed[0]
        if seed is None:
            seed = self._seed if (self._seed is not None and not self._started) else int(np.random.randint(0, 2**31))
        self._started = True
        obs = self._native.reset(int(seed))
        return self._obs(obs), {}

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float32)
        obs, reward, terminated, truncated, success, reset = self._native.step(actions)
        ones = np.ones(self.num_envs, dtype=bool)
        info = {"success": success, "_success": ones, "autoreset": reset, "_autoreset": ones}
        return self._obs(obs), reward, terminated, truncated, info

    def scene(self, i: int = 0) -> dict:
        """Env `i`'s scene (bodies, goal, obstacles) as plain data."""
        return json.loads(self._native.scene(i))


class TrajectoryEnv(gym.Env):
    """One env of a tr2 task: the abstract plan, the low-level physics and the trajectory-following
    reward. Call `reset` after an episode ends, as Gymnasium's API asks."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str,
        controller_obs: Iterable[str] | None = None,
        k: int = 2,
        prev_action: bool = False,
        pool: int = 0,
        pool_variants: int = 0,
    ):
        self._vec = TrajectoryVectorEnv(
            task, 1, controller_obs=controller_obs, k=k, prev_action=prev_action, pool=pool, pool_variants=pool_variants
        )
        self.layout = self._vec.layout
        self.task = task
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space
        self._over = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**31))
        obs, _ = self._vec.reset(seed=seed)
        self._over = False
        return {k: v[0] for k, v in obs.items()}, {}

    def step(self, action):
        if self._over:
            raise RuntimeError("the episode is over (or was never reset): call reset first")
        action = np.asarray(action, dtype=np.float32)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action has shape {action.shape}, expected {self.action_space.shape}")
        obs, reward, terminated, truncated, info = self._vec.step(action[None, :])
        self._over = bool(terminated[0] or truncated[0])
        return (
            {k: v[0] for k, v in obs.items()},
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            {"success": bool(info["success"][0])},
        )

    def scene(self) -> dict:
        """The scene (bodies, goal, obstacles) as plain data."""
        return self._vec.scene(0)


def make_vec(
    task: str,
    num_envs: int,
    seed: int | None = None,
    controller_obs: Iterable[str] | None = None,
    k: int = 2,
    prev_action: bool = False,
    pool: int = 0,
    pool_variants: int = 0,
) -> TrajectoryVectorEnv:
    """A Gymnasium vector env of `num_envs` envs of `task` (next-step autoreset).

    `controller_obs` picks observation keys (default: all of OBS_KEYS); `k` and `prev_action` set
    the frames window, and must match a tr2 policy's (`Policy.k`, `Policy.prev_action`). `pool` > 0
    trains on a fixed set of that many layouts × `pool_variants` plans (0: all; the reference's Box
    Pusher set is 1000 × 4), each episode one entry drawn by its seed, as tr2's `env.train_pool`."""
    return TrajectoryVectorEnv(
        task, num_envs, seed=seed, controller_obs=controller_obs, k=k, prev_action=prev_action,
        pool=pool, pool_variants=pool_variants,
    )


def make(task: str, **options: Any) -> TrajectoryEnv:
    """A single Gymnasium env of `task`; `options` as `make_vec`'s (`controller_obs`, `k`,
    `prev_action`, `pool`, `pool_variants`)."""
    return TrajectoryEnv(task, **options)


def plan(task: str, seed: int, sketch=None, family: str = "heuristic", draw: int | None = None) -> np.ndarray:
    """The abstract plan of `task` from `seed`, `[T, state_dim]`: the heuristic's (variant
    `seed % 4`, or `draw`), a generated family's (`line`, `bend`, `arc`; shape drawn from `draw`),
    or one dreamed from `sketch`, an `[S, 2]` array of agent positions."""
    if sketch is not None:
        sketch = np.ascontiguousarray(sketch, dtype=np.float32)
    return _tr2.plan(task, int(seed), sketch=sketch, family=family, draw=draw)


class Policy:
    """A tr2 checkpoint's deterministic policy on observation dicts."""

    def __init__(self, native):
        self._native = native
        self.header = json.loads(native.header)

    @classmethod
    def load(cls, path: str) -> "Policy":
        """Loads a `.safetensors` checkpoint; raises ValueError on a truncated or foreign file."""
        return cls(_tr2.Policy.load(str(path)))

    @property
    def k(self) -> int:
        """The frames window the policy reads (make the env with the same `k`)."""
        return self._native.k

    @property
    def prev_action(self) -> bool:
        """Whether its frames carry the previous action (make the env with the same)."""
        return self._native.prev_action

    @property
    def arch(self) -> str:
        """`gpt2`, `lstm`, `gc` or `sgc`."""
        return self._native.arch

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The deterministic action for one env's observation, or `[n, act_dim]` for a batch."""
        missing = [k for k in ("plan", "plan_mask", "frames", "frame_mask") if k not in obs]
        flat_key = {"gc": "gc", "sgc": "sgc"}.get(self.arch)
        if flat_key and flat_key not in obs:
            missing.append(flat_key)
        if missing:
            raise ValueError(f"the observation lacks {missing}")
        plan_ = np.asarray(obs["plan"], dtype=np.float32)
        if plan_.ndim == 3:
            return np.stack([self.act({k: v[i] for k, v in obs.items()}) for i in range(plan_.shape[0])])
        flat = np.asarray(obs[flat_key], dtype=np.float32) if flat_key else np.zeros(0, np.float32)
        return self._native.act(
            np.ascontiguousarray(plan_),
            np.ascontiguousarray(obs["plan_mask"], dtype=np.uint8),
            np.ascontiguousarray(obs["frames"], dtype=np.float32),
            np.ascontiguousarray(obs["frame_mask"], dtype=np.uint8),
            np.ascontiguousarray(flat),
        )
