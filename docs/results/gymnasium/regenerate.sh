#!/usr/bin/env bash
# Regenerates docs/results/gymnasium/: each task learned with `trainer
# learn` defaults and the task's name only, for seeds 1–5, then scored with
# `trainer evaluate` over 100 episodes with the environment's registered
# time limit, with the recommended deploy rule and greedily.
#
#   bash docs/results/gymnasium/regenerate.sh
#
# Needs gymnasium (python3 -m pip install gymnasium). Writes results.csv,
# and per task and seed the learning curve (curve-TASK-SEED.csv: return per
# episode) beside this script.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../../.." && pwd)
cargo build --release -q -p svrl-trainer --bin trainer --manifest-path "$root/Cargo.toml"
trainer="$root/target/release/trainer"
adapter="python3 $root/examples/gymnasium_adapter.py"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out="$here/results.csv"
echo "task,seed,env_steps,wall_s,support_vectors,return_mean,return_std,length_mean,greedy_return_mean,greedy_return_std,greedy_length_mean" > "$out"
for task in MountainCar-v0 Acrobot-v1 CartPole-v1; do
    for seed in 1 2 3 4 5; do
        model="$work/$task-$seed.bin"
        curve="$here/curve-$task-$seed.csv"
        t0=$(date +%s.%N)
        "$trainer" learn --env-cmd "$adapter $task" --seed "$seed" --out "$model" \
            --curve "$curve" --quiet --json > "$work/learn.json"
        t1=$(date +%s.%N)
        "$trainer" evaluate --model "$model" --env-cmd "$adapter $task" --episodes 100 --json > "$work/eval.json"
        "$trainer" evaluate --model "$model" --env-cmd "$adapter $task" --episodes 100 --policy greedy --json > "$work/greedy.json"
        python3 - "$task" "$seed" "$t0" "$t1" "$curve" "$work" >> "$out" <<'PY'
import csv, json, sys
task, seed, t0, t1, curve, work = sys.argv[1:]
steps = sum(int(r["steps"]) for r in csv.DictReader(open(curve)))
learn = json.load(open(f"{work}/learn.json"))
e = json.load(open(f"{work}/eval.json"))
g = json.load(open(f"{work}/greedy.json"))
print(",".join(str(v) for v in [
    task, seed, steps, f"{float(t1) - float(t0):.1f}", learn["support_vectors"],
    f"{e['total_reward']['mean']:.2f}", f"{e['total_reward']['std']:.2f}", f"{e['length']['mean']:.2f}",
    f"{g['total_reward']['mean']:.2f}", f"{g['total_reward']['std']:.2f}", f"{g['length']['mean']:.2f}",
]))
PY
        tail -1 "$out"
    done
done
