#!/usr/bin/env python3
"""A simulator for `trainer learn --env-cmd`: an N-dimensional point world.

Python's standard library only. It speaks the line protocol of
docs/env-protocol.md on stdin/stdout and is meant as a template: replace
`start`, `step` and the declaration with your own simulator.

The world: a point x in [-1, 1]^dim. A trial starts with x0 uniform in
[0.5, 0.9] and the other components uniform in [-1, 1]; the goal is
|x0| < 0.1. Action 0 moves x0 by -0.1 (towards the goal), action 1 by +0.1
(away from it; past 1 the point is out of bounds and is put back at a fresh
start, reported as `reset`). Every further action k >= 2 moves one of the
other components, x_j with j = 1 + (k - 2) mod (dim - 1), by +0.2 (k even)
or -0.2 (k odd), clipped to [-1, 1]: they change the observation but not
the way to the goal, as sensors of things that do not matter would.

    python3 examples/env/point_world.py --dim 6 --actions 5
    trainer learn --env-cmd "python3 examples/env/point_world.py --dim 6 --actions 5" \\
        --out point.bin --trials 20
"""

import argparse
import json
import random
import sys

PROTOCOL = 1


def send(obj):
    """Writes one message as a JSON line and flushes it."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


class PointWorld:
    """The point world; `rng` is re-seeded at every reset."""

    def __init__(self, dim, actions):
        self.dim = dim
        self.actions = actions
        self.rng = random.Random(0)
        self.x = [0.0] * dim

    def action_names(self):
        names = ["a0:x0-", "a1:x0+"]
        for k in range(2, self.actions):
            j = 1 + (k - 2) % (self.dim - 1) if self.dim > 1 else 0
            names.append(f"a{k}:x{j}{'+' if k % 2 == 0 else '-'}")
        return names[: self.actions]

    def start(self):
        self.x = [self.rng.uniform(-1.0, 1.0) for _ in range(self.dim)]
        self.x[0] = self.rng.uniform(0.5, 0.9)

    def reset(self, seed):
        self.rng = random.Random(seed)
        self.start()
        return list(self.x)

    def step(self, action):
        """Returns (observation, goal, reset)."""
        reset = False
        if action == 0:
            self.x[0] -= 0.1
        elif action == 1:
            self.x[0] += 0.1
            if self.x[0] > 1.0:
                self.start()
                reset = True
        elif self.dim > 1:
            j = 1 + (action - 2) % (self.dim - 1)
            delta = 0.2 if action % 2 == 0 else -0.2
            self.x[j] = min(1.0, max(-1.0, self.x[j] + delta))
        return list(self.x), abs(self.x[0]) < 0.1, reset


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dim", type=int, default=6, help="observation dimension (1..16)")
    p.add_argument("--actions", type=int, default=5, help="number of actions (2..8)")
    p.add_argument("--trial-cap", type=int, default=500, help="steps per trial")
    p.add_argument("--name", default="point-world", help="world name in the model")
    args = p.parse_args()
    if not 1 <= args.dim <= 16 or not 2 <= args.actions <= 8:
        p.error("--dim must be in 1..16 and --actions in 2..8")

    world = PointWorld(args.dim, args.actions)
    send(
        {
            "protocol": PROTOCOL,
            "world": args.name,
            "obs_dim": args.dim,
            "n_actions": args.actions,
            "observation_names": [f"x{i}" for i in range(args.dim)],
            "action_names": world.action_names(),
            "bounds": [[-1.0, 1.0]] * args.dim,
            "trial_cap": args.trial_cap,
        }
    )
    for line in sys.stdin:
        try:
            msg = json.loads(line)
            op = msg["op"]
        except (ValueError, KeyError, TypeError):
            send({"error": f"cannot read the message {line.strip()!r}"})
            continue
        if op == "reset":
            send({"observation": world.reset(msg["seed"])})
        elif op == "step":
            action = msg["action"]
            if not 0 <= action < args.actions:
                send({"error": f"action {action} is not in 0..{args.actions}"})
                continue
            obs, goal, reset = world.step(action)
            send({"observation": obs, "goal": goal, "reset": reset})
        elif op == "close":
            return
        else:
            send({"error": f"unknown op {op!r}"})


if __name__ == "__main__":
    main()
