"""`Model.predict` and `Model.decision_values` agree bit for bit with
`firmware-sim replay --observations` (svrl-core's open loop, what the chip
computes) on the same observations, for the greedy rule and for the seeded
ε-greedy rule."""

import csv
import io

import numpy as np
import pytest

import svrl
from conftest import NAV_MODEL, run


def observations(model, n, seed):
    """`n` observations inside the model's usual range, as f32."""
    rng = np.random.default_rng(seed)
    scale = np.array([2.0, 3.0, 2.0, 3.0] if model.world == "navigation" else [2.0] * model.dim)
    return (rng.uniform(-1, 1, size=(n, model.dim)) * scale).astype(np.float32)


def replay(bins, path, model, x, tmp_path, policy, seed=0):
    """firmware-sim's decision values (f32) and actions for the rows `x`."""
    obs = tmp_path / "obs.csv"
    with obs.open("w") as f:
        f.write(",".join(model.observation_names) + "\n")
        for row in x:
            # repr of a float32 is its shortest round trip: read back exactly.
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    cmd = [bins["firmware-sim"], "replay", "--model", str(path), "--observations", str(obs),
           "--policy", policy]
    if policy != "greedy":
        cmd += ["--seed", str(seed)]
    out = run(cmd).stdout
    rows = list(csv.reader(io.StringIO(out)))
    header, body = rows[0], rows[1:]
    k = model.n_actions
    assert header == ["row"] + [f"g{j}" for j in range(k)] + ["action"]
    values = np.array([[np.float32(v) for v in r[1 : 1 + k]] for r in body], dtype=np.float32)
    actions = np.array([int(r[-1]) for r in body])
    return values, actions


def check(bins, path, tmp_path):
    model = svrl.Model.load(path)
    x = observations(model, 500, 3)
    values, actions = replay(bins, path, model, x, tmp_path, "greedy")
    mine = model.decision_values(x)
    assert mine.view(np.uint32).tolist() == values.view(np.uint32).tolist()
    assert model.predict(x)[0].tolist() == actions.tolist()
    one_by_one = [int(model.predict(row, deterministic=True)[0]) for row in x]
    assert one_by_one == actions.tolist()
    _, explored = replay(bins, path, model, x, tmp_path, "epsilon-greedy", seed=11)
    model.seed(11)
    assert model.predict(x, deterministic=False)[0].tolist() == explored.tolist()
    model.seed(11)
    singles = [int(model.predict(row, deterministic=False)[0]) for row in x]
    assert singles == explored.tolist()
    assert (explored != actions).any()


def test_a_navigation_model_decides_as_firmware_sim(bins, tmp_path):
    check(bins, NAV_MODEL, tmp_path)


def test_a_learned_cartpole_model_decides_as_firmware_sim(bins, tmp_path, cartpole_model):
    _, path = cartpole_model
    check(bins, path, tmp_path)
