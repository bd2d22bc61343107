"""svrl.learn and svrl.evaluate against the command line over the adapter:
the same seed and parameters give the same model bytes and the same score;
and every way an environment or a parameter can be wrong."""

import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import svrl
from conftest import ADAPTER, cli_error, needs_gym, run

pytestmark = needs_gym


def make(env_id="CartPole-v1", **kw):
    import gymnasium as gym

    return gym.make(env_id, **kw)


def cli_learn(bins, tmp_path, env_id, seed, flags=()):
    out = tmp_path / f"cli-{env_id}-{seed}.bin"
    run([bins["trainer"], "learn", "--env-cmd", f"python3 {ADAPTER} {env_id}",
         "--seed", str(seed), "--out", str(out), "--quiet", *flags])
    return out.read_bytes()


@pytest.mark.parametrize("seed", [1, 7])
def test_the_same_seed_gives_the_clis_model_bytes(bins, tmp_path, seed):
    cli = cli_learn(bins, tmp_path, "CartPole-v1", seed, ["--trials", "4"])
    model = svrl.learn(make(), trials=4, seed=seed)
    assert model.bytes == cli
    assert model.world == "gym-CartPole-v1"
    assert model.observation_names[0] == "cart_position"


def test_parameters_are_the_clis_flags(bins, tmp_path):
    flags = ["--trials", "3", "--q-sigma-gen", "0.6", "--q-retrain-steps", "50",
             "--max-steps", "900"]
    cli = cli_learn(bins, tmp_path, "CartPole-v1", 3, flags)
    a = svrl.learn(make(), trials=3, seed=3, q_sigma_gen=0.6, total_timesteps=900,
                   svm_q={"retrain_steps": 50})
    assert a.bytes == cli
    b = svrl.learn(make(), seed=3, trials=3, max_steps=900,
                   svm_q={"sigma_gen": 0.6, "retrain_steps": 50})
    assert b.bytes == cli


def test_a_goal_task_learns_as_the_cli_does(bins, tmp_path):
    cli = cli_learn(bins, tmp_path, "MountainCar-v0", 2, ["--trials", "6", "--max-steps", "1200"])
    model = svrl.learn(make("MountainCar-v0"), trials=6, total_timesteps=1200, seed=2)
    assert model.bytes == cli


def test_evaluate_is_trainer_evaluate(bins, tmp_path, cartpole_model):
    model, path = cartpole_model
    import json

    for deterministic, policy in [(True, "greedy"), (False, "epsilon-greedy")]:
        out = run([bins["trainer"], "evaluate", "--model", str(path), "--env-cmd",
                   f"python3 {ADAPTER} CartPole-v1", "--episodes", "7", "--seed", "4",
                   "--policy", policy, "--json"]).stdout
        cli = json.loads(out)
        e = svrl.evaluate(model, make(), n_episodes=7, seed=4, deterministic=deterministic)
        assert e.episodes == 7 and e.policy == policy
        assert e.action_hash == f"{cli['action_hash']:016x}"
        assert e.mean_reward == cli["total_reward"]["mean"]
        assert e.std_reward == cli["total_reward"]["std"]
        assert e.mean_length == cli["length"]["mean"]
        assert e.trial_cap == cli["trial_cap"] == 500
        mean, std = e
        assert (mean, std) == (e.mean_reward, e.std_reward)
    with pytest.raises(svrl.EnvError, match="the model is of the world `gym-CartPole-v1`"):
        svrl.evaluate(model, make("Acrobot-v1"))


def test_progress_gets_every_trial_and_its_exception_stops_learning():
    seen = []
    svrl.learn(make(), trials=3, seed=1, progress=seen.append)
    assert [r["trial"] for r in seen] == [1, 2, 3]
    assert all(r["trials"] == 3 and r["steps"] > 0 for r in seen)

    def stop(record):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        svrl.learn(make(), trials=50, seed=1, progress=stop)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"trials": 0}, "parameter `trials` \\(--trials\\) = 0 is invalid: must be ≥ 1"),
        ({"q_discount": 1.0}, "`svm_q.discount`"),
        ({"sigma_gen": -1.0}, "`sigma_gen`"),
        ({"no_such_key": 1}, "no_such_key"),
        ({"trials": "many"}, "key `trials`"),
        ({"svm_q": {"neighbours": 3}}, "neighbours"),
        ({"step": 0.2}, "`step` does not apply"),
        ({"epsilon": None}, "None is not a value"),
        ({"method": "dqn"}, "method \"dqn\""),
    ],
)
def test_bad_parameters_are_parameter_errors(kw, match):
    with pytest.raises(svrl.ParameterError, match=match):
        svrl.learn(make(), seed=1, **kw)


def test_bad_parameters_have_the_clis_messages(bins):
    p = run([bins["trainer"], "learn", "--env-cmd", f"python3 {ADAPTER} CartPole-v1",
             "--out", "/dev/null", "--q-discount", "1.5"], ok=False)
    with pytest.raises(svrl.ParameterError) as e:
        svrl.learn(make(), q_discount=1.5)
    assert cli_error(p).endswith(str(e.value))


@pytest.mark.parametrize(
    "env_id, match",
    [
        ("MountainCarContinuous-v0", "action space .* is not discrete"),
        ("Pendulum-v1", "is not discrete"),
        ("FrozenLake-v1", "observation space .* is not a flat box"),
        ("Blackjack-v1", "is not a flat box"),
    ],
)
def test_unsupported_environments_are_env_errors(env_id, match):
    with pytest.raises(svrl.EnvError, match=match):
        svrl.learn(make(env_id), trials=1)
    with pytest.raises(svrl.EnvError, match=match):
        svrl.evaluate(svrl.Model.load(ADAPTER.parent.parent / "docs/results/svm-q-seed1.bin"),
                      make(env_id))


def broken(kind, after=3):
    """A CartPole that goes wrong at its `after`-th step."""
    import gymnasium as gym

    class Broken(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.n = 0
            self.closed = False

        def step(self, action):
            self.n += 1
            obs, r, term, trunc, info = self.env.step(action)
            if self.n < after:
                return obs, r, term, trunc, info
            if kind == "raise":
                raise RuntimeError("motor driver fault")
            if kind == "interrupt":
                raise KeyboardInterrupt
            if kind == "nan":
                obs = obs.copy()
                obs[2] = np.nan
            if kind == "dim":
                obs = obs[:3]
            if kind == "reward":
                r = math.inf
            if kind == "text":
                obs = "north"
            return obs, r, term, trunc, info

        def close(self):
            self.closed = True
            super().close()

    return Broken(make())


def test_an_exception_of_env_step_is_raised_with_where_it_happened():
    with pytest.raises(RuntimeError, match="motor driver fault") as e:
        svrl.learn(broken("raise"), trials=5, seed=1)
    assert any("env.step" in n and "trial 1, step 3" in n for n in e.value.__notes__)


@pytest.mark.parametrize(
    "kind, match",
    [
        ("nan", "observation component 2 is not a finite f32"),
        ("dim", "the observation has 3 components, the declared dimension is 4"),
        ("reward", "the reward inf is not a finite f32"),
        ("text", "not a list of numbers"),
    ],
)
def test_unusable_steps_are_env_errors(kind, match):
    with pytest.raises(svrl.EnvError, match=match) as e:
        svrl.learn(broken(kind), trials=5, seed=1)
    assert "trial 1, step 3 (action" in str(e.value)


def test_a_closed_environment_is_an_env_error():
    env = broken("none")
    env.close()
    with pytest.raises(svrl.EnvError, match="is closed"):
        svrl.learn(env, trials=1)


def test_keyboard_interrupt_in_the_environment_stops_learning():
    with pytest.raises(KeyboardInterrupt):
        svrl.learn(broken("interrupt", after=40), trials=50, seed=1)


def test_ctrl_c_stops_learning_between_steps():
    """SIGINT while learning (the learner in Rust most of the time): raised
    as KeyboardInterrupt within a moment, not after the run."""
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            svrl.learn(make(), trials=10_000, total_timesteps=10_000_000, seed=1)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 30


def test_no_goal_no_model_as_on_the_command_line(bins):
    """The paper's method learns from goal trials only: in CartPole (no
    goal) there is no model, on the command line as here."""
    p = run([bins["trainer"], "learn", "--env-cmd", f"python3 {ADAPTER} CartPole-v1",
             "--method", "paper", "--trials", "2", "--out", "/dev/null"], ok=False)
    assert "no trial reached the goal in 2 trials" in cli_error(p)
    with pytest.raises(svrl.LearnError, match="no trial reached the goal in 2 trials"):
        svrl.learn(make(), method="paper", trials=2)
