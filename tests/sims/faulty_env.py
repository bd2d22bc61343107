#!/usr/bin/env python3
"""A simulator for the tests of `trainer learn --env-cmd` that misbehaves on
purpose at one step.

    faulty_env.py MODE TRIAL STEP

The world: x in [0, 1], starting at 1; action 0 moves it by -0.25, action 1
by +0.25 (clipped); the goal is x <= 0 (at least 4 steps), trials capped at
50 steps. At step STEP of trial TRIAL, instead of the reply, it does MODE:

    crash      raise an exception (a traceback on stderr, exit status 1)
    hang       sleep for an hour
    malformed  write a line that is not JSON
    wrong-dim  reply with a 3-component observation
    nan        reply with NaN in the observation (json.dumps writes NaN)
    close      close stdout and exit 0 without replying
    long       write a line of 100 000 bytes
    error      reply {"error": ...}
    none       nothing: behave to the end
At TRIAL 0 the declaration itself is bad (MODE names how: wrong-protocol,
builtin-name, malformed). With FAULTY_ENV_PID_FILE set, it writes its
process id there first (for the tests that check it was ended).
"""

import json
import os
import sys
import time


def send(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def misbehave(mode):
    if mode == "crash":
        raise RuntimeError("simulated crash")
    if mode == "hang":
        time.sleep(3600)
    if mode == "malformed":
        sys.stdout.write("this is not json\n")
        sys.stdout.flush()
    elif mode == "wrong-dim":
        send({"observation": [0.5, 0.0, 0.0], "goal": False})
    elif mode == "nan":
        send({"observation": [float("nan"), 0.0], "goal": False})
    elif mode == "close":
        sys.stdout.close()
        sys.exit(0)
    elif mode == "long":
        sys.stdout.write("x" * 100_000 + "\n")
        sys.stdout.flush()
    elif mode == "error":
        send({"error": "motor driver fault"})
    else:
        raise SystemExit(f"unknown mode {mode}")


def main():
    mode, at_trial, at_step = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    pid_file = os.environ.get("FAULTY_ENV_PID_FILE")
    if pid_file:
        with open(pid_file, "w") as f:
            f.write(str(os.getpid()))
    decl = {
        "protocol": 1,
        "world": "faulty",
        "obs_dim": 2,
        "n_actions": 2,
        "observation_names": ["x", "y"],
        "action_names": ["down", "up"],
        "trial_cap": 50,
    }
    if at_trial == 0:
        if mode == "wrong-protocol":
            decl["protocol"] = 7
        elif mode == "builtin-name":
            decl["world"] = "navigation"
        elif mode == "malformed":
            sys.stdout.write("{\"protocol\": 1,\n")
            sys.stdout.flush()
            time.sleep(3600)
    send(decl)
    trial, step, x = 0, 0, 1.0
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["op"] == "reset":
            trial, step, x = trial + 1, 0, 1.0
            send({"observation": [x, 0.0]})
        elif msg["op"] == "step":
            step += 1
            if mode != "none" and (trial, step) == (at_trial, at_step):
                misbehave(mode)
                continue
            x = min(1.0, max(0.0, x + (-0.25 if msg["action"] == 0 else 0.25)))
            send({"observation": [x, 0.0], "goal": x <= 0.0})
        elif msg["op"] == "close":
            return


if __name__ == "__main__":
    main()
