"""A Gymnasium environment as an svrl world: what it declares to the
learner and how its steps read, in one place for both ways of learning
from it — in process (`svrl.learn`, `svrl.evaluate`) and as a simulator of
`trainer learn --env-cmd` (`examples/gymnasium_adapter.py` imports this
file). The same environment therefore gives the same world, the same
parameter defaults and the same transitions either way.

This module needs only the standard library (and the environment): it does
not import the compiled part of the package, so the adapter can load it
from a source checkout without svrl being installed.

* `declaration(env, ...)`: the declaration of the line protocol
  (docs/env-protocol.md): world name, dimension, action count, names,
  bounds (the space's where finite, `FINITE_RANGES` where not), the
  registered time limit as the trial cap, the `reward_threshold`, and the
  trainer's parameter defaults for the environment (`TRAINER_DEFAULTS`).
* `Simulator(env, terminated=...)`: seeded resets and steps, with
  Gymnasium's `terminated` read as the goal (`GOAL_TASKS`) or a failure,
  and `truncated` sent only when the state is not terminal.
"""

import math

# Observation and action names of some environments (others: x0…, a0…).
KNOWN_NAMES = {
    "MountainCar-v0": (["position", "velocity"], ["left", "none", "right"]),
    "CartPole-v1": (
        ["cart_position", "cart_velocity", "pole_angle", "pole_velocity"],
        ["left", "right"],
    ),
    "Acrobot-v1": (
        ["cos1", "sin1", "cos2", "sin2", "omega1", "omega2"],
        ["torque-", "none", "torque+"],
    ),
}

# Environments whose `terminated` is reaching the goal (the default of
# `terminated=`; elsewhere it is a failure, like CartPole's pole falling).
GOAL_TASKS = {"MountainCar-v0", "MountainCarContinuous-v0", "Acrobot-v1"}

# Finite ranges for components whose space bound is infinite: the ranges
# the states of a typical episode stay in, so that a metric can be derived.
FINITE_RANGES = {
    "CartPole-v1": {1: (-3.0, 3.0), 3: (-3.5, 3.5)},
    "CartPole-v0": {1: (-3.0, 3.0), 3: (-3.5, 3.5)},
}

# What each environment brings to the trainer (a table of the `--config`
# file's structure): the learning budget in environment steps at which
# svrl is scored (`max_steps`, Stable-Baselines3's `total_timesteps`), and
# for MountainCar-v0, whose value function changes on a finer scale than
# the trainer's defaults for a simulator assume, the widths of the built-in
# Mountain Car world (svrl-trainer's `QParams::mountain_car`); for
# Acrobot-v1 a narrower width of the value averages and a smaller support
# set.
TRAINER_DEFAULTS = {
    "MountainCar-v0": {
        "max_steps": 30_000,
        "svm_q": {
            "d_th": 0.01,
            "sigma_value": 0.02,
            "sigma_gen": 0.03,
            "net_radius": 0.03,
            "epsilon": 0.05,
        },
    },
    # A value function that changes on a finer scale than the defaults
    # assume (the swing's timing): narrower value averages. In 6-D the net
    # reaches any budget; 500 support vectors deploy better than 1500, in
    # a third of the flash, and learn faster (docs/parameters.md).
    "Acrobot-v1": {
        "max_steps": 25_000,
        "svm_q": {"sigma_value": 0.03, "max_support_vectors": 500},
    },
    # Episodes of 500 steps: a discount whose horizon 1/(1 − γ) = 200
    # steps sees a fall coming from farther away.
    "CartPole-v1": {"max_steps": 12_500, "svm_q": {"discount": 0.995}},
}

# What `terminated` may mean.
TERMINATED_CHOICES = ("goal", "failure", "reset")


class UnsupportedEnvironment(ValueError):
    """The environment's spaces are not those svrl learns in: a discrete
    action space and a flat box observation space."""


def env_id(env):
    """The registered id of `env` (`env.spec.id`), or None."""
    spec = getattr(env, "spec", None)
    return getattr(spec, "id", None)


def model_name(text):
    """`text` as a name the trainer accepts: at most 32 bytes of letters,
    digits, `_`, `-` and `.`."""
    clean = "".join(c if c.isascii() and (c.isalnum() or c in "_-.") else "_" for c in text)
    return clean[:32] or "gymnasium"


def observation(obs):
    """An observation as the protocol sends it: a list of Python floats."""
    return [float(v) for v in obs]


def check_spaces(env, label=None):
    """Raises `UnsupportedEnvironment` unless `env` has a discrete action
    space and a flat box observation space; returns (dim, n_actions)."""
    from gymnasium import spaces

    label = label or env_id(env) or type(env).__name__
    if not isinstance(env.action_space, spaces.Discrete):
        raise UnsupportedEnvironment(
            f"{label}: the action space {env.action_space} is not discrete"
        )
    space = env.observation_space
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        raise UnsupportedEnvironment(f"{label}: the observation space {space} is not a flat box")
    if int(env.action_space.start) != 0:
        raise UnsupportedEnvironment(
            f"{label}: the action space {env.action_space} does not start at 0"
        )
    return space.shape[0], int(env.action_space.n)


def declared_bounds(env_id, space):
    """The space's bounds where finite, else the table's, else none."""
    table = FINITE_RANGES.get(env_id, {})
    bounds = []
    for i, (lo, hi) in enumerate(zip(space.low, space.high)):
        if math.isfinite(lo) and math.isfinite(hi):
            bounds.append([float(lo), float(hi)])
        elif i in table:
            bounds.append(list(table[i]))
        else:
            bounds.append(None)
    return bounds


def terminated_meaning(env_id, terminated=None, protocol=2):
    """What the environment's `terminated` means: `terminated` if given,
    else `goal` for the tasks of `GOAL_TASKS` and `failure` for the others."""
    meaning = terminated or ("goal" if env_id in GOAL_TASKS else "failure")
    if meaning not in TERMINATED_CHOICES:
        raise ValueError(f"terminated={meaning!r} is not one of {', '.join(TERMINATED_CHOICES)}")
    if protocol == 2 and meaning == "reset":
        raise ValueError("--terminated reset is --protocol 1's; protocol 2 says `failure`")
    return meaning


def declaration(
    env,
    name=None,
    *,
    label=None,
    max_episode_steps=None,
    protocol=2,
    defaults=None,
):
    """The declaration of `env` (a dict, the protocol's first line): its
    registered id names the world (`gym-<id>`, or `name`), the names and
    ranges of `KNOWN_NAMES` and `FINITE_RANGES`, the trial cap from
    `max_episode_steps` or the registered time limit, its
    `reward_threshold`, and `defaults` or `TRAINER_DEFAULTS` (protocol 2)."""
    eid = env_id(env)
    dim, n_actions = check_spaces(env, label)
    space = env.observation_space
    v2 = protocol == 2
    spec = getattr(env, "spec", None)
    cap = max_episode_steps or (spec and spec.max_episode_steps) or None
    decl = {
        "protocol": protocol,
        "world": model_name(name or f"gym-{eid or type(env.unwrapped).__name__}"),
        "obs_dim": dim,
        "n_actions": n_actions,
        "bounds": declared_bounds(eid, space)
        if v2
        else [
            [float(lo), float(hi)] if math.isfinite(lo) and math.isfinite(hi) else None
            for lo, hi in zip(space.low, space.high)
        ],
    }
    if cap:
        decl["max_episode_steps" if v2 else "trial_cap"] = int(cap)
    threshold = spec.reward_threshold if spec else None
    if v2 and threshold is not None:
        decl["reward_threshold"] = float(threshold)
    defaults = defaults if defaults is not None else TRAINER_DEFAULTS.get(eid)
    if v2 and defaults:
        decl["defaults"] = defaults
    obs_names, act_names = KNOWN_NAMES.get(eid, (None, None))
    if obs_names and len(obs_names) == dim and len(act_names) == n_actions:
        decl["observation_names"] = obs_names
        decl["action_names"] = act_names
    return decl


def is_closed(env):
    """Whether `env` or one of the environments it wraps says it is closed
    (a `closed` attribute that is true, as Gymnasium's vector environments
    have)."""
    seen = 0
    while env is not None and seen < 64:
        if getattr(env, "closed", False) is True:
            return True
        env = getattr(env, "env", None)
        seen += 1
    return False


class Simulator:
    """Seeded episodes of `env` in the protocol's terms.

    `reset(seed)` returns the start observation; `step(action)` returns
    `(observation, reward, terminated, truncated, goal)` with Gymnasium's
    reward, `terminated` (a terminal state: the goal if `terminated` means
    `goal`), `truncated` only when the state is not terminal (Gymnasium's
    time limit on a terminal step: the terminal state wins), and `goal`.
    Observations are returned as the environment gives them (the adapter
    sends `observation(obs)`).
    """

    def __init__(self, env, terminated="failure"):
        self.env = env
        self.goal_when_terminated = terminated == "goal"

    def reset(self, seed):
        obs, _ = self.env.reset(seed=seed)
        return obs

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        terminated, truncated = bool(terminated), bool(truncated)
        goal = terminated and self.goal_when_terminated
        return obs, float(reward), terminated, truncated and not terminated, goal
