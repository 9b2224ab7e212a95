"""The bindings against the Rust env: same episodes, Gymnasium's API, clear errors."""

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tr2

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "static" / "models"


def digest_of(obs0, steps):
    """tr2's episode digest (rollout::EpisodeDigest): SHA-256 over the little-endian f32 bytes of
    the first observation, then each step's action, observation and reward."""
    h = hashlib.sha256()
    h.update(np.asarray(obs0, np.float32).tobytes())
    for action, obs, reward in steps:
        h.update(np.asarray(action, np.float32).tobytes())
        h.update(np.asarray(obs, np.float32).tobytes())
        h.update(np.float32(reward).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("task", ["box-pusher", "couch-short-3", "stack-tower-2"])
def test_the_vector_env_equals_the_rust_env_step_for_step(task):
    envs = tr2.make_vec(task, 3, seed=40)
    obs, _ = envs.reset(seed=40)
    dim = envs.layout["obs_dim"]
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (60, envs.layout["act_dim"])).astype(np.float32)
    # Env 2 of the batch runs seed 42; its low-level observation is the newest frame's head.
    first = obs["frames"][2, -1, :dim].copy()
    steps = []
    for a in actions:
        batch = np.zeros((3, envs.layout["act_dim"]), np.float32)
        batch[2] = a
        obs, reward, terminated, truncated, info = envs.step(batch)
        steps.append((a, obs["frames"][2, -1, :dim].copy(), reward[2]))
        if terminated[2] or truncated[2]:
            break
    assert digest_of(first, steps) == tr2._tr2.rust_digest(task, 42, actions[: len(steps)])


def test_next_step_autoreset():
    envs = tr2.make_vec("box-pusher", 2, seed=0)
    assert envs.metadata["autoreset_mode"].name == "NEXT_STEP"
    envs.reset(seed=0)
    zeros = np.zeros((2, 2), np.float32)
    for t in range(200):
        obs, reward, terminated, truncated, info = envs.step(zeros)
    assert truncated.all(), "a still agent runs to the 200-step limit"
    obs, reward, terminated, truncated, info = envs.step(zeros)
    assert info["autoreset"].all() and (reward == 0).all()
    fresh = tr2.make_vec("box-pusher", 1)
    again, _ = fresh.reset(seed=2)  # env 0's second episode: seed 0 + 0 + 2·1
    # The same start as a fresh env's; older frames are masked out (and kept, as the reference's
    # clear_past_obs does), so only the valid ones compare.
    np.testing.assert_array_equal(obs["frames"][0, -1], again["frames"][0, -1])
    np.testing.assert_array_equal(obs["frame_mask"][0], again["frame_mask"][0])
    np.testing.assert_array_equal(obs["plan"][0], again["plan"][0])


@pytest.mark.parametrize("task", ["box-pusher", "box-pusher-obstacles", "couch-short-3", "stack-tower-2", "stack-custom:[[0.07,0.0,0.02]]"])
def test_check_env_passes(task):
    check_env(tr2.make(task), skip_render_check=True)


def test_every_registered_task_makes_an_env():
    for task in tr2.task_ids():
        env = tr2.make(task)
        obs, _ = env.reset(seed=1)
        assert env.observation_space.contains(obs), task


def test_bad_input_raises_and_never_aborts():
    envs = tr2.make_vec("box-pusher", 2)
    with pytest.raises(ValueError, match="call reset"):
        envs.step(np.zeros((2, 2), np.float32))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros((2, 3), np.float32))
    with pytest.raises(ValueError, match="non-finite"):
        envs.step(np.array([[np.nan, 0], [0, 0]], np.float32))
    with pytest.raises(ValueError, match="unknown task"):
        tr2.make_vec("nope", 1)
    with pytest.raises(ValueError, match="num_envs"):
        tr2.make_vec("box-pusher", 0)
    with pytest.raises(ValueError, match="controller_obs"):
        tr2.make_vec("box-pusher", 1, controller_obs=["pixels"])
    env = tr2.make("box-pusher")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match="empty"):
        tr2.plan("box-pusher", 0, sketch=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        tr2.plan("box-pusher", 0, sketch=np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="unknown plan family"):
        tr2.plan("box-pusher", 0, family="spiral")


def test_a_training_pool_repeats_its_layouts():
    # Two layouts, one plan each: every reset lands on one of them.
    envs = tr2.make_vec("box-pusher", 4, controller_obs=["gc"], pool=2, pool_variants=1)
    starts = {tuple(np.round(envs.reset(seed=s)[0]["gc"][i], 5)) for s in range(8) for i in range(4)}
    assert len(starts) == 2
    with pytest.raises(ValueError):
        tr2.make_vec("box-pusher", 1, pool=1 << 40)


def test_plans_come_as_arrays():
    p = tr2.plan("box-pusher", 3)
    assert p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == 4
    line = tr2.plan("box-pusher", 3, family="line", draw=1)
    assert not np.array_equal(p, line)
    sketched = tr2.plan("box-pusher", 3, sketch=[[0.0, 0.0], [0.3, 0.3]])
    np.testing.assert_allclose(sketched[-1, :2], [0.3, 0.3], atol=1e-5)


def test_a_truncated_checkpoint_is_refused(tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{")
    with pytest.raises(ValueError, match="truncated or corrupted"):
        tr2.Policy.load(str(bad))


def test_a_shipped_policy_solves_box_pusher_through_the_bindings():
    path = MODELS / "box-pusher-gpt2-warm" / "best_return.safetensors"
    if not path.exists():
        pytest.skip("the shipped checkpoints are not in this checkout")
    policy = tr2.Policy.load(str(path))
    assert policy.arch == "gpt2"
    envs = tr2.make_vec("box-pusher", 8, k=policy.k, prev_action=policy.prev_action)
    obs, _ = envs.reset(seed=1_000_000)
    solved = np.zeros(8, bool)
    done = np.zeros(8, bool)
    for _ in range(200):
        obs, reward, terminated, truncated, info = envs.step(policy.act(obs))
        solved |= info["success"] & ~done
        done |= terminated | truncated
        if done.all():
            break
    # `tr2 eval` measures this policy at 76.6% on these seeds; 8 episodes should see several.
    assert solved.sum() >= 3, solved
    with pytest.raises(ValueError, match="lacks"):
        policy.act({"plan": obs["plan"][0]})
