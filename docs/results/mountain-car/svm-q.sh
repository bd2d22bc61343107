#!/usr/bin/env bash
# The built-in Mountain Car learned by `svm-q` with the world's defaults,
# seeds 1–10, each model then scored on 1000 fresh starts within 200 steps
# (Gymnasium's MountainCar-v0 time limit), greedily and with the
# recommended ε-greedy rule:
#
#   bash docs/results/mountain-car/svm-q.sh
#
# Writes svm-q.csv beside this script.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../../.." && pwd)
cargo build --release -q -p svrl-trainer --bin trainer --manifest-path "$root/Cargo.toml"
trainer="$root/target/release/trainer"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out="$here/svm-q.csv"
echo "seed,wall_s,transitions,support_vectors,greedy_success,greedy_length_mean,greedy_length_max,eps_success,eps_length_mean" > "$out"
for seed in 1 2 3 4 5 6 7 8 9 10; do
    model="$work/mc-$seed.bin"
    t0=$(date +%s.%N)
    "$trainer" learn --world mountain-car --seed "$seed" --out "$model" --quiet --json > "$work/learn.json"
    t1=$(date +%s.%N)
    for rule in greedy epsilon-greedy; do
        "$trainer" evaluate --model "$model" --episodes 1000 --trial-cap 200 \
            --policy "$rule" --json > "$work/$rule.json"
    done
    python3 - "$seed" "$t0" "$t1" "$work" >> "$out" <<'PY'
import json, sys
seed, t0, t1, work = sys.argv[1:]
learn = json.load(open(f"{work}/learn.json"))
g = json.load(open(f"{work}/greedy.json"))
e = json.load(open(f"{work}/epsilon-greedy.json"))
print(",".join(str(v) for v in [
    seed, f"{float(t1) - float(t0):.1f}", learn["transitions"], learn["support_vectors"],
    f"{g['success_rate']:.3f}", f"{g['length']['mean']:.1f}", g['length']['max'],
    f"{e['success_rate']:.3f}", f"{e['length']['mean']:.1f}",
]))
PY
    tail -1 "$out"
done
