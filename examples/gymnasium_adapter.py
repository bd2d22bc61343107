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

What an environment declares and how its steps read lives in
`python/svrl/gym.py` (the tables `KNOWN_NAMES`, `GOAL_TASKS`,
`FINITE_RANGES`, `TRAINER_DEFAULTS`; the declaration; the step
semantics), which this adapter loads from the checkout (else from the
installed `svrl` package): the Python package's `svrl.learn` reads an
environment through the same module, so both give the same world.

`--protocol 1` speaks the first version instead: no rewards, the
environment's `terminated` is the goal (`--terminated goal`) or a failure
after which the adapter puts the agent back at a fresh start (`reset`), as
is a truncation.
"""

import argparse
import importlib.util
import json
import os
import sys


def load_shared():
    """The module that says what a Gymnasium environment declares and how
    its steps read, shared with the Python package (`svrl.gym`): the
    checkout's `python/svrl/gym.py` beside this file, else the installed
    package's. It needs only the standard library."""
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "python", "svrl", "gym.py")
    if os.path.exists(path):
        spec = importlib.util.spec_from_file_location("svrl_gym_shared", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    try:
        from svrl import gym as module
    except ImportError:
        sys.exit(
            "cannot find python/svrl/gym.py beside this adapter, nor the svrl package: "
            "run the adapter from a checkout of svrl, or pip install ./python"
        )
    return module


shared = load_shared()
# The tables, for readers of this file: see python/svrl/gym.py.
KNOWN_NAMES = shared.KNOWN_NAMES
GOAL_TASKS = shared.GOAL_TASKS
FINITE_RANGES = shared.FINITE_RANGES
TRAINER_DEFAULTS = shared.TRAINER_DEFAULTS


def send(obj):
    """Writes one message as a JSON line and flushes it."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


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
    except ImportError:
        sys.exit("gymnasium is not installed: python3 -m pip install gymnasium")
    if args.max_episode_steps is not None:
        env = gym.make(args.env, max_episode_steps=args.max_episode_steps)
    else:
        env = gym.make(args.env)
    v2 = args.protocol == 2
    try:
        terminated_is = shared.terminated_meaning(args.env, args.terminated, args.protocol)
        decl = shared.declaration(
            env,
            args.name,
            label=args.env,
            max_episode_steps=args.max_episode_steps,
            protocol=args.protocol,
            defaults=args.defaults,
        )
    except ValueError as e:
        sys.exit(str(e))
    n_actions = decl["n_actions"]
    sim = shared.Simulator(env, terminated_is)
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
            obs = sim.reset(msg["seed"])
            ended = False
            send({**seq, "observation": shared.observation(obs)})
        elif op == "step":
            action = msg["action"]
            if not 0 <= action < n_actions:
                send({**seq, "error": f"action {action} is not in 0..{n_actions}"})
                continue
            if v2 and ended:
                send({**seq, "error": "a step after the episode ended; send reset"})
                continue
            obs, reward, terminated, truncated, goal = sim.step(action)
            if v2:
                ended = terminated or truncated
                send({
                    **seq,
                    "observation": shared.observation(obs),
                    "reward": reward,
                    "terminated": terminated,
                    "truncated": truncated,
                    "goal": goal,
                })
            else:
                reset = (terminated or truncated) and not goal
                if reset:
                    obs, _ = env.reset()
                send({"observation": shared.observation(obs), "goal": goal, "reset": reset})
        elif op == "close":
            env.close()
            return
        else:
            send({**seq, "error": f"unknown op {op!r}"})


if __name__ == "__main__":
    main()
