#!/usr/bin/env bash
# The experiment harness on Gymnasium's classic control through the
# adapter: svm-q (its defaults and the task's name only), tile-coded Sarsa
# and the random policy in one figure per task, 5 runs (seeds 1–5), the
# same environment-step budget for every learner (the adapter's
# `max_steps`), each final policy deployed on 100 episodes with the
# registered time limit by the recommended rule (ε-greedy, ε = 0.1) and
# evaluated greedily on 100.
#
#   bash docs/results/gymnasium/experiment.sh
#
# Needs gymnasium (python3 -m pip install gymnasium). Writes
# experiment-TASK/ (summary.json, curve.csv, runs.csv, deployed.csv,
# curve.svg, curve.png) beside this script.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../../.." && pwd)
cargo build --release -q -p svrl-trainer --bin trainer --manifest-path "$root/Cargo.toml"
trainer="$root/target/release/trainer"
for task in MountainCar-v0 Acrobot-v1 CartPole-v1; do
    out="$here/experiment-$task"
    rm -rf "$out"
    "$trainer" experiment --env-cmd "python3 $root/examples/gymnasium_adapter.py $task" \
        --runs 5 --seed 1 --method svm-q --method tile-sarsa --method random \
        --greedy-episodes 100 --deploy-episodes 100 --out-dir "$out" --quiet \
        | tee "$out.txt"
    rm -rf "$out/models"
    mv "$out.txt" "$out/table.txt"
done
