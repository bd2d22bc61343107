#!/usr/bin/env python3
"""The overhead of `svrl.Model.predict` against svrl-core's own decision
time, measured in one run on the same model and observations:

* single observation: `model.predict(x)` (and `model.act(x)`) per call,
  against `svrl._svrl.decision_time` (svrl-core's `Model::decisions` and
  the greedy choice in a Rust loop, no Python); the target is at most
  2 × the Rust time + 2 µs;
* a batch of 10 000 observations: `model.predict(X)` throughput against
  the Rust loop's; the target is at least 80 %.

    python3 python/bench/predict.py [MODEL ...] [--json]

Without a model it measures the committed navigation model
(docs/results/svm-q-seed1.bin). Each figure is the best of `--rounds`
rounds (the least disturbed by other work on the machine).
"""

import argparse
import json
import pathlib
import time

import numpy as np

import svrl
from svrl import _svrl

ROOT = pathlib.Path(__file__).resolve().parents[2]


def best(f, rounds):
    """The smallest of `rounds` timings of `f()` (seconds)."""
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def measure(path, n, rounds):
    model = svrl.Model.load(path)
    rng = np.random.default_rng(1)
    x = rng.uniform(-2.0, 2.0, size=(n, model.dim)).astype(np.float32)
    rows = list(x)
    model.predict(x)  # warm up

    def singles():
        p = model.predict
        for r in rows:
            p(r)

    def acts():
        a = model.act
        for r in rows:
            a(r)

    def loop():
        for r in rows:
            pass

    # Interleaved: one timing of each per round, the best of the rounds.
    t = {"rust": [], "single": [], "act": [], "empty": [], "batch": []}
    for _ in range(rounds):
        t["rust"].append(_svrl.decision_time(model, x, 1))
        t["single"].append(best(singles, 1) / n)
        t["act"].append(best(acts, 1) / n)
        t["empty"].append(best(loop, 1) / n)
        t["batch"].append(best(lambda: model.predict(x), 1))
    rust, empty, batch = min(t["rust"]), min(t["empty"]), min(t["batch"])
    single = min(t["single"]) - empty
    act = min(t["act"]) - empty
    return {
        "model": str(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path),
        "world": model.world,
        "support_vectors": model.distinct_support_vectors,
        "rust_decision_us": rust * 1e6,
        "predict_single_us": single * 1e6,
        "act_single_us": act * 1e6,
        "single_budget_us": (2 * rust + 2e-6) * 1e6,
        "single_within_budget": single <= 2 * rust + 2e-6,
        "batch": n,
        "predict_batch_per_obs_us": batch / n * 1e6,
        "batch_throughput_vs_rust": rust * n / batch,
        "batch_within_budget": rust * n / batch >= 0.8,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="*", type=pathlib.Path)
    p.add_argument("-n", type=int, default=10_000, help="observations [10 000]")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    paths = args.models or [ROOT / "docs" / "results" / "svm-q-seed1.bin"]
    results = [measure(path.resolve(), args.n, args.rounds) for path in paths]
    if args.json:
        print(json.dumps(results, indent=1))
        return
    for r in results:
        print(
            f"{r['model']} ({r['world']}, {r['support_vectors']} support vectors)\n"
            f"  Rust decision            {r['rust_decision_us']:8.3f} µs\n"
            f"  predict(x), one          {r['predict_single_us']:8.3f} µs "
            f"(budget {r['single_budget_us']:.3f} µs: "
            f"{'met' if r['single_within_budget'] else 'MISSED'})\n"
            f"  act(x), one              {r['act_single_us']:8.3f} µs\n"
            f"  predict(X), {r['batch']} rows {r['predict_batch_per_obs_us']:8.3f} µs per row, "
            f"{100 * r['batch_throughput_vs_rust']:.1f} % of Rust's throughput "
            f"({'met' if r['batch_within_budget'] else 'MISSED'})"
        )


if __name__ == "__main__":
    main()
