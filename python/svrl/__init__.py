"""svrl: SVM state generalization for robot control, from Python.

Learn a policy in a Gymnasium environment with the same Rust learner as
`trainer learn`, score it as `trainer evaluate` does, run it with
svrl-core (the code the microcontroller runs), and write it out for the
chip::

    import gymnasium as gym
    import svrl

    env = gym.make("CartPole-v1")
    model = svrl.learn(env, seed=1)              # svm-q, the environment's defaults
    print(svrl.evaluate(model, env, n_episodes=20))
    action, _ = model.predict(env.reset(seed=0)[0])   # Stable-Baselines3's signature
    model.save("cartpole.bin")
    svrl.export_c(model, ".")                    # svrl_model_data.c / .h

See docs/python.md for the whole API.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from typing import Any, Callable, Mapping

from . import gym
from ._errors import (
    EnvError,
    ExportError,
    LearnError,
    ModelError,
    ObservationError,
    ParameterError,
    QuantizeError,
    SvrlError,
)
from ._svrl import FORMAT_VERSION, RECOMMENDED_EPSILON, Model, __version__
from . import _svrl

__all__ = [
    "Model",
    "learn",
    "evaluate",
    "Evaluation",
    "export_c",
    "quantize",
    "SvrlError",
    "ModelError",
    "ObservationError",
    "ParameterError",
    "EnvError",
    "LearnError",
    "ExportError",
    "QuantizeError",
    "RECOMMENDED_EPSILON",
    "FORMAT_VERSION",
    "__version__",
]


def _environment(env, terminated=None, name=None, defaults=None):
    """(simulator, declaration JSON, label) of `env`, or `EnvError`."""
    label = gym.env_id(env) or type(env).__name__
    if gym.is_closed(env):
        raise EnvError(f"environment `{label}` is closed")
    try:
        decl = gym.declaration(env, name, label=label, defaults=defaults)
        meaning = gym.terminated_meaning(gym.env_id(env), terminated)
    except gym.UnsupportedEnvironment as e:
        raise EnvError(str(e)) from None
    except ValueError as e:
        raise ParameterError(str(e)) from None
    return gym.Simulator(env, meaning), json.dumps(decl), label


def _progress_printer(record):
    """The progress of `progress=True`: one line per trial on stderr."""
    r = record
    sys.stderr.write(
        f"\rtrial {r['trial']}/{r['trials']}: {r['steps']} steps, return "
        f"{r['total_reward']:g}, {r['transitions']} transitions, "
        f"{r['support_vectors']} support vectors   "
    )
    if r["trial"] == r["trials"]:
        sys.stderr.write("\n")
    sys.stderr.flush()


def learn(
    env,
    method: str = "svm-q",
    total_timesteps: int | None = None,
    trials: int | None = None,
    seed: int = 1,
    progress: Callable[[dict], Any] | bool | None = None,
    *,
    config: str | os.PathLike | None = None,
    terminated: str | None = None,
    name: str | None = None,
    defaults: Mapping[str, Any] | None = None,
    **params: Any,
) -> Model:
    """Learns a model in the Gymnasium environment `env` (a discrete action
    space, a flat box observation space) in this process, with the learner
    and parameters of `trainer learn --env-cmd` over
    `examples/gymnasium_adapter.py`: the same seed and the same
    transitions give the same model bytes.

    `method` is `"svm-q"` (the default) or `"paper"`. `total_timesteps`
    caps the environment steps over all trials (the config key
    `max_steps`), `trials` the trials; both default to the environment's
    (`svrl.gym.TRAINER_DEFAULTS`), else the trainer's. `seed` seeds the run
    (each trial's `env.reset(seed=…)` draws from it; 1 is the command
    line's default). `progress(record)` is called after every trial with a
    dict (`trial`, `trials`, `steps`, `success`, `total_reward`,
    `transitions`, `support_vectors`, `retrain_ms`); `True` prints a line
    per trial; an exception it raises stops learning and is raised here.

    `params` are the keys of the trainer's config file (`epsilon=…`,
    `trial_cap=…`, `svm_q={"sigma_gen": 0.4}`), and the `svm_q` keys also
    as the command line spells them (`q_sigma_gen=0.4` for
    `--q-sigma-gen 0.4`); `config` is a TOML config file under them.
    `terminated` is what the environment's `terminated` means (`"goal"` or
    `"failure"`; default: `"goal"` for the tasks of
    `svrl.gym.GOAL_TASKS`); `name` the world's name in the model (default
    `gym-<id>`); `defaults` replaces the environment's
    `TRAINER_DEFAULTS`.

    Ctrl-C (KeyboardInterrupt) stops learning between two steps and is
    raised here; an exception of the environment is raised as it is, with
    a note saying at which trial and step.
    """
    sim, decl, label = _environment(env, terminated, name, defaults)
    table: dict[str, Any] = {}
    svm_q: dict[str, Any] = {}
    for key, value in params.items():
        if key.startswith("q_"):
            svm_q[key[2:]] = value
        elif key == "svm_q":
            if not isinstance(value, Mapping):
                raise ParameterError("parameter `svm_q`: give a dict of the [svm_q] keys")
            svm_q.update(value)
        elif key == "max_steps" and total_timesteps is not None:
            raise ParameterError("give total_timesteps or max_steps, not both")
        else:
            table[key] = value
    if svm_q:
        table["svm_q"] = svm_q
    if total_timesteps is not None:
        table["max_steps"] = total_timesteps
    if trials is not None:
        table["trials"] = trials
    table["seed"] = seed
    callback = _progress_printer if progress is True else (progress or None)
    model, _records = _svrl.learn(
        sim,
        decl,
        label,
        method,
        table,
        os.fspath(config) if config is not None else None,
        callback,
    )
    return model


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """The score of a model over seeded episodes (`svrl.evaluate`), the
    figures of `trainer evaluate` and of Stable-Baselines3's
    `evaluate_policy`. Unpacks as `(mean_reward, std_reward)`, as
    `evaluate_policy`'s result does."""

    episodes: int
    mean_reward: float
    std_reward: float
    min_reward: float
    max_reward: float
    mean_length: float
    std_length: float
    success_rate: float
    terminated: int
    truncated: int
    capped: int
    trial_cap: int
    policy: str
    action_hash: str
    returns: list = dataclasses.field(repr=False)
    lengths: list = dataclasses.field(repr=False)

    def __iter__(self):
        return iter((self.mean_reward, self.std_reward))

    def __str__(self):
        return (
            f"{self.episodes} episodes ({self.policy}, at most {self.trial_cap} steps): "
            f"return {self.mean_reward:.2f} ± {self.std_reward:.2f}, "
            f"length {self.mean_length:.2f} ± {self.std_length:.2f}, "
            f"success {100 * self.success_rate:.1f} %"
        )


def evaluate(
    model: Model,
    env,
    n_episodes: int = 100,
    seed: int = 1,
    deterministic: bool = True,
    *,
    epsilon: float | None = None,
    trial_cap: int | None = None,
    terminated: str | None = None,
    name: str | None = None,
) -> Evaluation:
    """Scores `model` closed loop in `env` as `trainer evaluate --env-cmd`
    does over the adapter: `n_episodes` episodes from one generator seeded
    `seed` (each `env.reset(seed=…)` draws from it), the greedy rule
    (`deterministic=True`) or ε-greedy (`False`, ε = `epsilon` or 0.1),
    each episode ended by the environment (its registered time limit
    stays) or after `trial_cap` steps (default: that limit). The model
    must be of the world the environment declares."""
    sim, decl, label = _environment(env, terminated, name)
    d = _svrl.evaluate(
        model, sim, decl, label, n_episodes, seed, deterministic, epsilon, trial_cap
    )
    r, length = d["total_reward"], d["length"]
    return Evaluation(
        episodes=d["episodes"],
        mean_reward=r["mean"],
        std_reward=r["std"],
        min_reward=r["min"],
        max_reward=r["max"],
        mean_length=length["mean"],
        std_length=length["std"],
        success_rate=d["success_rate"],
        terminated=d["terminated"],
        truncated=d["truncated"],
        capped=d["capped"],
        trial_cap=d["trial_cap"],
        policy=d["policy"],
        action_hash=d["action_hash"],
        returns=d["returns"],
        lengths=d["lengths"],
    )


def export_c(
    model: Model,
    out_dir: str | os.PathLike = ".",
    format: str = "c-array",
    name: str | None = None,
) -> tuple[str, str]:
    """Writes `model` as C source into the existing directory `out_dir`, as
    `trainer export` does: `format="c-array"` (the file's bytes as a
    `const uint8_t[]`, for svrl-ffi) or `"cmsis-dsp"` (CMSIS-DSP's
    `arm_svm_rbf_instance_f32` per action); `name` is the file stem and the
    symbols' prefix (default `svrl_model_data` or `svrl_cmsis`). Returns
    the paths of `NAME.c` and `NAME.h`."""
    c, h = _svrl.export_c(model, os.fspath(out_dir), format, name)
    return os.fspath(c), os.fspath(h)


def quantize(model: Model, refit: str = "lsq", *, fidelity: bool = False):
    """The int16 model of the f32 model `model`, as `trainer quantize`
    makes it (`refit`: `"lsq"`, `"bias"` or `"none"`); with
    `fidelity=True`, `(model, fidelity)` with the agreement of its greedy
    actions with the f32 model's. Quantization is implemented for the
    navigation task (where its fidelity is measured): other models raise
    `QuantizeError`."""
    q, f = _svrl.quantize(model, refit)
    return (q, f) if fidelity else q
