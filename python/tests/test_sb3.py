"""Stable-Baselines3's `evaluate_policy` runs an svrl model as it runs one
of its own: it calls `model.predict(observations, state=…,
episode_start=…, deterministic=…)` on a vectorized environment's batch and
unpacks `(actions, states)`. With SB3 installed this uses SB3 itself;
otherwise a shim that makes exactly SB3's calls (torch is not needed)."""

import numpy as np
import pytest

import svrl
from conftest import needs_gym

pytestmark = needs_gym


class OneEnvVec:
    """The part of SB3's DummyVecEnv that evaluate_policy uses: one
    environment, batched observations, automatic resets."""

    def __init__(self, env, seed):
        self.env, self.num_envs, self.seed = env, 1, seed

    def reset(self):
        obs, _ = self.env.reset(seed=self.seed)
        self.seed = None
        return obs[None, :]

    def step(self, actions):
        assert actions.shape == (1,) and actions.dtype == np.int64
        obs, r, term, trunc, info = self.env.step(actions[0])
        done = term or trunc
        if done:
            obs, _ = self.env.reset()
        return obs[None, :], np.array([r]), np.array([done]), [info]


def sb3_evaluate_policy(model, env, n_eval_episodes=10, deterministic=True):
    """SB3 2.x's evaluate_policy loop, reduced to one environment."""
    episode_rewards, episode_lengths = [], []
    observations = env.reset()
    states = None
    episode_starts = np.ones((env.num_envs,), dtype=bool)
    current_reward, current_length = 0.0, 0
    while len(episode_rewards) < n_eval_episodes:
        actions, states = model.predict(
            observations,
            state=states,
            episode_start=episode_starts,
            deterministic=deterministic,
        )
        observations, rewards, dones, infos = env.step(actions)
        current_reward += rewards[0]
        current_length += 1
        episode_starts = dones
        if dones[0]:
            episode_rewards.append(current_reward)
            episode_lengths.append(current_length)
            current_reward, current_length = 0.0, 0
    return float(np.mean(episode_rewards)), float(np.std(episode_rewards))


def test_evaluate_policy_runs_an_svrl_model(cartpole_model):
    import gymnasium as gym

    model, _ = cartpole_model
    try:
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.evaluation import evaluate_policy
    except ImportError:
        mean, std = sb3_evaluate_policy(model, OneEnvVec(gym.make("CartPole-v1"), 3), 5)
    else:
        mean, std = evaluate_policy(model, make_vec_env("CartPole-v1", n_envs=1, seed=3), 5)
    assert mean > 0 and std >= 0
    # The same figures as svrl.evaluate's, unpacked the same way.
    m2, s2 = svrl.evaluate(model, gym.make("CartPole-v1"), n_episodes=5, seed=3)
    assert m2 > 0 and s2 >= 0
