#!/usr/bin/env python3
"""A simulator for the tests of the simulator boundary of `trainer learn
--env-cmd`, speaking protocol 2 (or 1) and misbehaving on purpose.

    boundary_env.py [--protocol N] [--pid-file F] MODE [TRIAL STEP]

The world: x in [0, 1], starting at 1; action 0 moves it by -0.25, action 1
by +0.25 (clipped); the goal is x <= 0 (at least 4 steps); reward -1 per
step; episodes capped at 50 steps. At step STEP of trial TRIAL (default 1,
1) it does MODE:

    none            nothing: behave to the end
    duplicate       write the step reply twice
    seq-behind      reply with the previous message's seq
    no-seq          reply without seq
    extra:FIELDS    add the raw JSON text FIELDS to the reply, e.g.
                    extra:"reward":NaN or extra:"goal":true,"truncated":true
    reset-extra:F   add F to the reset reply of trial TRIAL
    truncate-at:N   (every trial) truncated at step N
    terminate-at:N  (every trial) terminated at step N, no goal
    reward:R        (every step) reward R
    defaults:JSON   declare `defaults` JSON (in the declaration)
    names:JSON      declare `observation_names` JSON (a list of two)
    world:NAME      declare the world NAME
    decl-extra:F    add F to the declaration
    flood           after the declaration, write reply lines forever
                    without reading stdin
    blind           after the declaration, write a reset reply and then
                    step replies forever without reading stdin (the
                    replies a trainer accepts)
    stray-at-close  write a line after the last trial's last reply
    fork            start a grandchild that keeps stdout and sleeps, then
                    sleep (hold the pipe) at the step
    ignore-stdin    after the declaration, ignore stdin and sleep
    obs:JSON        reply with the observation JSON at the step
    decl-error      an `error` message in place of the declaration
    orphan          start a grandchild that keeps stdout, and exit at the
                    step without replying

With --pid-file, it writes its process id there (and a grandchild's, one a
line) for the tests that check the processes were ended.
"""

import json
import os
import subprocess
import sys
import time


def emit(text):
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def with_extra(obj, extra):
    text = json.dumps(obj)
    return text[:-1] + ", " + extra + "}" if extra else text


def main():
    args = sys.argv[1:]
    protocol, pid_file = 2, None
    while args and args[0].startswith("--"):
        if args[0] == "--protocol":
            protocol, args = int(args[1]), args[2:]
        elif args[0] == "--pid-file":
            pid_file, args = args[1], args[2:]
        else:
            sys.exit(f"unknown option {args[0]}")
    mode = args[0]
    at_trial, at_step = (int(args[1]), int(args[2])) if len(args) >= 3 else (1, 1)
    kind, _, arg = mode.partition(":")
    if pid_file:
        with open(pid_file, "a") as f:
            f.write(f"{os.getpid()}\n")

    decl = {
        "protocol": protocol,
        "world": "boundary",
        "obs_dim": 2,
        "n_actions": 2,
        "observation_names": ["x", "y"],
        "action_names": ["down", "up"],
        "bounds": [[0.0, 1.0], [-1.0, 1.0]],
        ("max_episode_steps" if protocol >= 2 else "trial_cap"): 50,
    }
    if kind == "decl-error":
        emit(json.dumps({"error": "no licence for this simulator"}))
        time.sleep(3600)
    if kind == "defaults":
        decl["defaults"] = json.loads(arg)
    if kind == "names":
        decl["observation_names"] = json.loads(arg)
    if kind == "world":
        decl["world"] = arg
    emit(with_extra(decl, arg if kind == "decl-extra" else ""))

    if kind == "flood":
        reply = json.dumps({"seq": 1, "observation": [1.0, 0.0]})
        while True:
            emit(reply)
    if kind == "blind":
        emit(json.dumps({"observation": [1.0, 0.0]}))
        reply = json.dumps({"observation": [1.0, 0.0], "goal": False})
        while True:
            emit(reply)
    if kind == "ignore-stdin":
        time.sleep(3600)

    trial, step, x = 0, 0, 1.0
    for line in sys.stdin:
        msg = json.loads(line)
        seq = {"seq": msg["seq"]} if protocol >= 2 else {}
        op = msg["op"]
        if op == "reset":
            trial, step, x = trial + 1, 0, 1.0
            extra = arg if kind == "reset-extra" and trial == at_trial else ""
            emit(with_extra({**seq, "observation": [x, 0.0]}, extra))
            continue
        if op == "close":
            if kind == "stray-at-close":
                emit(json.dumps({**seq, "observation": [x, 0.0], "goal": False}))
                time.sleep(0.5)
            return
        step += 1
        here = (trial, step) == (at_trial, at_step)
        x = min(1.0, max(0.0, x + (-0.25 if msg["action"] == 0 else 0.25)))
        reply = {**seq, "observation": [x, 0.0], "goal": x <= 0.0}
        if protocol >= 2:
            reply["reward"] = float(arg) if kind == "reward" else -1.0
            if kind == "truncate-at" and step == int(arg) and not reply["goal"]:
                reply["truncated"] = True
            if kind == "terminate-at" and step == int(arg) and not reply["goal"]:
                reply["terminated"] = True
        extra = ""
        if here:
            if kind == "seq-behind":
                reply["seq"] = msg["seq"] - 1
            elif kind == "no-seq":
                reply.pop("seq", None)
            elif kind == "extra":
                extra = arg
            elif kind == "obs":
                reply["observation"] = json.loads(arg)
            elif kind == "orphan":
                child = subprocess.Popen(["sleep", "3600"])
                if pid_file:
                    with open(pid_file, "a") as f:
                        f.write(f"{child.pid}\n")
                sys.exit(3)
            elif kind == "fork":
                child = subprocess.Popen(["sleep", "3600"])
                if pid_file:
                    with open(pid_file, "a") as f:
                        f.write(f"{child.pid}\n")
                time.sleep(3600)
        text = with_extra(reply, extra)
        emit(text)
        if here and kind == "duplicate":
            emit(text)


if __name__ == "__main__":
    main()
