#!/usr/bin/env python3
"""Any Gymnasium environment with a discrete action space and a box
observation space as a simulator for `trainer learn --env-cmd`, over the
line protocol of docs/env-protocol.md.

    python3 -m pip install gymnasium
    trainer learn --env-cmd "python3 examples/gymnasium_adapter.py MountainCar-v0" \\
        --sigma-value 0.03 --sigma-gen 0.05 --d-th 0.02 --trials 10 --out gym-mc.bin

The environment's `terminated` is the goal (what it means in goal-reaching
tasks such as MountainCar-v0); with `--terminated reset` it is a failure
instead, and the adapter puts the agent back at a fresh start (reported as
`reset`, as for CartPole-v1). The environment is made with
`max_episode_steps` = the trial cap, so Gymnasium's time limit does not cut
a trial before the trainer's; a truncation is reported as a reset. Each
trial's reset passes the trainer's seed to `env.reset(seed=…)`, so a run is
reproducible. Bounds are the observation space's, where finite.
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


def send(obj):
    """Writes one message as a JSON line and flushes it."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def model_name(text):
    """`text` as a model-file name: at most 32 bytes, no control
    characters, commas or double quotes."""
    clean = "".join(c if c.isprintable() and c not in ',"' else "_" for c in text)
    return clean.encode()[:32].decode(errors="ignore") or "gymnasium"


def observation(obs):
    return [float(v) for v in obs]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("env", help="Gymnasium environment id, e.g. MountainCar-v0")
    p.add_argument("--name", help="world name in the model [default: gym-<env>]")
    p.add_argument("--trial-cap", type=int, default=10_000, help="steps per trial")
    p.add_argument(
        "--terminated",
        choices=["goal", "reset"],
        default="goal",
        help="what the environment's `terminated` means",
    )
    args = p.parse_args()

    try:
        import gymnasium as gym
        from gymnasium import spaces
    except ImportError:
        sys.exit("gymnasium is not installed: python3 -m pip install gymnasium")
    env = gym.make(args.env, max_episode_steps=args.trial_cap)
    if not isinstance(env.action_space, spaces.Discrete):
        sys.exit(f"{args.env}: the action space {env.action_space} is not discrete")
    space = env.observation_space
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        sys.exit(f"{args.env}: the observation space {space} is not a flat box")
    dim, n_actions = space.shape[0], int(env.action_space.n)
    obs_names, act_names = KNOWN_NAMES.get(args.env, (None, None))
    bounds = [
        [float(lo), float(hi)] if math.isfinite(lo) and math.isfinite(hi) else None
        for lo, hi in zip(space.low, space.high)
    ]
    decl = {
        "protocol": 1,
        "world": model_name(args.name or f"gym-{args.env}"),
        "obs_dim": dim,
        "n_actions": n_actions,
        "bounds": bounds,
        "trial_cap": args.trial_cap,
    }
    if obs_names and len(obs_names) == dim and len(act_names) == n_actions:
        decl["observation_names"] = obs_names
        decl["action_names"] = act_names
    send(decl)

    for line in sys.stdin:
        try:
            msg = json.loads(line)
            op = msg["op"]
        except (ValueError, KeyError, TypeError):
            send({"error": f"cannot read the message {line.strip()!r}"})
            continue
        if op == "reset":
            obs, _ = env.reset(seed=msg["seed"])
            send({"observation": observation(obs)})
        elif op == "step":
            action = msg["action"]
            if not 0 <= action < n_actions:
                send({"error": f"action {action} is not in 0..{n_actions}"})
                continue
            obs, _reward, terminated, truncated, _ = env.step(action)
            goal = terminated and args.terminated == "goal"
            reset = (terminated and not goal) or (truncated and not goal)
            if reset:
                obs, _ = env.reset()
            send({"observation": observation(obs), "goal": goal, "reset": reset})
        elif op == "close":
            env.close()
            return
        else:
            send({"error": f"unknown op {op!r}"})


if __name__ == "__main__":
    main()
