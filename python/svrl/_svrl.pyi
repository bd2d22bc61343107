"""Type stubs of the compiled module `svrl._svrl` (svrl-core, svrl-trainer
and svrl-io through PyO3)."""

from os import PathLike
from typing import Any, Callable, Sequence, overload

import numpy as np
import numpy.typing as npt

__version__: str
RECOMMENDED_EPSILON: float
FORMAT_VERSION: int

_Obs = npt.ArrayLike

class Model:
    """A loaded, checked svrl model file, run by svrl-core."""

    @staticmethod
    def load(path: str | PathLike[str], /, *, seed: int = 0) -> Model:
        """Loads and checks the model file at `path` (`ModelError` with the
        command line's message if svrl-core refuses it); `seed` seeds the
        generator of `deterministic=False`."""
    @staticmethod
    def from_bytes(data: bytes, /, *, seed: int = 0) -> Model:
        """Checks a model file's bytes and loads them."""
    def predict(
        self,
        observation: _Obs,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Stable-Baselines3's `predict`: `(actions, state)`. One observation
        of shape `(dim,)` gives a 0-d int64 array, a batch `(n, dim)` an
        int64 array of shape `(n,)`; `state` is returned as given.
        `deterministic=True` is the greedy rule; `False` the ε-greedy
        deploy rule (ε = `epsilon`) with the model's seeded generator."""
    @overload
    def act(self, observation: Sequence[float], deterministic: bool = True) -> int: ...
    @overload
    def act(self, observation: _Obs, deterministic: bool = True) -> int | np.ndarray: ...
    def decision_values(self, observation: _Obs) -> np.ndarray:
        """The decision values g_k(x) (float32): `(n_actions,)` for one
        observation, `(n, n_actions)` for a batch."""
    def seed(self, seed: int) -> None:
        """Reseeds the generator of `deterministic=False`."""
    epsilon: float
    """ε of `deterministic=False` (0.1, svrl-core's recommended rule)."""
    def save(self, path: str | PathLike[str]) -> None:
        """Writes the file atomically, as the command line does."""
    @property
    def world(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def observation_names(self) -> list[str]: ...
    @property
    def action_names(self) -> list[str]: ...
    @property
    def support_vectors(self) -> list[int]:
        """Support vectors per action."""
    @property
    def distinct_support_vectors(self) -> int: ...
    @property
    def bytes(self) -> bytes:
        """The model file."""
    @property
    def size(self) -> int:
        """The model file's length in bytes."""
    @property
    def version(self) -> int: ...
    @property
    def encoding(self) -> str:
        """`"f32"` or `"i16"`."""
    @property
    def layout(self) -> str:
        """`"per-action"` or `"shared-basis"`."""
    @property
    def quantization(self) -> dict[str, Any] | None:
        """An i16 model's quantization parameters, None for f32."""
    @property
    def method(self) -> str: ...
    @property
    def learn_seed(self) -> int | None: ...
    @property
    def trials(self) -> int | None: ...
    @property
    def transitions(self) -> int | None: ...
    @property
    def params(self) -> list[tuple[str, float]]: ...
    def __bytes__(self) -> bytes: ...
    def __len__(self) -> int: ...

def decision_time(model: Model, observations: _Obs, repeats: int = 1) -> float:
    """Seconds per decision of svrl-core alone (no Python) on `observations`."""

def learn(
    simulator: Any,
    declaration_json: str,
    label: str,
    method: str,
    params: dict[str, Any],
    config: str | None = None,
    progress: Callable[[dict[str, Any]], Any] | None = None,
) -> tuple[Model, list[dict[str, Any]]]: ...
def evaluate(
    model: Model,
    simulator: Any,
    declaration_json: str,
    label: str,
    episodes: int,
    seed: int,
    deterministic: bool,
    epsilon: float | None = None,
    trial_cap: int | None = None,
) -> dict[str, Any]: ...
def export_c(
    model: Model, out_dir: str | PathLike[str], format: str = "c-array", name: str | None = None
) -> tuple[str, str]: ...
def quantize(model: Model, refit: str = "lsq") -> tuple[Model, dict[str, Any]]: ...
