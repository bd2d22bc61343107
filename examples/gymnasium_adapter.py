#!/usr/bin/env python3
"""Any Gymnasium environment with a discrete action space and a box
observation space as a simulator for `trainer learn --env-cmd`, over the
line protocol of docs/env-protocol.md (version 2).

    python3 -m pip install gymnasium
    trainer learn --env-cmd "python3 examples/gymnasium_adapter.py MountainCar-v0" \\
        --out gym-mc.bin

Each step reply carries Gymnasium's own `reward`, `terminated` and
`truncated` (when both are set, as Gymnasium's time limit does on a
terminal step, the terminal state wins: `truncated` is sent false). The
environment keeps its registered time limit (`max_episode_steps` of
`env.spec`, e.g. 200 for MountainCar-v0, 500 for CartPole-v1), declared to
the trainer as the trial cap, so a score is Gymnasium's own;
`--max-episode-steps N` sets another. In goal-reaching tasks
(MountainCar-v0, Acrobot-v1: the table `GOAL_TASKS`) `terminated` is the
goal; in the others (CartPole-v1) it is a failure. `--terminated
goal|failure` chooses otherwise.

The declaration brings the environment's `reward_threshold` (Gymnasium's
"solved" score), its observation space's bounds where finite, finite
ranges from the table `FINITE_RANGES` where the space's are infinite
(CartPole-v1's velocities), and parameter defaults for the trainer from
`TRAINER_DEFAULTS` or `--defaults JSON`. Each trial's reset passes the
trainer's seed to `env.reset(seed=…)`, so a run is reproducible.

`--protocol 1` speaks the first version instead: no rewards, the
environment's `terminated` is the goal (`--terminated goal`) or a failure
after which the adapter puts the agent back at a fresh start (`reset`), as
is a truncation.
"""

import argparse
import json
import math
import sys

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
# `--terminated`; elsewhere it is a failure, like CartPole's pole falling).
GOAL_TASKS = {"MountainCar-v0", "MountainCarContinuous-v0", "Acrobot-v1"}

# Finite ranges for components whose space bound is infinite: the ranges
# the states of a typical episode stay in, so that a metric can be derived.
FINITE_RANGES = {
    "CartPole-v1": {1: (-3.0, 3.0), 3: (-3.5, 3.5)},
    "CartPole-v0": {1: (-3.0, 3.0), 3: (-3.5, 3.5)},
}

# Parameter defaults declared to the trainer per environment (a table of
# the `--config` file's structure, e.g. {"svm_q": {"sigma_gen": 0.4}}).
# What each environment brings to the trainer (a table of the `--config`
# file's structure): the learning budget in environment steps at which
# svrl is scored (`max_steps`, Stable-Baselines3's `total_timesteps`), and
# for MountainCar-v0, whose value function changes on a finer scale than
# the trainer's defaults for a simulator assume, the widths of the built-in
# Mountain Car world (svrl-trainer's `QParams::mountain_car`).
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
    "Acrobot-v1": {"max_steps": 25_000},
    # Episodes of 500 steps: a discount whose horizon 1/(1 − γ) = 200
    # steps sees a fall coming from farther away.
    "CartPole-v1": {"max_steps": 12_500, "svm_q": {"discount": 0.995}},
}


def send(obj):
    """Writes one message as a JSON line and flushes it."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def model_name(text):
    """`text` as a name the trainer accepts: at most 32 bytes of letters,
    digits, `_`, `-` and `.`."""
    clean = "".join(c if c.isascii() and (c.isalnum() or c in "_-.") else "_" for c in text)
    return clean[:32] or "gymnasium"


def observation(obs):
    return [float(v) for v in obs]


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


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("env", help="Gymnasium environment id, e.g. MountainCar-v0")
    p.add_argument("--name", help="world name in the model [default: gym-<env>]")
    p.add_argument(
        "--max-episode-steps",
        "--trial-cap",
        type=int,
        help="the time limit of an episode [default: the registered one]",
    )
    p.add_argument(
        "--terminated",
        choices=["goal", "failure", "reset"],
        help="what the environment's `terminated` means [default: goal for the "
        "tasks of GOAL_TASKS, else failure]; `reset` is --protocol 1's failure",
    )
    p.add_argument("--protocol", type=int, choices=[1, 2], default=2)
    p.add_argument(
        "--defaults",
        type=json.loads,
        help="trainer parameter defaults as a JSON object [default: TRAINER_DEFAULTS]",
    )
    args = p.parse_args()

    try:
        import gymnasium as gym
        from gymnasium import spaces
    except ImportError:
        sys.exit("gymnasium is not installed: python3 -m pip install gymnasium")
    if args.max_episode_steps is not None:
        env = gym.make(args.env, max_episode_steps=args.max_episode_steps)
    else:
        env = gym.make(args.env)
    if not isinstance(env.action_space, spaces.Discrete):
        sys.exit(f"{args.env}: the action space {env.action_space} is not discrete")
    space = env.observation_space
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        sys.exit(f"{args.env}: the observation space {space} is not a flat box")
    dim, n_actions = space.shape[0], int(env.action_space.n)
    cap = args.max_episode_steps or (env.spec and env.spec.max_episode_steps) or None
    terminated_is = args.terminated or ("goal" if args.env in GOAL_TASKS else "failure")
    v2 = args.protocol == 2
    if v2 and terminated_is == "reset":
        sys.exit("--terminated reset is --protocol 1's; protocol 2 says `failure`")
    obs_names, act_names = KNOWN_NAMES.get(args.env, (None, None))
    decl = {
        "protocol": args.protocol,
        "world": model_name(args.name or f"gym-{args.env}"),
        "obs_dim": dim,
        "n_actions": n_actions,
        "bounds": declared_bounds(args.env, space) if v2 else [
            [float(lo), float(hi)] if math.isfinite(lo) and math.isfinite(hi) else None
            for lo, hi in zip(space.low, space.high)
        ],
    }
    if cap:
        decl["max_episode_steps" if v2 else "trial_cap"] = int(cap)
    threshold = env.spec.reward_threshold if env.spec else None
    if v2 and threshold is not None:
        decl["reward_threshold"] = float(threshold)
    defaults = args.defaults if args.defaults is not None else TRAINER_DEFAULTS.get(args.env)
    if v2 and defaults:
        decl["defaults"] = defaults
    if obs_names and len(obs_names) == dim and len(act_names) == n_actions:
        decl["observation_names"] = obs_names
        decl["action_names"] = act_names
    send(decl)

    ended = True  # no episode running until the first reset
    for line in sys.stdin:
        try:
            msg = json.loads(line)
            op = msg["op"]
        except (ValueError, KeyError, TypeError):
            send({"error": f"cannot read the message {line.strip()!r}"})
            continue
        seq = {"seq": msg.get("seq")} if v2 else {}
        if op == "reset":
            obs, _ = env.reset(seed=msg["seed"])
            ended = False
            send({**seq, "observation": observation(obs)})
        elif op == "step":
            action = msg["action"]
            if not 0 <= action < n_actions:
                send({**seq, "error": f"action {action} is not in 0..{n_actions}"})
                continue
            if v2 and ended:
                send({**seq, "error": "a step after the episode ended; send reset"})
                continue
            obs, reward, terminated, truncated, _ = env.step(action)
            terminated, truncated = bool(terminated), bool(truncated)
            goal = terminated and terminated_is == "goal"
            if v2:
                ended = terminated or truncated
                send({
                    **seq,
                    "observation": observation(obs),
                    "reward": float(reward),
                    "terminated": terminated,
                    "truncated": truncated and not terminated,
                    "goal": goal,
                })
            else:
                reset = (terminated or truncated) and not goal
                if reset:
                    obs, _ = env.reset()
                send({"observation": observation(obs), "goal": goal, "reset": reset})
        elif op == "close":
            env.close()
            return
        else:
            send({**seq, "error": f"unknown op {op!r}"})


if __name__ == "__main__":
    main()
